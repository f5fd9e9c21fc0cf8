//! The state corrector (TIPS' scripted teacher).

use iil_core::{Action, Feedback};
use iil_envs::Env;

use super::{GoalView, TeacherKind, corrected, two_level};
use crate::contract::{Observer, Teacher, TeacherError, TeacherView};
use crate::convert::{observation_vector, to_env_action};
use crate::person::{Person, Signal, View};

/// How the state corrector finds the desired change of φ.
enum Target {
    /// h_k = sign(φ_k(s'_expert) − φ_k(s'_agent)), s' from stepping clones of the env.
    Lookahead,
    /// Reacher's direct form: h = sign(goal − fingertip) per axis (φ is the fingertip); an
    /// axis within the dead zone is held where it is (h = 0), as Reacher's keys hold the axis
    /// without a key.
    Goal(GoalView),
    /// Reacher's keys with two levels and HOLD (thesis 5.3.3): fine keys within `near` of the
    /// goal (strength `fine`), HOLD when both axes are within the dead zone.
    TwoLevel {
        goal: GoalView,
        near: f32,
        fine: f32,
    },
}

/// Corrections in state space, per feature of the env's φ: the direct form when φ is the
/// fingertip and the env shows the goal in its state (Reacher), the look-ahead form otherwise.
pub struct StateCorrector {
    person: Person,
    target: Target,
    phi: [Vec<f32>; 2],
    obs: Vec<f32>,
}

impl StateCorrector {
    /// The state corrector of `env`.
    pub fn new(person: Person, env: &dyn Env) -> Result<Self, TeacherError> {
        let names = env.feedback().feature_names();
        if names.is_empty() {
            return Err(TeacherError::Unsupported {
                kind: TeacherKind::StateCorrector.name(),
                reason: format!("{} has no state-space features φ", env.spec().id),
            });
        }
        let kind = TeacherKind::StateCorrector.name();
        let target = match GoalView::new(env, kind) {
            Ok(goal) if names == ["fingertip_x", "fingertip_y"] => Target::Goal(goal),
            _ => Target::Lookahead,
        };
        let dim = names.len();
        Ok(StateCorrector {
            person,
            target,
            phi: [vec![0.0; dim], vec![0.0; dim]],
            obs: Vec::new(),
        })
    }

    /// φ of the observation after stepping a clone of `env` with `action`, into `phi[slot]`.
    fn phi_after(
        &mut self,
        env: &dyn Env,
        action: &Action,
        slot: usize,
    ) -> Result<(), TeacherError> {
        let mut clone = env.boxed_clone();
        let step = clone.step(&to_env_action(action))?;
        observation_vector(&step.obs, &mut self.obs);
        env.feedback().features(&self.obs, &mut self.phi[slot]);
        Ok(())
    }

    /// The two-level form (Reacher only): fine keys within `near` (m) of the goal, with
    /// strength `fine`, HOLD within the person's dead zone.
    pub fn two_level(mut self, near: f32, fine: f32) -> Result<Self, TeacherError> {
        let unsupported = |reason: String| TeacherError::Unsupported {
            kind: TeacherKind::StateCorrector.name(),
            reason,
        };
        let Target::Goal(goal) = self.target else {
            return Err(unsupported(
                "two_level needs an env whose φ is the fingertip and whose state shows the goal"
                    .into(),
            ));
        };
        if !(near.is_finite() && near >= self.person.model().dead_zone) {
            return Err(unsupported(format!(
                "two_level = {near} must be finite and at least the dead zone {}",
                self.person.model().dead_zone
            )));
        }
        self.target = Target::TwoLevel { goal, near, fine };
        Ok(self)
    }

    /// The two-level keys' feedback for the step shown in `view`.
    fn two_level_feedback(&mut self, view: TeacherView<'_>) -> Option<Feedback> {
        let Target::TwoLevel { goal, near, fine } = &self.target else {
            return None;
        };
        let offset = goal.offset(view.env);
        let shown = View::Discrete {
            desired: two_level::choose(&offset, self.person.model().dead_zone, *near),
            proposed: usize::MAX,
            n: two_level::COMBINATIONS,
        };
        let fine = *fine;
        match self.person.decide(view.t, shown) {
            Some(Signal::Discrete(i)) => view
                .env
                .feedback()
                .feature_correction(two_level::keys(i), fine)
                .map(Feedback::State),
            _ => None,
        }
    }

    fn difference(&mut self, view: TeacherView<'_>) -> Result<Vec<f32>, TeacherError> {
        match &self.target {
            Target::Goal(goal) | Target::TwoLevel { goal, .. } => return Ok(goal.offset(view.env)),
            Target::Lookahead => {}
        }
        let expert = crate::convert::to_core_action(&view.env.expert());
        if &expert == view.proposed {
            return Ok(vec![0.0; self.phi[0].len()]);
        }
        self.phi_after(view.env, &expert, 0)?;
        self.phi_after(view.env, view.proposed, 1)?;
        Ok(self.phi[0]
            .iter()
            .zip(&self.phi[1])
            .map(|(e, a)| e - a)
            .collect())
    }
}

impl Observer for StateCorrector {}

impl Teacher for StateCorrector {
    fn new_episode(&mut self) {
        self.person.new_episode();
    }

    fn feedback(&mut self, view: TeacherView<'_>) -> Result<Option<Feedback>, TeacherError> {
        if matches!(self.target, Target::TwoLevel { .. }) {
            return Ok(self.two_level_feedback(view));
        }
        let shown = View::Difference(self.difference(view)?);
        let signal = self.person.decide(view.t, shown);
        Ok(self.state_correction(signal))
    }

    fn feedback_after_end(
        &mut self,
        _env: &dyn Env,
        t: u64,
    ) -> Result<Option<Feedback>, TeacherError> {
        let signal = self.person.decide_after_end(t);
        Ok(self.state_correction(signal))
    }
}

impl StateCorrector {
    /// The state correction the person's `signal` means: the direct form holds the axes
    /// without a sign (h = 0), the look-ahead form leaves them alone.
    fn state_correction(&self, signal: Option<Signal>) -> Option<Feedback> {
        match signal {
            Some(Signal::Signs(h)) => Some(Feedback::State(match self.target {
                Target::Goal(_) => h.iter().map(|&x| Some(x)).collect(),
                _ => corrected(&h),
            })),
            _ => None,
        }
    }
}
