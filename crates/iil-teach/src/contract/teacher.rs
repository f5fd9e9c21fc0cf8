//! Who gives feedback in the teaching loop, and what they see.

use iil_core::{Action, Feedback};
use iil_envs::Env;

use super::{Observer, TeacherError};
use crate::records::FeedbackSource;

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

/// Who gives feedback in the teaching loop. A teacher is also an [`Observer`] of the session:
/// in-process teachers see the env through [`TeacherView`] and ignore the events (an empty
/// `impl Observer`); the daemon's remote teacher relays them to its client and the client's
/// control messages back as [`Requests`](super::Requests).
pub trait Teacher: Observer {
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
}
