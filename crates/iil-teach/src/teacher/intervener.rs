//! The intervener (HG-DAgger's scripted teacher).

use iil_core::{Action, ActionSpace, Feedback};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;

use super::{difference, discrete_n};
use crate::contract::{Observer, Teacher, TeacherError, TeacherView};
use crate::convert::{action_space, to_core_action};
use crate::person::{Person, Signal, View};

/// Takes over when the agent's action differs from the expert's by more than the person's dead
/// zone (discrete: differs at all), sends the expert's action (continuous: plus N(0, σ²) noise,
/// clipped to the box) and keeps control for at least `min_steps` steps.
pub struct Intervener {
    person: Person,
    noise_sigma: f32,
    min_steps: usize,
    /// Steps of control left after this one.
    in_control: usize,
    rng: Pcg64Mcg,
}

impl Intervener {
    /// The expert seen through `person`, taking over for `min_steps`; `seed` seeds the noise.
    pub fn new(person: Person, noise_sigma: f32, min_steps: usize, seed: u64) -> Self {
        Intervener {
            person,
            noise_sigma,
            min_steps,
            in_control: 0,
            rng: Pcg64Mcg::seed_from_u64(seed ^ 0x1_4e7e_4e4e),
        }
    }

    fn noisy(&mut self, action: Action, view: TeacherView<'_>) -> Action {
        let space = action_space(view.env.spec().id, &view.env.spec().action_space);
        match (action, space) {
            (Action::Continuous(mut a), Ok(ActionSpace::Box { low, high }))
                if self.noise_sigma > 0.0 =>
            {
                for (x, (l, h)) in a.iter_mut().zip(low.iter().zip(&high)) {
                    let z: f32 = StandardNormal.sample(&mut self.rng);
                    *x = (*x + self.noise_sigma * z).clamp(*l, *h);
                }
                Action::Continuous(a)
            }
            (action, _) => action,
        }
    }
}

impl Observer for Intervener {}

impl Teacher for Intervener {
    fn new_episode(&mut self) {
        self.person.new_episode();
        self.in_control = 0;
    }

    fn feedback(&mut self, view: TeacherView<'_>) -> Result<Option<Feedback>, TeacherError> {
        let expert = to_core_action(&view.env.expert());
        let shown = match (&expert, view.proposed) {
            (Action::Discrete(desired), Action::Discrete(proposed)) => View::Discrete {
                desired: *desired,
                proposed: *proposed,
                n: discrete_n(view.env),
            },
            _ => View::Difference(difference(&expert, view.proposed)),
        };
        let decision = self.person.decide(view.t, shown);
        let action = match decision {
            Some(Signal::Discrete(action)) => Action::Discrete(action),
            Some(Signal::Signs(_)) => expert,
            None if self.in_control > 0 => expert,
            None => return Ok(None),
        };
        self.in_control = match decision {
            Some(_) => self.min_steps - 1,
            None => self.in_control - 1,
        };
        Ok(Some(Feedback::Intervention(self.noisy(action, view))))
    }
}
