//! The ray–primitive kernels: the scalar tests against analytic answers, the 8-wide forms
//! against the scalar ones lane for lane, and the hard cases (degenerate geometry and rays,
//! spheres at extreme scales, closed meshes that rays must not escape).

mod analytic;
mod degenerate;
mod packet_kernels;
mod spheres;
mod watertight;
