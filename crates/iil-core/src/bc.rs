//! Behavioural cloning (thesis 5.5's "the human performs the task directly"): π is fit on a
//! fixed set of teacher demonstrations. Demonstrations come from [`Bc::add_demonstration`] or
//! from interventions during teacher-driven episodes; each episode end fits π for `epochs`
//! epochs of ⌈|D| / N⌉ minibatch updates.

use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use crate::agent::{Agent, Mode, Moment, Transition};
use crate::config::{AdamConfig, LearnerConfig, NetworkConfig};
use crate::hg_dagger::intervention_label;
use crate::learner_agent::{Identity, load_learner_agent, save_learner_agent};
use crate::{Action, ActionSpace, CoreError, Exploration, Feedback, Label, PolicyLearner, Updates};

impl crate::Algorithm for BcConfig {
    const FEEDBACK: crate::FeedbackKind = crate::FeedbackKind::Intervention;

    fn agent(
        self,
        obs_dim: usize,
        space: ActionSpace,
        _features: impl FnOnce() -> Box<dyn crate::tips::StateFeatures>,
        seed: u64,
    ) -> Result<Box<dyn Agent>, CoreError> {
        Ok(Box::new(Bc::new(obs_dim, space, self, seed)?))
    }
}

/// BC's hyperparameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BcConfig {
    /// The policy network.
    pub policy: NetworkConfig,
    /// The policy's optimiser.
    pub optimizer: AdamConfig,
    /// Minibatch size N.
    pub batch_size: usize,
    /// Demonstrations kept (oldest out first).
    pub buffer_capacity: usize,
    /// Epochs per fit.
    pub epochs: usize,
}

impl BcConfig {
    /// Policy `hidden`, batch N, 20000 demonstrations, 10 epochs per fit, Adam 1e-3.
    pub fn new(hidden: &[usize], batch_size: usize) -> Self {
        BcConfig {
            policy: NetworkConfig::new(hidden),
            optimizer: AdamConfig::default(),
            batch_size,
            buffer_capacity: 20_000,
            epochs: 10,
        }
    }

    /// The learner that stores demonstrations and never updates on its own.
    fn learner(&self) -> LearnerConfig {
        LearnerConfig {
            policy: self.policy.clone(),
            optimizer: self.optimizer,
            batch_size: self.batch_size,
            buffer_capacity: self.buffer_capacity,
            update_interval: 1,
            immediate_updates: 0,
            batch_updates: 0,
            batch_updates_half_life: None,
            interval_updates: 0,
            exploration: Exploration::Mean,
            augment_shift: 0,
            balance_groups: false,
            average_decay: None,
        }
    }

    /// Checks every field; errors name the field.
    pub fn validate(&self, space: &ActionSpace) -> Result<(), CoreError> {
        self.learner().validate("", space).map_err(|e| match e {
            CoreError::Config { field, reason } => {
                CoreError::config(field.trim_start_matches('.'), reason)
            }
            other => other,
        })
    }
}

/// A BC agent.
#[derive(Clone, Debug)]
pub struct Bc {
    id: Identity<BcConfig>,
    learner: PolicyLearner,
    rng: Pcg64,
}

impl Bc {
    /// A fresh agent for `obs_dim` observations in `space`; `seed` seeds its one PRNG.
    pub fn new(
        obs_dim: usize,
        space: ActionSpace,
        config: BcConfig,
        seed: u64,
    ) -> Result<Self, CoreError> {
        space.validate("space")?;
        config.validate(&space)?;
        let (learner, rng) = PolicyLearner::seeded(obs_dim, &space, &config.learner(), seed)?;
        Ok(Bc {
            id: Identity {
                obs_dim,
                space,
                config,
            },
            learner,
            rng,
        })
    }

    /// Adds one demonstration (o, a).
    pub fn add_demonstration(&mut self, obs: &[f32], action: &Action) -> Result<(), CoreError> {
        self.id.space.check("demonstration", action)?;
        self.learner.store(obs, action)
    }

    /// Fits π for `epochs` epochs on the demonstrations.
    pub fn fit(&mut self) -> Updates {
        let n = self
            .learner
            .demos()
            .len()
            .div_ceil(self.id.config.batch_size);
        self.learner.fit(self.id.config.epochs * n, &mut self.rng)
    }

    /// The policy learner (π, its optimiser, the demonstrations).
    pub fn learner(&self) -> &PolicyLearner {
        &self.learner
    }
}

impl Agent for Bc {
    fn algorithm(&self) -> &'static str {
        "bc"
    }

    fn act(&mut self, obs: &[f32], mode: Mode) -> Result<Action, CoreError> {
        self.learner.act(obs, mode, &mut self.rng)
    }

    fn label(&mut self, _at: Moment<'_>, feedback: &Feedback) -> Result<Label, CoreError> {
        intervention_label("BC", feedback, &self.id.space)
    }

    fn learn(&mut self, obs: &[f32], label: &Label) -> Result<Updates, CoreError> {
        self.add_demonstration(obs, &label.action)?;
        Ok(Updates::default())
    }

    fn step_done(&mut self, _transition: Transition<'_>) -> Result<Updates, CoreError> {
        Ok(Updates::default())
    }

    fn end_episode(&mut self) -> Result<Updates, CoreError> {
        Ok(self.fit())
    }

    fn save(&self) -> Result<Vec<u8>, CoreError> {
        save_learner_agent(self.algorithm(), &self.id, None, &self.rng, &self.learner)
    }

    fn load(&mut self, checkpoint: &[u8]) -> Result<(), CoreError> {
        let algorithm = self.algorithm();
        let (id, rng, learner) = (&self.id, &mut self.rng, &mut self.learner);
        load_learner_agent(checkpoint, algorithm, id, None, rng, learner)
    }
}
