//! The one mapping from Rust errors to Python exceptions.

use iil_envs::EnvError;
use iil_teach::contract::ConfigError;
use iil_teach::contract::{LogError, RunError};
use iil_teach::log::TableError;
use iil_teach::replay::ReplayError;
use pyo3::PyErr;
use pyo3::exceptions::{PyKeyError, PyOSError, PyRuntimeError, PyValueError};

pyo3::create_exception!(
    iil._iil,
    NotReplayableError,
    PyValueError,
    "A log its env does not reproduce exactly (a mismatch, a resumed session, no config): the message names the first step that differs."
);

pyo3::create_exception!(
    iil._iil,
    UndecodableLogError,
    PyValueError,
    "A log message that does not decode into its channel's table (the message names it and why)."
);

/// Every error the bindings can raise.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An env refused (unknown id, bad action or option, step before reset).
    #[error(transparent)]
    Env(#[from] EnvError),
    /// A run's configuration is wrong (the message names the key).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A teaching run stopped.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A file could not be written.
    #[error("{0}")]
    Io(String),
    /// The object is in use by a call still running (a teacher calling back into its own
    /// session) or was used up (a finished session).
    #[error("{0}")]
    State(String),
    /// A Python value that does not convert.
    #[error("{0}")]
    Value(String),
    /// A log message does not decode into its channel's table.
    #[error(transparent)]
    Table(#[from] TableError),
    /// A logged episode gives no frames.
    #[error(transparent)]
    Replay(#[from] ReplayError),
}

impl From<Error> for PyErr {
    fn from(error: Error) -> PyErr {
        let message = error.to_string();
        match error {
            Error::Env(e) | Error::Run(RunError::Env(e)) => env_error(e, message),
            Error::Config(_) | Error::Run(RunError::Config(_)) | Error::Value(_) => {
                PyValueError::new_err(message)
            }
            Error::Run(_) | Error::State(_) => PyRuntimeError::new_err(message),
            Error::Io(_)
            | Error::Replay(ReplayError::Read {
                source: LogError::Read(_),
                ..
            }) => PyOSError::new_err(message),
            Error::Replay(ReplayError::NotReplayable { .. }) => {
                NotReplayableError::new_err(message)
            }
            Error::Replay(_) => PyValueError::new_err(message),
            Error::Table(_) => UndecodableLogError::new_err(message),
        }
    }
}

fn env_error(error: EnvError, message: String) -> PyErr {
    match error {
        EnvError::UnknownId { .. } => PyKeyError::new_err(message),
        EnvError::NeedsReset { .. } | EnvError::Model { .. } => PyRuntimeError::new_err(message),
        EnvError::BadAction { .. } | EnvError::BadOption { .. } => PyValueError::new_err(message),
    }
}
