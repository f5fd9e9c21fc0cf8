//! The one mapping from Rust errors to Python exceptions.

use pyo3::PyErr;
use pyo3::exceptions::{PyKeyError, PyRuntimeError, PyValueError};

/// Every error the bindings can raise.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Env(#[from] iil_envs::EnvError),
    #[error("{0}")]
    Value(String),
}

impl From<Error> for PyErr {
    fn from(error: Error) -> PyErr {
        use iil_envs::EnvError;
        let message = error.to_string();
        match error {
            Error::Env(EnvError::UnknownId { .. }) => PyKeyError::new_err(message),
            Error::Env(EnvError::NeedsReset { .. } | EnvError::Model { .. }) => {
                PyRuntimeError::new_err(message)
            }
            Error::Env(EnvError::BadAction { .. } | EnvError::BadOption { .. })
            | Error::Value(_) => PyValueError::new_err(message),
        }
    }
}
