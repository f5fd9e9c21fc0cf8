//! The one error type of the environments.

/// Everything an environment can refuse. Every message names the env.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    #[error("{env}: action {value} is not in the action space {space}: {reason}")]
    BadAction {
        env: String,
        space: String,
        value: String,
        reason: String,
    },
    #[error("unknown env id {id:?}; known ids: {known}")]
    UnknownId { id: String, known: String },
    #[error("{env}: bad option: {message}")]
    BadOption { env: String, message: String },
    #[error("{env}: step() called before reset() or after the episode ended; call reset()")]
    NeedsReset { env: String },
    #[error("{file}: {message}")]
    Model { file: String, message: String },
}

impl EnvError {
    /// `id` is not a registered id; the message lists those that are.
    pub fn unknown_id(id: &str) -> Self {
        EnvError::UnknownId {
            id: id.to_string(),
            known: crate::ids().collect::<Vec<_>>().join(", "),
        }
    }

    /// `step()` of env `id` with no episode running.
    pub fn needs_reset(id: &str) -> Self {
        EnvError::NeedsReset {
            env: id.to_string(),
        }
    }
}
