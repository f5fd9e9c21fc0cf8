//! The `iil.config` metadata record read back: the parts of a run's configuration that
//! rebuild its agent ([`final_agent`](super::final_agent)) and replay its env (`replay`).

use serde::Deserialize;

use crate::algorithm::AlgorithmName;

/// The parts of the `iil.config` record's `config` a run is rebuilt from.
#[derive(Clone, Debug, Deserialize)]
pub(crate) struct LoggedRun {
    /// The env id.
    pub env: String,
    /// The env's construction options.
    #[serde(default)]
    pub env_options: iil_envs::Options,
    /// The test phase's replacements of `env_options`' keys.
    #[serde(default)]
    pub test_env_options: iil_envs::Options,
    /// The algorithm and its full config.
    pub algorithm: LoggedAlgorithm,
    /// The run's seed (the env's first reset).
    pub seed: u64,
}

/// The `algorithm` of an `iil.config` record.
#[derive(Clone, Debug, Deserialize)]
pub(crate) struct LoggedAlgorithm {
    /// Its name.
    pub name: AlgorithmName,
    /// Its full core config.
    pub config: serde_json::Value,
}

impl LoggedRun {
    /// The run of an `iil.config` record's `config` (JSON); the error names the record.
    pub fn parse(config: &str) -> Result<Self, String> {
        serde_json::from_str(config).map_err(|e| format!("the iil.config record: {e}"))
    }
}
