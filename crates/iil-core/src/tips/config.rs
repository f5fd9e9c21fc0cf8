//! TIPS' hyperparameters.

use serde::{Deserialize, Serialize};

use super::{ActionEncoder, Candidates, DynamicsConfig, QpConfig, QpEncoder, SamplingEncoder};
use crate::config::{LearnerConfig, validate_error_constant};
use crate::{ActionSpace, CoreError};

/// Which `ActionEncoder` TIPS uses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum EncoderConfig {
    /// The thesis' encoder: the cheapest of these candidates.
    Sampling {
        /// The candidate actions.
        candidates: Candidates,
    },
    /// The QP on the linearised model (continuous spaces).
    Qp(QpConfig),
}

impl EncoderConfig {
    /// Checks the encoder against `space`; errors name `field`.
    pub fn validate(&self, field: &str, space: &ActionSpace) -> Result<(), CoreError> {
        match self {
            EncoderConfig::Sampling { candidates } => {
                candidates.validate(&format!("{field}.candidates"), space)
            }
            EncoderConfig::Qp(qp) => qp.validate(field, space),
        }
    }

    /// The encoder this config describes.
    pub fn build(&self) -> Box<dyn ActionEncoder> {
        match self {
            EncoderConfig::Sampling { candidates } => {
                Box::new(SamplingEncoder::new(candidates.clone()))
            }
            EncoderConfig::Qp(qp) => Box::new(QpEncoder::new(qp.clone())),
        }
    }
}

/// TIPS (thesis Table 4.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TipsConfig {
    /// e per feature of φ: s_des_k = φ_k(s) + e_k·h_k.
    pub error_constant: Vec<f32>,
    /// Policy, demo buffer D, N, K, b and updates per event.
    pub learner: LearnerConfig,
    /// The forward dynamics model and its buffer E.
    pub dynamics: DynamicsConfig,
    /// How s_des becomes an action.
    pub encoder: EncoderConfig,
}

impl TipsConfig {
    /// Checks every field for `space` and `features` features; errors name the field.
    pub fn validate(&self, space: &ActionSpace, features: usize) -> Result<(), CoreError> {
        if self.error_constant.len() != features {
            return Err(CoreError::config(
                "error_constant",
                format!(
                    "has {} values, φ has {features} features",
                    self.error_constant.len()
                ),
            ));
        }
        for (i, &e) in self.error_constant.iter().enumerate() {
            validate_error_constant(&format!("error_constant[{i}]"), e)?;
        }
        self.learner.validate("learner", space)?;
        self.dynamics.validate("dynamics")?;
        self.encoder.validate("encoder", space)
    }
}
