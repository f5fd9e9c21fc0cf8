//! The one error type of the learning side.

/// Everything the algorithms can refuse. Messages name the bad field or value.
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// A configuration value is out of range.
    #[error("config field `{field}`: {reason}")]
    Config {
        /// The field's path in the config (`learner.batch_size`).
        field: String,
        /// What is wrong with its value.
        reason: String,
    },
    /// A slice or action has the wrong length or kind for this agent.
    #[error("{what}: expected {expected}, got {got}")]
    Shape {
        /// What has the wrong shape.
        what: String,
        /// The shape wanted.
        expected: String,
        /// The shape given.
        got: String,
    },
    /// A feedback the algorithm cannot use (e.g. a state correction given to D-COACH).
    #[error("{algorithm} cannot use {feedback} feedback: {reason}")]
    Feedback {
        /// The algorithm refusing.
        algorithm: &'static str,
        /// The kind of feedback.
        feedback: &'static str,
        /// Why it cannot be used.
        reason: String,
    },
    /// A checkpoint that cannot be read back into this agent.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// The QP solver failed.
    #[error("QP encoder: {0}")]
    Solver(String),
    /// A network refused its data (shape mismatch, unreadable weights).
    #[error("network {name}: {message}")]
    Network {
        /// Which network (`policy`, `dynamics`).
        name: String,
        /// The network's error.
        message: String,
    },
}

impl CoreError {
    /// A [`CoreError::Config`] naming `field`.
    pub fn config(field: impl Into<String>, reason: impl Into<String>) -> Self {
        CoreError::Config {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// A [`CoreError::Shape`] about `what`.
    pub fn shape(what: impl Into<String>, expected: impl ToString, got: impl ToString) -> Self {
        CoreError::Shape {
            what: what.into(),
            expected: expected.to_string(),
            got: got.to_string(),
        }
    }
}
