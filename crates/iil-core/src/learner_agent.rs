//! `LearnerAgent`: the state of an agent made of one policy learner (D-COACH, HG-DAgger), the
//! parts of the `Agent` interface they share, and the checkpoint of such agents (also BC's).

use rand_pcg::Pcg64;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;

use crate::agent::Mode;
use crate::checkpoint::{CheckpointReader, CheckpointWriter};
use crate::config::LearnerConfig;
use crate::learner::Append;
use crate::{Action, ActionSpace, CoreError, Label, PolicyLearner, Updates};

/// What a checkpoint must match: the sizes and the config the agent was built with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Identity<C> {
    pub obs_dim: usize,
    pub space: ActionSpace,
    pub config: C,
}

/// An agent's identity, its learner, its one PRNG and its step count t.
#[derive(Clone, Debug)]
pub(crate) struct LearnerAgent<C> {
    pub id: Identity<C>,
    pub learner: PolicyLearner,
    pub rng: Pcg64,
    /// Steps taken (Table 3.1's t).
    pub t: u64,
}

impl<C: Clone + Debug + PartialEq + Serialize + DeserializeOwned> LearnerAgent<C> {
    /// A fresh agent (`space` and `config` validated) whose learner is `learner(&config)`;
    /// `seed` seeds its PRNG.
    pub fn new(
        obs_dim: usize,
        space: ActionSpace,
        config: C,
        learner: fn(&C) -> &LearnerConfig,
        seed: u64,
    ) -> Result<Self, CoreError> {
        let (learner, rng) = PolicyLearner::seeded(obs_dim, &space, learner(&config), seed)?;
        Ok(LearnerAgent {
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

    /// `Agent::act`.
    pub fn act(&mut self, obs: &[f32], mode: Mode) -> Result<Action, CoreError> {
        self.learner.act(obs, mode, &mut self.rng)
    }

    /// `Agent::learn`: the pair joins D after the updates on it.
    pub fn learn(&mut self, obs: &[f32], label: &Label) -> Result<Updates, CoreError> {
        self.learner
            .learn(obs, &label.action, Append::AfterUpdates, &mut self.rng)
    }

    /// `Agent::step_done`: t advances and the every-b-steps update runs.
    pub fn step_done(&mut self) -> Updates {
        self.t += 1;
        self.learner.interval_update(self.t, &mut self.rng)
    }

    /// `Agent::save`.
    pub fn save(&self, algorithm: &str) -> Result<Vec<u8>, CoreError> {
        save_learner_agent(algorithm, &self.id, Some(self.t), &self.rng, &self.learner)
    }

    /// `Agent::load`.
    pub fn load(&mut self, algorithm: &str, checkpoint: &[u8]) -> Result<(), CoreError> {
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

/// Checkpoints an agent made of one learner (D-COACH, HG-DAgger, BC): its `identity` (what a
/// checkpoint must match), its step count where it counts steps, its PRNG and the learner.
pub(crate) fn save_learner_agent(
    algorithm: &str,
    identity: &impl Serialize,
    steps: Option<u64>,
    rng: &Pcg64,
    learner: &PolicyLearner,
) -> Result<Vec<u8>, CoreError> {
    let mut w = CheckpointWriter::new(algorithm);
    w.json("identity", identity)?;
    if let Some(t) = steps {
        w.json("t", &t)?;
    }
    w.json("rng", rng)?;
    learner.save(&mut w, "policy");
    w.finish()
}

/// Restores what [`save_learner_agent`] wrote; changes nothing on error.
pub(crate) fn load_learner_agent<I: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug>(
    checkpoint: &[u8],
    algorithm: &str,
    identity: &I,
    steps: Option<&mut u64>,
    rng: &mut Pcg64,
    learner: &mut PolicyLearner,
) -> Result<(), CoreError> {
    let r = CheckpointReader::new(checkpoint, algorithm)?;
    r.expect_json("identity", identity)?;
    let mut loaded = learner.clone();
    loaded.load(&r, "policy")?;
    let t = match steps {
        Some(_) => Some(r.json("t")?),
        None => None,
    };
    let loaded_rng = r.json("rng")?;
    (*learner, *rng) = (loaded, loaded_rng);
    if let (Some(steps), Some(t)) = (steps, t) {
        *steps = t;
    }
    Ok(())
}
