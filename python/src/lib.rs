//! `octoray._octoray`: the extension module under the Python package `octoray` (python/octoray/),
//! which converts and checks the caller's arrays and hands this module contiguous float32 and
//! uint32 arrays. Here: the scene (geometry, the structure built on first use) and its queries,
//! traced with the GIL released on a pool of the requested number of threads, one ray at a time,
//! so that no answer depends on the thread count or on how the rays are split into calls.
//!
//! Nothing here panics on any input; a panic all the same (a bug) is caught and raised as
//! `RuntimeError`, never carried across the boundary.

// `!(x >= y)` says "less, or NaN": deliberate, as in the intersection crate.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod pool;
mod reference;
mod scene;

use pyo3::prelude::*;

#[pymodule]
fn _octoray(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // The instruction set, and an OCTORAY_ISA this CPU cannot honour, at import.
    let isa = octoray_intersect::simd::isa::choose().map_err(pyo3::exceptions::PyValueError::new_err)?;
    m.add("isa", isa.name())?;
    m.add_class::<scene::Scene>()?;
    m.add("BadRay", m.py().get_type::<scene::BadRay>())?;
    m.add_function(wrap_pyfunction!(reference::reference_hits, m)?)?;
    m.add_function(wrap_pyfunction!(pool::resolve_threads, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
