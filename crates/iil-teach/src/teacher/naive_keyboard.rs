//! The naive keyboard corrector (`docs/teachers.md`, "Naive keyboard corrector"): a non-expert at
//! Reacher's keyboard.

use iil_core::Feedback;
use iil_envs::{Env, Key, Keys};

use super::{GoalView, TeacherKind};
use crate::contract::{Observer, Teacher, TeacherError, TeacherView};
use crate::convert::action_correction;
use crate::person::{Person, Signal, View};

/// Presses keys from the Cartesian direction of the goal seen from the fingertip (goal to the
/// left → LEFT, above → UP); the env's joint-based key mapping turns them into action
/// corrections — right in some arm poses, wrong in others (thesis 5.3.1).
pub struct NaiveKeyboard {
    person: Person,
    goal: GoalView,
    fine: f32,
}

impl NaiveKeyboard {
    /// The naive corrector of `env` (which must expose the goal and fingertip in its state).
    pub fn new(person: Person, env: &dyn Env, fine: f32) -> Result<Self, TeacherError> {
        Ok(NaiveKeyboard {
            person,
            goal: GoalView::new(env, TeacherKind::NaiveKeyboard.name())?,
            fine,
        })
    }
}

/// The arrow keys pointing along `h` (x: LEFT / RIGHT, y: DOWN / UP).
pub(super) fn arrow_keys(h: &[f32]) -> Keys {
    let axis = |v: f32, negative, positive| match v {
        v if v > 0.0 => Some(positive),
        v if v < 0.0 => Some(negative),
        _ => None,
    };
    let pressed: Vec<Key> = [
        axis(h[0], Key::Left, Key::Right),
        axis(h[1], Key::Down, Key::Up),
    ]
    .into_iter()
    .flatten()
    .collect();
    Keys::new(&pressed)
}

impl Observer for NaiveKeyboard {}

impl Teacher for NaiveKeyboard {
    fn new_episode(&mut self) {
        self.person.new_episode();
    }

    fn feedback(&mut self, view: TeacherView<'_>) -> Result<Option<Feedback>, TeacherError> {
        let shown = View::Difference(self.goal.offset(view.env));
        let Some(Signal::Signs(h)) = self.person.decide(view.t, shown) else {
            return Ok(None);
        };
        let keys = arrow_keys(&h);
        Ok(view
            .env
            .feedback()
            .action_correction(keys, self.fine)
            .map(|c| Feedback::Action(action_correction(c))))
    }
}
