//! HG-DAgger (seed Table 1.1): when the teacher intervenes, its action is executed and stored
//! as the label; the agent's own actions are not stored; π is fit on the aggregate D every b
//! steps and at episode end.

use serde::{Deserialize, Serialize};

use crate::agent::{Agent, Mode, Moment, Transition};
use crate::config::LearnerConfig;
use crate::learner_agent::LearnerAgent;
use crate::{Action, ActionSpace, CoreError, Feedback, Label, PolicyLearner, Updates};

impl crate::Algorithm for HgDaggerConfig {
    const FEEDBACK: crate::FeedbackKind = crate::FeedbackKind::Intervention;

    fn agent(
        self,
        obs_dim: usize,
        space: ActionSpace,
        _features: impl FnOnce() -> Box<dyn crate::tips::StateFeatures>,
        seed: u64,
    ) -> Result<Box<dyn Agent>, CoreError> {
        Ok(Box::new(HgDagger::new(obs_dim, space, self, seed)?))
    }
}

/// HG-DAgger's hyperparameters. The learner's `interval_updates` are the minibatch updates
/// every b steps; its `immediate_updates` and `batch_updates` (0 in the plain algorithm) are
/// made on each intervention as in D-COACH.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HgDaggerConfig {
    /// Policy, D, N, K, b and updates per event.
    pub learner: LearnerConfig,
    /// Minibatch updates on D at each episode end.
    pub episode_updates: usize,
}

impl HgDaggerConfig {
    /// Policy `hidden`, batch N, K 4000, b 10: no update per intervention, 1 minibatch update
    /// every b steps, 100 at episode end.
    pub fn new(hidden: &[usize], batch_size: usize) -> Self {
        let mut learner = LearnerConfig::new(hidden, batch_size);
        learner.immediate_updates = 0;
        learner.batch_updates = 0;
        HgDaggerConfig {
            learner,
            episode_updates: 100,
        }
    }

    /// Checks every field for `space`; errors name the field.
    pub fn validate(&self, space: &ActionSpace) -> Result<(), CoreError> {
        self.learner.validate("learner", space)
    }
}

/// A HG-DAgger agent.
#[derive(Clone, Debug)]
pub struct HgDagger {
    core: LearnerAgent<HgDaggerConfig>,
}

impl HgDagger {
    /// A fresh agent for `obs_dim` observations in `space`; `seed` seeds its one PRNG.
    pub fn new(
        obs_dim: usize,
        space: ActionSpace,
        config: HgDaggerConfig,
        seed: u64,
    ) -> Result<Self, CoreError> {
        space.validate("space")?;
        config.validate(&space)?;
        let core = LearnerAgent::new(obs_dim, space, config, |c| &c.learner, seed)?;
        Ok(HgDagger { core })
    }

    /// The policy learner (π, its optimiser, D).
    pub fn learner(&self) -> &PolicyLearner {
        &self.core.learner
    }
}

/// The intervention in `feedback` as a label, checked against `space` (HG-DAgger and BC).
pub(crate) fn intervention_label(
    algorithm: &'static str,
    feedback: &Feedback,
    space: &ActionSpace,
) -> Result<Label, CoreError> {
    match feedback {
        Feedback::Intervention(action) => {
            space.check("intervention", action)?;
            Ok(Label::action(action.clone()))
        }
        other => Err(CoreError::Feedback {
            algorithm,
            feedback: other.kind(),
            reason: "it learns from the teacher's interventions".into(),
        }),
    }
}

impl Agent for HgDagger {
    fn algorithm(&self) -> &'static str {
        "hg-dagger"
    }

    fn act(&mut self, obs: &[f32], mode: Mode) -> Result<Action, CoreError> {
        self.core.act(obs, mode)
    }

    fn label(&mut self, _at: Moment<'_>, feedback: &Feedback) -> Result<Label, CoreError> {
        intervention_label("HG-DAgger", feedback, &self.core.id.space)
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
        let core = &mut self.core;
        Ok(core
            .learner
            .fit(core.id.config.episode_updates, &mut core.rng))
    }

    fn save(&self) -> Result<Vec<u8>, CoreError> {
        self.core.save(self.algorithm())
    }

    fn load(&mut self, checkpoint: &[u8]) -> Result<(), CoreError> {
        self.core.load(self.algorithm(), checkpoint)
    }
}
