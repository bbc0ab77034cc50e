//! A frame split into jobs that render on many machines and merge into the same bytes as one
//! render (docs/distributed.md): the split (`jobs`), the fingerprint of what decides an image
//! (`fingerprint`), the partial file a job writes (`partial`) and the merge (`merge`).

pub mod fingerprint;
pub mod jobs;
pub mod merge;
pub mod partial;
