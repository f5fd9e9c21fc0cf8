//! Teachers: who gives feedback in the teaching loop. A [`Teacher`] sees what a person at the
//! screen would see ([`TeacherView`]: the env, which it may clone to try actions, the
//! observation, the agent's proposed action) and answers with at most one [`Feedback`] per
//! step. The loop does not know whether the teacher runs in-process or behind the daemon's
//! protocol.
//!
//! The scripted teachers of `docs/teachers.md` are the env's expert seen through a [`Person`]
//! model (p(t), dead zone, error rate, delay, press duration):
//!
//! | kind | feedback | for |
//! |---|---|---|
//! | [`ActionCorrector`] | h = sign(a_expert − a_agent) outside the dead zone; discrete: the expert's action | D-COACH |
//! | [`NaiveKeyboard`] | keys from the Cartesian direction of the goal, through the env's joint key mapping | D-COACH on Reacher |
//! | [`StateCorrector`] | h_k = sign(φ_k(s'_expert) − φ_k(s'_agent)); Reacher: sign(goal − fingertip) | TIPS |
//! | [`Intervener`] | the expert's action when the agent's differs, held for `min_steps` | HG-DAgger, BC |
//! | [`DirectController`] | the person driving the env with its keys, every step | HG-DAgger, BC (the comparison row) |

mod action_corrector;
mod config;
mod direct;
mod goal;
mod intervener;
mod naive_keyboard;
mod state_corrector;
mod two_level;

pub use action_corrector::ActionCorrector;
pub use config::{PersonOverrides, TeacherConfig, TeacherKind};
pub use direct::DirectController;
pub use goal::GoalView;
pub use intervener::Intervener;
pub use naive_keyboard::NaiveKeyboard;
pub use state_corrector::StateCorrector;

use iil_core::{Action, Feedback};
use iil_envs::{Env, EnvError};

use crate::person::PersonError;
use crate::records::FeedbackSource;
use crate::session::{Requests, SessionEvent};

/// What a teacher sees at one step of a taught episode.
#[derive(Clone, Copy)]
pub struct TeacherView<'a> {
    /// The env as it is now (before the step); clone it to try actions.
    pub env: &'a dyn Env,
    /// The agent's observation.
    pub obs: &'a [f32],
    /// The action the agent proposes.
    pub proposed: &'a Action,
    /// The global count of taught steps (the person model's t).
    pub t: u64,
}

/// Why a teacher could not be built or could not answer.
#[derive(Debug, thiserror::Error)]
pub enum TeacherError {
    /// The person model's knobs are out of range.
    #[error(transparent)]
    Person(#[from] PersonError),
    /// A clone of the env refused the teacher's try-out step.
    #[error("trying an action on a clone of the env: {0}")]
    Env(#[from] EnvError),
    /// The teacher outside the process could not be reached.
    #[error("teacher connection: {0}")]
    Connection(String),
    /// This teacher cannot teach in this env.
    #[error("teacher {kind}: {reason}")]
    Unsupported {
        /// The teacher kind.
        kind: &'static str,
        /// Why not.
        reason: String,
    },
    /// A teacher outside this crate (a Python callable behind the bindings) failed.
    #[error("teacher {teacher}: {reason}")]
    External {
        /// Which teacher.
        teacher: String,
        /// What went wrong.
        reason: String,
    },
}

/// Who gives feedback in the teaching loop.
pub trait Teacher: Send {
    /// The teacher's kind, for logs.
    fn kind(&self) -> TeacherKind;

    /// A new taught episode starts (a person forgets what they saw and releases keys).
    fn new_episode(&mut self);

    /// The feedback for the step shown in `view`, if any.
    fn feedback(&mut self, view: TeacherView<'_>) -> Result<Option<Feedback>, TeacherError>;

    /// The feedback at one of the ticks after the episode ended (`env` as the episode left
    /// it, global taught step `t`): a teacher that reacts late is still correcting the
    /// episode's last steps. The loop asks `credit_delay` times and credits each answer into
    /// the ended episode. Default: none.
    fn feedback_after_end(
        &mut self,
        env: &dyn Env,
        t: u64,
    ) -> Result<Option<Feedback>, TeacherError> {
        let _ = (env, t);
        Ok(None)
    }

    /// Who gave the feedback [`Teacher::feedback`] returned last (default: a scripted teacher).
    fn source(&self) -> FeedbackSource {
        FeedbackSource::Scripted
    }

    /// Something happened in the session (every step of every phase, episode ends,
    /// evaluations); returns what the teacher asks of the session. In-process teachers see
    /// the env through [`TeacherView`] and need none of it (the default: ask nothing); the
    /// daemon's remote teacher streams it to its client.
    fn shown(&mut self, event: SessionEvent<'_>) -> Result<Requests, TeacherError> {
        let _ = event;
        Ok(Requests::default())
    }
}

/// Per component: `Some(h)` where the person's signs are non-zero (the corrected ones).
fn corrected(h: &[f32]) -> Vec<Option<f32>> {
    h.iter().map(|&x| (x != 0.0).then_some(x)).collect()
}

/// The number of actions of a discrete action space (1 for a box: no discrete choice).
fn discrete_n(env: &dyn Env) -> usize {
    match env.spec().action_space {
        iil_envs::Space::Discrete { n } => n,
        _ => 1,
    }
}

/// `desired − current`, per component of two continuous actions (empty for discrete ones).
fn difference(desired: &Action, current: &Action) -> Vec<f32> {
    match (desired, current) {
        (Action::Continuous(d), Action::Continuous(c)) => {
            d.iter().zip(c).map(|(d, c)| d - c).collect()
        }
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests;
