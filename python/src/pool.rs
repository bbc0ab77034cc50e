//! Thread pools by size, made on first use and kept: a query with `nthreads` runs on the pool of
//! that many threads (0: one per core), with the GIL released and panics caught.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Arc, Mutex};

/// More threads than any machine runs usefully: a larger `nthreads` is a mistake.
const MAX_THREADS: usize = 4096;

static POOLS: Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(Vec::new());

/// The thread count `nthreads` asks for: itself, or the number of cores for 0.
#[pyfunction]
pub fn resolve_threads(nthreads: i64) -> PyResult<usize> {
    if nthreads < 0 || nthreads as u64 > MAX_THREADS as u64 {
        return Err(PyValueError::new_err(format!(
            "nthreads: {nthreads} is not a thread count (0 for one thread per core, or 1 to {MAX_THREADS})"
        )));
    }
    Ok(match nthreads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n as usize,
    })
}

fn pool(threads: usize) -> PyResult<Arc<rayon::ThreadPool>> {
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(n, _)| *n == threads) {
        return Ok(p.clone());
    }
    let p = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("octoray-{i}"))
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("nthreads: cannot start {threads} threads: {e}")))?;
    let p = Arc::new(p);
    pools.push((threads, p.clone()));
    Ok(p)
}

/// Runs `f` on the pool of `nthreads` threads with the GIL released; a panic in it becomes a
/// `RuntimeError`.
pub fn run<T: Send>(py: Python<'_>, nthreads: i64, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    let pool = pool(resolve_threads(nthreads)?)?;
    py.detach(|| catch_unwind(AssertUnwindSafe(|| pool.install(f))))
        .map_err(|e| PyRuntimeError::new_err(format!("octoray: internal error: {}", panic_message(&e))))
}

/// Runs `f` with the GIL released, on the calling thread; a panic becomes a `RuntimeError`.
pub fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| catch_unwind(AssertUnwindSafe(f)))
        .map_err(|e| PyRuntimeError::new_err(format!("octoray: internal error: {}", panic_message(&e))))
}

fn panic_message(e: &Box<dyn std::any::Any + Send>) -> String {
    e.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| e.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".into())
}
