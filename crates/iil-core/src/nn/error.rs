//! Errors of the network module.

use thiserror::Error;

/// Everything that can go wrong when building, loading or checkpointing a network or optimiser.
#[derive(Debug, Error)]
pub enum NnError {
    /// A configuration value is out of range; names the field and the value.
    #[error("invalid network config: {field} = {value}: {reason}")]
    InvalidConfig {
        /// The offending field, e.g. `convs[1].stride`.
        field: String,
        /// The offending value, as written.
        value: String,
        /// Why it is invalid.
        reason: String,
    },
    /// The bytes are not a valid safetensors file.
    #[error("not a valid safetensors file: {0}")]
    Safetensors(#[from] safetensors::SafeTensorError),
    /// A required metadata entry is missing or unreadable.
    #[error("safetensors metadata entry `{key}`: {reason}")]
    Metadata {
        /// The metadata key, e.g. `architecture`.
        key: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A tensor the network needs is absent from the file.
    #[error("tensor `{0}` is missing from the file")]
    MissingTensor(String),
    /// A tensor has a dtype other than F32.
    #[error("tensor `{name}` has dtype {dtype}, expected F32")]
    WrongDtype {
        /// Tensor name.
        name: String,
        /// The dtype found in the file.
        dtype: String,
    },
    /// The file's architecture or a tensor's shape differs from the network's.
    #[error("shape mismatch for `{name}`: the network has {expected:?}, the file has {found:?}")]
    ShapeMismatch {
        /// What was compared: a tensor name or `architecture`.
        name: String,
        /// The network's shape.
        expected: Vec<usize>,
        /// The file's shape.
        found: Vec<usize>,
    },
    /// The file describes a different architecture than the network it is loaded into.
    #[error("architecture mismatch: the network is {expected}, the file is {found}")]
    ArchitectureMismatch {
        /// The network's architecture (JSON).
        expected: String,
        /// The file's architecture (JSON).
        found: String,
    },
}

/// Shorthand used by the config validation.
pub(crate) fn invalid(field: impl Into<String>, value: impl ToString, reason: &str) -> NnError {
    NnError::InvalidConfig {
        field: field.into(),
        value: value.to_string(),
        reason: reason.to_string(),
    }
}
