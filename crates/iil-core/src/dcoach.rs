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

use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use crate::agent::{Agent, Mode, Moment, Transition};
use crate::config::{LearnerConfig, validate_error_constant};
use crate::{
    Action, ActionSpace, CoreError, Feedback, Label, PolicyLearner, Updates,
    learner::{Append, load_learner_agent, save_learner_agent},
};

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

/// What a D-COACH checkpoint must match.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Identity {
    obs_dim: usize,
    space: ActionSpace,
    config: DCoachConfig,
}

/// A D-COACH agent.
#[derive(Clone, Debug)]
pub struct DCoach {
    id: Identity,
    learner: PolicyLearner,
    rng: Pcg64,
    /// Steps taken (Table 3.1's t).
    t: u64,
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
        let (learner, rng) = PolicyLearner::seeded(obs_dim, &space, &config.learner, seed)?;
        Ok(DCoach {
            id: Identity {
                obs_dim,
                space,
                config,
            },
            learner,
            rng,
            t: 0,
        })
    }

    /// The policy learner (π, its optimiser, B).
    pub fn learner(&self) -> &PolicyLearner {
        &self.learner
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.t
    }
}

impl Agent for DCoach {
    fn algorithm(&self) -> &'static str {
        "d-coach"
    }

    fn act(&mut self, obs: &[f32], mode: Mode) -> Result<Action, CoreError> {
        self.learner.act(obs, mode, &mut self.rng)
    }

    fn label(&mut self, at: Moment<'_>, feedback: &Feedback) -> Result<Label, CoreError> {
        match feedback {
            Feedback::Action(correction) => {
                let target =
                    correction.label(at.action, self.id.config.error_constant, &self.id.space)?;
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
        self.learner
            .learn(obs, &label.action, Append::AfterUpdates, &mut self.rng)
    }

    fn step_done(&mut self, _transition: Transition<'_>) -> Result<Updates, CoreError> {
        self.t += 1;
        Ok(self.learner.interval_update(self.t, &mut self.rng))
    }

    fn end_episode(&mut self) -> Result<Updates, CoreError> {
        Ok(Updates::default())
    }

    fn save(&self) -> Result<Vec<u8>, CoreError> {
        let (id, t) = (&self.id, Some(self.t));
        save_learner_agent(self.algorithm(), id, t, &self.rng, &self.learner)
    }

    fn load(&mut self, checkpoint: &[u8]) -> Result<(), CoreError> {
        let algorithm = self.algorithm();
        let (id, t) = (&self.id, Some(&mut self.t));
        load_learner_agent(
            checkpoint,
            algorithm,
            id,
            t,
            &mut self.rng,
            &mut self.learner,
        )
    }
}
