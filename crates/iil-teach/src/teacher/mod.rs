//! The scripted teachers. A [`Teacher`] (the contract) sees what a person at the screen
//! would see ([`TeacherView`]: the env, which it may clone to try actions, the observation,
//! the agent's proposed action) and answers with at most one [`Feedback`] per step. The loop
//! does not know whether the teacher runs in-process or behind the daemon's protocol.
//!
//! [`Teacher`]: crate::contract::Teacher
//! [`TeacherView`]: crate::contract::TeacherView
//! [`Feedback`]: iil_core::Feedback
//! [`Person`]: crate::person::Person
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

use iil_core::Action;
use iil_envs::Env;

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
