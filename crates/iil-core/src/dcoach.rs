//! D-COACH (thesis Table 3.1): corrective feedback in action space.
//!
//! ```text
//! for t = 1, 2, ...:
//!     a_t = π(o_t)                                   act
//!     if h_t present:                                feedback
//!         a_target = mapping(a_t, h_t, e)            label  (clip(a_t + e·h_t), one-hot, ...)
//!         update π on (o_t, a_target)                learn: immediate updates
//!         update π on minibatches from B             learn: batch updates
//!         append (o_t, a_target) to B                learn
//!     if t mod b == 0: update π on a minibatch       step_done
//! ```

use serde::{Deserialize, Serialize};

use crate::agent::{Agent, Mode, Moment, Transition};
use crate::config::{LearnerConfig, validate_error_constant};
use crate::learner_agent::LearnerAgent;
use crate::{Action, ActionSpace, CoreError, Feedback, Label, PolicyLearner, Updates};

impl crate::Algorithm for DCoachConfig {
    const FEEDBACK: crate::FeedbackKind = crate::FeedbackKind::Action;

    fn agent(
        self,
        obs_dim: usize,
        space: ActionSpace,
        _features: impl FnOnce() -> Box<dyn crate::tips::StateFeatures>,
        seed: u64,
    ) -> Result<Box<dyn Agent>, CoreError> {
        Ok(Box::new(DCoach::new(obs_dim, space, self, seed)?))
    }
}

/// D-COACH's hyperparameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DCoachConfig {
    /// Error constant e: the size of one correction in action units (unused for discrete
    /// labels, which are the corrected action itself).
    pub error_constant: f32,
    /// Policy, buffer B, N, K, b and updates per event.
    pub learner: LearnerConfig,
}

impl DCoachConfig {
    /// Checks every field for `space`; errors name the field.
    pub fn validate(&self, space: &ActionSpace) -> Result<(), CoreError> {
        validate_error_constant("error_constant", self.error_constant)?;
        self.learner.validate("learner", space)
    }
}

/// A D-COACH agent.
#[derive(Clone, Debug)]
pub struct DCoach {
    core: LearnerAgent<DCoachConfig>,
}

impl DCoach {
    /// A fresh agent for `obs_dim` observations in `space`; `seed` seeds its one PRNG.
    pub fn new(
        obs_dim: usize,
        space: ActionSpace,
        config: DCoachConfig,
        seed: u64,
    ) -> Result<Self, CoreError> {
        space.validate("space")?;
        config.validate(&space)?;
        let core = LearnerAgent::new(obs_dim, space, config, |c| &c.learner, seed)?;
        Ok(DCoach { core })
    }

    /// The policy learner (π, its optimiser, B).
    pub fn learner(&self) -> &PolicyLearner {
        &self.core.learner
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.core.t
    }
}

impl Agent for DCoach {
    fn algorithm(&self) -> &'static str {
        "d-coach"
    }

    fn act(&mut self, obs: &[f32], mode: Mode) -> Result<Action, CoreError> {
        self.core.act(obs, mode)
    }

    fn label(&mut self, at: Moment<'_>, feedback: &Feedback) -> Result<Label, CoreError> {
        match feedback {
            Feedback::Action(correction) => {
                let target = correction.label(
                    at.action,
                    self.core.id.config.error_constant,
                    &self.core.id.space,
                )?;
                Ok(Label::action(target))
            }
            other => Err(CoreError::Feedback {
                algorithm: "D-COACH",
                feedback: other.kind(),
                reason: "D-COACH learns from action-space corrections".into(),
            }),
        }
    }

    fn learn(&mut self, obs: &[f32], label: &Label) -> Result<Updates, CoreError> {
        self.core.learn(obs, label)
    }

    fn set_group(&mut self, group: u16) {
        self.core.learner.set_group(group);
    }

    fn step_done(&mut self, _transition: Transition<'_>) -> Result<Updates, CoreError> {
        Ok(self.core.step_done())
    }

    fn end_episode(&mut self) -> Result<Updates, CoreError> {
        Ok(Updates::default())
    }

    fn save(&self) -> Result<Vec<u8>, CoreError> {
        self.core.save(self.algorithm())
    }

    fn load(&mut self, checkpoint: &[u8]) -> Result<(), CoreError> {
        self.core.load(self.algorithm(), checkpoint)
    }
}
