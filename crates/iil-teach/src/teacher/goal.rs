//! Where the goal is, seen from the fingertip: the view of the Reacher teachers, read from the
//! env's privileged state by name (`goal_x`, `goal_y`, `fingertip_x`, `fingertip_y`).

use iil_envs::Env;

use crate::contract::TeacherError;

/// The positions of the goal and fingertip coordinates in an env's state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GoalView {
    goal: [usize; 2],
    fingertip: [usize; 2],
}

impl GoalView {
    /// The goal view of `env`, or an error naming the state components it lacks.
    pub fn new(env: &dyn Env, kind: &'static str) -> Result<Self, TeacherError> {
        let names = &env.spec().state_names;
        let find = |name: &str| names.iter().position(|n| *n == name);
        match (
            find("goal_x"),
            find("goal_y"),
            find("fingertip_x"),
            find("fingertip_y"),
        ) {
            (Some(gx), Some(gy), Some(fx), Some(fy)) => Ok(GoalView {
                goal: [gx, gy],
                fingertip: [fx, fy],
            }),
            _ => Err(TeacherError::Unsupported {
                kind,
                reason: format!(
                    "{} has no goal_x, goal_y, fingertip_x, fingertip_y in its state {names:?}",
                    env.spec().id
                ),
            }),
        }
    }

    /// goal − fingertip (x, y) in `env`'s current state.
    pub fn offset(&self, env: &dyn Env) -> Vec<f32> {
        let s = env.state();
        (0..2)
            .map(|i| s[self.goal[i]] - s[self.fingertip[i]])
            .collect()
    }
}
