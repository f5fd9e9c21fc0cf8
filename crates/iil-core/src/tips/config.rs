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

/// Whose features the correction h moves: s_des = φ(reference) + e·h.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CorrectionReference {
    /// The thesis (Table 4.1): s_des_k = φ_k(s_t) + e_k·h_k for the corrected features; the
    /// others stay out of the internal cost.
    #[default]
    Current,
    /// Beyond the thesis: s_des_k = φ_k(f(s_t, a_t)) + e_k·h_k for every feature (h_k = 0
    /// where uncorrected), the model's next state under the policy's proposed action a_t. For
    /// a teacher whose h compares next states (the look-ahead state corrector: sign(φ(s'_expert)
    /// − φ(s'_agent))), this is the state the correction is about: e is then a step within one
    /// step's reach and the uncorrected features keep what a_t would do, as D-COACH's
    /// a_t + e·h does in action space.
    PredictedNext,
}

impl crate::Algorithm for TipsConfig {
    const FEEDBACK: crate::FeedbackKind = crate::FeedbackKind::State;

    fn agent(
        self,
        obs_dim: usize,
        space: crate::ActionSpace,
        features: impl FnOnce() -> Box<dyn super::StateFeatures>,
        seed: u64,
    ) -> Result<Box<dyn crate::Agent>, crate::CoreError> {
        Ok(Box::new(super::Tips::new(
            obs_dim,
            space,
            features(),
            self,
            seed,
        )?))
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
    /// Whose features the correction moves (default: the thesis' current state).
    #[serde(default)]
    pub reference: CorrectionReference,
}

impl TipsConfig {
    /// TIPS with error constants `error_constant`, the policy's `learner`, the FDM
    /// `dynamics`, the sampling encoder over `candidates` and corrections from the current
    /// state (the thesis' encoder and reference).
    pub fn new(
        error_constant: Vec<f32>,
        learner: LearnerConfig,
        dynamics: DynamicsConfig,
        candidates: Candidates,
    ) -> Self {
        TipsConfig {
            error_constant,
            learner,
            dynamics,
            encoder: EncoderConfig::Sampling { candidates },
            reference: CorrectionReference::Current,
        }
    }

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
