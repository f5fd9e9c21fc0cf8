//! The direct controller (thesis 5.5): the person model driving the env itself.

use iil_core::{Action, ActionSpace, Feedback};
use iil_envs::Env;

use super::{TeacherKind, discrete_n};
use crate::contract::{Observer, Teacher, TeacherError, TeacherView};
use crate::convert::{action_space, to_core_action};
use crate::person::{Person, Signal, View};

/// The person pressing the env's action keys, ignoring the agent: every step's action is theirs
/// (an intervention at every step, so the returns of the taught episodes are the person's).
///
/// Discrete: a decision switches to the expert's action as the person sees it (wrong now and
/// then, late by the delay); without one the last key stays pressed (action 0 before the
/// first). Continuous: keys are
/// bang-bang, a component whose expert value is outside the dead zone gets the bound on its
/// side, the others 0 (keys released), and nothing is pressed without a decision.
pub struct DirectController {
    person: Person,
    space: ActionSpace,
    held: Option<Action>,
}

impl DirectController {
    /// The person driving `env`.
    pub fn new(person: Person, env: &dyn Env) -> Result<Self, TeacherError> {
        let space = action_space(env.spec().id, &env.spec().action_space).map_err(|e| {
            TeacherError::Unsupported {
                kind: TeacherKind::DirectController.name(),
                reason: e.to_string(),
            }
        })?;
        Ok(DirectController {
            person,
            space,
            held: None,
        })
    }

    fn keys_to_action(&self, h: &[f32]) -> Action {
        let ActionSpace::Box { low, high } = &self.space else {
            return Action::Discrete(0);
        };
        Action::Continuous(
            h.iter()
                .zip(low.iter().zip(high))
                .map(|(&h, (&l, &u))| match h {
                    h if h > 0.0 => u,
                    h if h < 0.0 => l,
                    _ => 0.0f32.clamp(l, u),
                })
                .collect(),
        )
    }
}

impl Observer for DirectController {}

impl Teacher for DirectController {
    fn new_episode(&mut self) {
        self.person.new_episode();
        self.held = None;
    }

    fn feedback(&mut self, view: TeacherView<'_>) -> Result<Option<Feedback>, TeacherError> {
        let expert = to_core_action(&view.env.expert());
        let action = match expert {
            Action::Discrete(desired) => {
                let current = match self.held {
                    Some(Action::Discrete(a)) => a,
                    _ => usize::MAX,
                };
                let shown = View::Discrete {
                    desired,
                    proposed: current,
                    n: discrete_n(view.env),
                };
                match self.person.decide(view.t, shown) {
                    Some(Signal::Discrete(a)) => Action::Discrete(a),
                    _ => self.held.clone().unwrap_or(Action::Discrete(0)),
                }
            }
            Action::Continuous(e) => match self.person.decide(view.t, View::Difference(e)) {
                Some(Signal::Signs(h)) => self.keys_to_action(&h),
                _ => self.keys_to_action(&vec![0.0; self.space.policy_outputs()]),
            },
        };
        self.held = Some(action.clone());
        Ok(Some(Feedback::Intervention(action)))
    }
}
