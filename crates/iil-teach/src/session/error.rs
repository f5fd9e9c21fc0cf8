//! Everything a run can fail with.

use iil_core::CoreError;
use iil_envs::EnvError;

use crate::log::LogError;
use crate::run_config::ConfigError;
use crate::teacher::TeacherError;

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
}
