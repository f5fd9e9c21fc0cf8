//! The one small interface every algorithm implements, used by the teaching loop.
//!
//! Per control step the loop calls, in order:
//! 1. [`Agent::act`] on the observation (the proposed action a_t),
//! 2. if the teacher gave feedback, [`Agent::feedback`] on the [`Moment`] it is about — the
//!    returned label's action is executed instead of a_t,
//! 3. after the env step, [`Agent::step_done`] with the executed transition (t advances, the
//!    every-b-steps update runs),
//!
//! and [`Agent::end_episode`] after the last step of an episode. An agent that needs
//! random-policy data first ([`Agent::pretraining_steps`] > 0, TIPS) gets that many
//! transitions of `act(.., Mode::Random)` through [`Agent::pretrain`] before training.
//!
//! Feedback is split into [`Agent::label`] (build the label at a moment, no learning) and
//! [`Agent::learn`] (store and train on it), so a later credit delay can build the executed
//! label at step t and the learned one at step t − d from a history the loop keeps.

use serde::Serialize;

use crate::{Action, CoreError, Feedback, FeedbackReport, Label, Updates};

/// Which action [`Agent::act`] returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Training episodes: π(o), sampled if the config asks for it (thesis 5.4.4).
    Train,
    /// Evaluation episodes: the mean π(o).
    Eval,
    /// The random policy π_e of TIPS' pre-training: uniform in the action space.
    Random,
}

/// The step a feedback is about: what the agent observed and the action it proposed there.
#[derive(Clone, Copy, Debug)]
pub struct Moment<'a> {
    /// The observation o_t.
    pub obs: &'a [f32],
    /// The action the agent proposed at o_t (the executed one when sampled).
    pub action: &'a Action,
}

/// One executed env step (s, a, s').
#[derive(Clone, Copy, Debug)]
pub struct Transition<'a> {
    /// s_t.
    pub obs: &'a [f32],
    /// The action executed (the label when there was feedback).
    pub action: &'a Action,
    /// s_t+1.
    pub next_obs: &'a [f32],
}

/// An interactive imitation learning algorithm, as the teaching loop drives it.
pub trait Agent: Send {
    /// The algorithm's name (`"d-coach"`, `"tips"`, `"hg-dagger"`, `"bc"`).
    fn algorithm(&self) -> &'static str;

    /// The action for `obs` in `mode`. In `Mode::Eval` a function of `obs` alone (no draw
    /// from the PRNG, nothing kept between calls): the teaching loop asks it for the steps of
    /// several evaluation episodes interleaved, and must get what it would one episode after
    /// another.
    fn act(&mut self, obs: &[f32], mode: Mode) -> Result<Action, CoreError>;

    /// The label the teacher's `feedback` about `at` means (D-COACH: clip(a + e·h); TIPS: the
    /// encoded a_des; HG-DAgger, BC: the intervention). Does not learn.
    fn label(&mut self, at: Moment<'_>, feedback: &Feedback) -> Result<Label, CoreError>;

    /// Stores the pair (obs, label) and trains on it as the algorithm prescribes.
    fn learn(&mut self, obs: &[f32], label: &Label) -> Result<Updates, CoreError>;

    /// The teacher's feedback for the current step: the label at `at`, learned at `at.obs`.
    fn feedback(
        &mut self,
        at: Moment<'_>,
        feedback: &Feedback,
    ) -> Result<FeedbackReport, CoreError> {
        let label = self.label(at, feedback)?;
        let updates = self.learn(at.obs, &label)?;
        Ok(FeedbackReport { label, updates })
    }

    /// The group of the pairs learned from now on (the loop: the episode's target position,
    /// where the env has one), which `balance_groups` balances minibatches over. An agent
    /// that keeps no demo buffer ignores it.
    fn set_group(&mut self, group: u16) {
        let _ = group;
    }

    /// The env executed `transition`: t advances and the every-b-steps update runs.
    fn step_done(&mut self, transition: Transition<'_>) -> Result<Updates, CoreError>;

    /// The episode ended (HG-DAgger fits, TIPS updates its dynamics model).
    fn end_episode(&mut self) -> Result<Updates, CoreError>;

    /// Random-policy transitions wanted before training (TIPS' n_dyn; 0 for the others).
    fn pretraining_steps(&self) -> usize {
        0
    }

    /// One random-policy transition of the pre-training stage; after the last one the agent
    /// pre-trains and reports the updates made.
    fn pretrain(&mut self, transition: Transition<'_>) -> Result<Option<Updates>, CoreError> {
        let _ = transition;
        Err(CoreError::Feedback {
            algorithm: self.algorithm(),
            feedback: "pre-training",
            reason: "this algorithm has no pre-training stage".into(),
        })
    }

    /// The full state (weights, optimiser moments, buffers, counters, PRNG): loading it into an
    /// agent built from the same config continues bit for bit.
    fn save(&self) -> Result<Vec<u8>, CoreError>;

    /// Restores a state written by [`Agent::save`] of an agent with the same config.
    fn load(&mut self, checkpoint: &[u8]) -> Result<(), CoreError>;
}
