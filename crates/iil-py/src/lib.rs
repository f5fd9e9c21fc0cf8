//! Python bindings of iil: the module `iil._iil`, wrapped by the `iil` package.
//!
//! Thin by design: every behaviour lives in the Rust crates; this crate converts values
//! (observations to numpy arrays, option dicts to JSON objects, records to JSON), releases
//! the GIL around Rust's work, calls back into Python for a Python teacher and maps errors
//! to Python exceptions in one place (`error::Error`).

mod convert;
mod env;
mod error;
mod log;
mod py_teacher;
mod tables;
mod teach;
mod vector;

use pyo3::prelude::*;

/// Every Rust allocation of the extension goes to mimalloc: rapier's multibody solver (the
/// landers' legs, the reacher's arm) allocates and frees small matrices every sub-step, where
/// glibc's malloc and free took about 7% of a lander step from Python. The allocator changes
/// no result, only where memory comes from; Python and numpy keep their own.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Hands the memory mimalloc holds freed back to the system. mimalloc keeps freed pages for
/// the extension's next allocations, which Python's own objects cannot use: a log's decoded
/// columns (a few hundred MB for a long run), freed as Python's objects of them are built,
/// would otherwise add to their memory instead of making room for it.
fn return_freed_memory() {
    // SAFETY: mi_collect only releases memory no live allocation uses.
    unsafe { libmimalloc_sys::mi_collect(true) }
}

#[pymodule]
fn _iil(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<env::PyEnv>()?;
    m.add_class::<vector::PyVecEnv>()?;
    m.add_class::<teach::PyRunConfig>()?;
    m.add_class::<teach::PySession>()?;
    m.add_class::<py_teacher::PyIntervention>()?;
    m.add_function(wrap_pyfunction!(env::make, m)?)?;
    m.add_function(wrap_pyfunction!(env::ids, m)?)?;
    m.add_function(wrap_pyfunction!(env::spec, m)?)?;
    m.add_function(wrap_pyfunction!(vector::make_vec, m)?)?;
    m.add_function(wrap_pyfunction!(teach::configs, m)?)?;
    m.add_function(wrap_pyfunction!(teach::experiment, m)?)?;
    m.add_function(wrap_pyfunction!(teach::experiment_summary, m)?)?;
    m.add_function(wrap_pyfunction!(log::scan_log, m)?)?;
    m.add_function(wrap_pyfunction!(log::read_log, m)?)?;
    m.add_function(wrap_pyfunction!(log::replay_frames, m)?)?;
    m.add(
        "NotReplayableError",
        m.py().get_type::<error::NotReplayableError>(),
    )?;
    m.add(
        "UndecodableLogError",
        m.py().get_type::<error::UndecodableLogError>(),
    )?;
    Ok(())
}
