//! Python bindings of iil: the module `iil._iil`, wrapped by the `iil` package.
//!
//! Thin by design: every behaviour lives in the Rust crates; this crate converts values
//! (observations to numpy arrays, option dicts to JSON objects) and maps errors to Python
//! exceptions in one place ([`error::Error`]).

mod env;
mod error;

use pyo3::prelude::*;

#[pymodule]
fn _iil(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<env::PyEnv>()?;
    m.add_function(wrap_pyfunction!(env::make, m)?)?;
    m.add_function(wrap_pyfunction!(env::ids, m)?)?;
    Ok(())
}
