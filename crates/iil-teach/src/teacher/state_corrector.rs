//! The state corrector (TIPS' scripted teacher).

use iil_core::{Action, Feedback};
use iil_envs::Env;

use super::{GoalView, Teacher, TeacherError, TeacherKind, TeacherView, corrected};
use crate::convert::{observation_vector, to_env_action};
use crate::person::{Person, Signal, View};

/// How the state corrector finds the desired change of φ.
enum Target {
    /// h_k = sign(φ_k(s'_expert) − φ_k(s'_agent)), s' from stepping clones of the env.
    Lookahead,
    /// Reacher's direct form: h = sign(goal − fingertip) per axis (φ is the fingertip).
    Goal(GoalView),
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

    fn difference(&mut self, view: TeacherView<'_>) -> Result<Vec<f32>, TeacherError> {
        if let Target::Goal(goal) = &self.target {
            return Ok(goal.offset(view.env));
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

impl Teacher for StateCorrector {
    fn kind(&self) -> TeacherKind {
        TeacherKind::StateCorrector
    }

    fn new_episode(&mut self) {
        self.person.new_episode();
    }

    fn feedback(&mut self, view: TeacherView<'_>) -> Result<Option<Feedback>, TeacherError> {
        let shown = View::Difference(self.difference(view)?);
        Ok(state_correction(self.person.decide(view.t, shown)))
    }

    fn feedback_after_end(&mut self, t: u64) -> Result<Option<Feedback>, TeacherError> {
        Ok(state_correction(self.person.decide_after_end(t)))
    }
}

/// The state correction the person's `signal` means.
fn state_correction(signal: Option<Signal>) -> Option<Feedback> {
    match signal {
        Some(Signal::Signs(h)) => Some(Feedback::State(corrected(&h))),
        _ => None,
    }
}
