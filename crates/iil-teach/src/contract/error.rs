//! Everything a run can fail with, by who failed.

use std::path::{Path, PathBuf};

use iil_core::CoreError;
use iil_envs::EnvError;

use crate::person::PersonError;

/// A configuration value that is wrong; the message names its key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("config key `{key}`: {reason}")]
pub struct ConfigError {
    /// The key (`episodes`, `teacher.kind`, `algorithm.config`, ...).
    pub key: String,
    /// What is wrong.
    pub reason: String,
}

impl ConfigError {
    /// An error about `key`.
    pub fn new(key: impl Into<String>, reason: impl Into<String>) -> Self {
        ConfigError {
            key: key.into(),
            reason: reason.into(),
        }
    }
}

/// Why a teacher could not be built or could not answer.
#[derive(Debug, thiserror::Error)]
pub enum TeacherError {
    /// The person model's knobs are out of range.
    #[error(transparent)]
    Person(#[from] PersonError),
    /// A clone of the env refused the teacher's try-out step.
    #[error("trying an action on a clone of the env: {0}")]
    Env(#[from] EnvError),
    /// The teacher outside the process could not be reached.
    #[error("teacher connection: {0}")]
    Connection(String),
    /// This teacher cannot teach in this env.
    #[error("teacher {kind}: {reason}")]
    Unsupported {
        /// The teacher kind.
        kind: &'static str,
        /// Why not.
        reason: String,
    },
    /// A teacher outside this crate (a Python callable behind the bindings) failed.
    #[error("teacher {teacher}: {reason}")]
    External {
        /// Which teacher.
        teacher: String,
        /// What went wrong.
        reason: String,
    },
}

/// Everything writing or reading a log can fail with.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("{}: {source}", path.display())]
    /// A file could not be opened, created or written.
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    #[error("reading the log: {0}")]
    /// The input could not be read.
    Read(std::io::Error),
    #[error("MCAP: {0}")]
    /// The `mcap` crate refused a record.
    Mcap(#[from] mcap::McapError),
    #[error("cannot encode a {topic} message as JSON: {source}")]
    /// A record could not be encoded.
    Json {
        /// The channel it was for.
        topic: &'static str,
        /// What serde_json said.
        source: serde_json::Error,
    },
    #[error("not an MCAP file: {0}")]
    /// The input does not start like an MCAP file.
    NotMcap(String),
    #[error("{}: the output is the input file; choose another output path", .0.display())]
    /// `recover` was asked to write over its input.
    SameFile(PathBuf),
}

impl LogError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        LogError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The configuration is wrong.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The env refused.
    #[error("env: {0}")]
    Env(#[from] EnvError),
    /// The algorithm refused.
    #[error("agent: {0}")]
    Core(#[from] CoreError),
    /// The teacher could not answer.
    #[error(transparent)]
    Teacher(#[from] TeacherError),
    /// The log could not be written.
    #[error("log: {0}")]
    Log(#[from] LogError),
    /// An observer could not write its output (a progress display's terminal).
    #[error("writing {what}: {source}")]
    Output {
        /// What was being written.
        what: &'static str,
        /// What the system said.
        source: std::io::Error,
    },
}
