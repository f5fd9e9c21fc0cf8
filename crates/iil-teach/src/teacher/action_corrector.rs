//! The action corrector (D-COACH's scripted teacher).

use iil_core::{Action, ActionCorrection, Feedback};
use iil_envs::Env;

use super::{corrected, difference, discrete_n};
use crate::contract::{Observer, Teacher, TeacherError, TeacherView};
use crate::person::{Person, Signal, View};

/// h = sign(a_expert − a_agent) per dimension outside the dead zone; in a discrete space, the
/// expert's action when it differs from the agent's.
pub struct ActionCorrector {
    person: Person,
}

impl ActionCorrector {
    /// The expert seen through `person`.
    pub fn new(person: Person) -> Self {
        ActionCorrector { person }
    }
}

impl Observer for ActionCorrector {}

impl Teacher for ActionCorrector {
    fn new_episode(&mut self) {
        self.person.new_episode();
    }

    fn feedback(&mut self, view: TeacherView<'_>) -> Result<Option<Feedback>, TeacherError> {
        let expert = crate::convert::to_core_action(&view.env.expert());
        let shown = match (&expert, view.proposed) {
            (Action::Discrete(desired), Action::Discrete(proposed)) => View::Discrete {
                desired: *desired,
                proposed: *proposed,
                n: discrete_n(view.env),
            },
            _ => View::Difference(difference(&expert, view.proposed)),
        };
        Ok(self.person.decide(view.t, shown).map(correction))
    }

    fn feedback_after_end(
        &mut self,
        _env: &dyn Env,
        t: u64,
    ) -> Result<Option<Feedback>, TeacherError> {
        Ok(self.person.decide_after_end(t).map(correction))
    }
}

/// The action correction the person's `signal` means.
fn correction(signal: Signal) -> Feedback {
    Feedback::Action(match signal {
        Signal::Discrete(action) => ActionCorrection::Discrete { action },
        Signal::Signs(h) => ActionCorrection::Shift { h: corrected(&h) },
    })
}
