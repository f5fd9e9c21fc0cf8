//! # Reacher (`Reacher-v5`, `ReacherFixedGoal-v5`)
//!
//! Gymnasium's MuJoCo `Reacher-v5` (`gymnasium/envs/mujoco/reacher_v5.py`, `assets/reacher.xml`)
//! on a rapier2d multibody: a two-link planar arm whose fingertip must reach a target.
//! `ReacherFixedGoal-v5` is the thesis' variant (5.3): the target is fixed and hidden from the
//! agent, so only the teacher knows where it is.
//!
//! ## Arm
//! Link lengths 0.1 (joint0 to joint1) and 0.11 (joint1 to the fingertip), capsules of radius
//! 0.01 with MuJoCo's geometry-inferred masses and inertias (density 1000); joint0 unlimited,
//! joint1 limited to ±3.0 rad; joint damping 1 and armature 1 on both joints (rapier's
//! multibody armature is MuJoCo's: reflected rotor inertia added to the joint-space mass
//! matrix). Torque = 200·a per joint (the motors' `gear`). Physics step 0.01 s, 2 physics steps
//! per env step (control dt 0.02 s). Nothing collides (every geom of `reacher.xml` has
//! `contype="0"`).
//!
//! ## Action space
//! `Box(-1, 1, (2,), float32)`: a0 the torque on joint0 (the shoulder), a1 on joint1 (the elbow).
//! As in Gymnasium, finite actions outside `[-1, 1]` are accepted: the physics clamps them to
//! the motors' `ctrlrange` (MuJoCo's `ctrllimited`), the reward penalises the unclamped action.
//! Wrong length, NaN and infinities are errors.
//!
//! ## Observation space
//! `Box(-inf, inf, (10,), float32)`:
//!
//! | Num | Observation                                  | Unit   |
//! |-----|----------------------------------------------|--------|
//! | 0   | cos q0                                       |        |
//! | 1   | cos q1                                       |        |
//! | 2   | sin q0                                       |        |
//! | 3   | sin q1                                       |        |
//! | 4   | target x                                     | m      |
//! | 5   | target y                                     | m      |
//! | 6   | q̇0                                           | rad/s  |
//! | 7   | q̇1                                           | rad/s  |
//! | 8   | fingertip x − target x                       | m      |
//! | 9   | fingertip y − target y                       | m      |
//!
//! With `hide_goal` dims 4, 5, 8 and 9 are 0 (same shape). `state()` is
//! `[q0, q1, q̇0, q̇1, goal_x, goal_y, fingertip_x, fingertip_y]`.
//!
//! ## Reward
//! `−‖fingertip − target‖ − ‖a‖²` after the physics step (v5's `reward_dist_weight = 1`,
//! `reward_control_weight = 1`); `info` holds `reward_dist` and `reward_ctrl`.
//!
//! ## Episode end
//! Never terminates; truncated after 50 steps. Solved threshold −3.75.
//!
//! ## Reset
//! As `reacher_v5.py`: q ~ U(−0.1, 0.1)², the target uniform in the disc of radius 0.2
//! (rejection sampling in the square), q̇ ~ U(−0.005, 0.005)², drawn in that order from the
//! env's `Pcg64` (the same distributions as Gymnasium, not the same numbers).
//!
//! ## Options
//! | Option         | Type            | `Reacher-v5` | `ReacherFixedGoal-v5` | Meaning                              |
//! |----------------|-----------------|--------------|-----------------------|--------------------------------------|
//! | `goal`         | `[x, y]` / null | null         | `[0.1, 0.1]`          | fixed target, each coordinate ≤ 0.27 in magnitude |
//! | `hide_goal`    | bool            | false        | true                  | zero obs dims 4, 5, 8, 9             |
//! | `initial_qpos` | `[q0, q1]`/null | null         | null                  | fixed start angles, q1 within ±3     |
//! | `initial_qvel` | `[v0, v1]`/null | null         | null                  | fixed start velocities               |
//!
//! ## Difference from MuJoCo
//! MuJoCo integrates this model with RK4 at 0.01 s; rapier with semi-implicit Euler at
//! 0.01/6 s (6 solver substeps per physics step; the env step's 2 physics steps are one rapier
//! step of 12 substeps, which moves exactly as two of 6 and skips one round of rapier's
//! per-step work), whose positions lead by about `q̈·h·t/2`. MuJoCo's joint
//! limit is soft (`solref` 0.02 s): joint1 arriving fast overshoots ±3 by up to ~0.2 rad and
//! springs back; rapier's limit is stiff and stops it. Measured fingertip deviation from
//! Gymnasium's MuJoCo `Reacher-v5` from the same state and actions (`tests/tests/
//! reacher_mujoco.rs`, 16 cases of constant, alternating, swinging and random actions from 4
//! states, plus 2 special cases; `IIL_PYTHON=… cargo test -p iil-tests --test reacher_mujoco
//! -- --nocapture`):
//!
//! | joint1                     | over 10 steps | over 50 steps |
//! |----------------------------|---------------|---------------|
//! | stays inside ±3            | ≤ 0.0045 m    | ≤ 0.0032 m    |
//! | reaches its limit          | ≤ 0.027 m     | ≤ 0.111 m     |
//!
//! Inside the range, cos/sin of q deviate by ≤ 0.024 and q̇ by ≤ 0.027 rad/s over 10 steps
//! (8 substeps: 0.0034 m, 0.018, 0.020 rad/s; 5 would bring cos q1 to 0.029 of the test's
//! 0.03, and rapier's stabilization pass is needed: without it the limit cases leave the
//! tolerance). After a
//! limit event the difference persists (nothing pulls the joints back), hence the 50-step
//! figure; the reward differs by at most the fingertip deviation.
//!
//! ## Version history
//! - v5 (Gymnasium 1.4): the version ported.

mod arm;
mod expert;
mod feedback;
mod scene;
#[cfg(test)]
mod tests;

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::registry::Family;
use crate::{
    Action, Env, EnvError, EnvSpec, FeedbackMap, Observation, Options, Space, Step, episode_options,
};
use arm::Arm;
pub use arm::fingertip;
pub use feedback::ReacherFeedback;

/// `Reacher-v5`.
pub const REACHER_ID: &str = "Reacher-v5";
/// `ReacherFixedGoal-v5`: the thesis' fixed, hidden goal.
pub const REACHER_FIXED_GOAL_ID: &str = "ReacherFixedGoal-v5";
/// The motors' `gear`: torque (N·m) per unit of action.
const GEAR: f64 = 200.0;
const MAX_EPISODE_STEPS: usize = 50;
const SOLVED_THRESHOLD: f64 = -3.75;
/// Radius of the disc the target is drawn in (m).
const GOAL_RADIUS: f64 = 0.2;
/// Range of the target's slide joints in `reacher.xml` (m).
const GOAL_RANGE: f64 = 0.27;
/// Half-widths of the uniform reset noise on q (rad) and q̇ (rad/s).
const QPOS_NOISE: f64 = 0.1;
const QVEL_NOISE: f64 = 0.005;
/// The target's position in `reacher.xml`, used before the first reset.
const XML_TARGET: [f64; 2] = [0.1, -0.1];
/// The observation dims that carry the target: its (x, y) and fingertip − target (zeroed by
/// `hide_goal`).
pub const GOAL_DIMS: [usize; 4] = [4, 5, 8, 9];

/// Reacher's options (see the module docs); unknown keys are errors.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ReacherOptions {
    /// A fixed target (m) instead of one drawn at each reset.
    pub goal: Option<[f64; 2]>,
    /// Zero the observation dims that carry the target (4, 5, 8, 9).
    pub hide_goal: bool,
    /// A fixed start q (rad) instead of the reset noise.
    pub initial_qpos: Option<[f64; 2]>,
    /// A fixed start q̇ (rad/s) instead of the reset noise.
    pub initial_qvel: Option<[f64; 2]>,
}

impl ReacherOptions {
    /// The thesis variant's defaults: target (0.1, 0.1), hidden.
    pub fn fixed_goal() -> Self {
        ReacherOptions {
            goal: Some([0.1, 0.1]),
            hide_goal: true,
            ..Self::default()
        }
    }

    fn validate(&self, env: &str) -> Result<(), EnvError> {
        let bad = |message: String| {
            Err(EnvError::BadOption {
                env: env.to_string(),
                message,
            })
        };
        let finite = |v: [f64; 2]| v.iter().all(|x| x.is_finite());
        if let Some(g) = self.goal
            && !(finite(g) && g.iter().all(|x| x.abs() <= GOAL_RANGE))
        {
            return bad(format!(
                "goal {g:?} is outside the target's range [-{GOAL_RANGE}, {GOAL_RANGE}]² m"
            ));
        }
        if let Some(q) = self.initial_qpos
            && !(finite(q) && q[1].abs() <= arm::JOINT1_LIMIT)
        {
            return bad(format!(
                "initial_qpos {q:?} must be finite with |q1| <= {}",
                arm::JOINT1_LIMIT
            ));
        }
        if let Some(v) = self.initial_qvel
            && !finite(v)
        {
            return bad(format!("initial_qvel {v:?} must be finite"));
        }
        Ok(())
    }
}

/// The reacher env; see the module docs.
#[derive(Clone)]
pub struct Reacher {
    spec: EnvSpec,
    options: ReacherOptions,
    hide_goal: bool,
    rng: Pcg64,
    arm: Arm,
    goal: [f64; 2],
    steps: usize,
    needs_reset: bool,
    feedback: ReacherFeedback,
}

impl Family for Reacher {
    type Options = ReacherOptions;

    fn defaults(id: &str) -> ReacherOptions {
        if id == REACHER_FIXED_GOAL_ID {
            ReacherOptions::fixed_goal()
        } else {
            ReacherOptions::default()
        }
    }

    fn spec(id: &'static str, options: &ReacherOptions) -> Result<EnvSpec, EnvError> {
        options.validate(id)?;
        Ok(EnvSpec {
            id,
            observation_space: Space::uniform_box(10, f32::NEG_INFINITY, f32::INFINITY),
            action_space: Space::uniform_box(2, -1.0, 1.0),
            max_episode_steps: Some(MAX_EPISODE_STEPS),
            solved_threshold: SOLVED_THRESHOLD,
            control_dt: arm::PHYSICS_DT * arm::FRAME_SKIP as f64,
            state_names: vec![
                "q0",
                "q1",
                "q0_dot",
                "q1_dot",
                "goal_x",
                "goal_y",
                "fingertip_x",
                "fingertip_y",
            ],
            render_modes: &["rgb_array"],
        })
    }

    fn make(spec: EnvSpec, options: ReacherOptions) -> Result<Box<dyn Env>, EnvError> {
        Ok(Box::new(Reacher {
            spec,
            hide_goal: options.hide_goal,
            goal: options.goal.unwrap_or(XML_TARGET),
            options,
            rng: Pcg64::seed_from_u64(0),
            arm: Arm::new([0.0; 2], [0.0; 2]),
            steps: 0,
            needs_reset: true,
            feedback: ReacherFeedback,
        }))
    }
}

impl Reacher {
    /// The fingertip position (m).
    pub fn fingertip(&self) -> [f64; 2] {
        fingertip(self.arm.q())
    }

    fn uniform2(&mut self, half_width: f64) -> [f64; 2] {
        [(); 2].map(|_| self.rng.random_range(-half_width..half_width))
    }

    /// Gymnasium's goal sampling: uniform in the square, kept once inside the disc.
    fn sample_goal(&mut self) -> [f64; 2] {
        loop {
            let g = self.uniform2(GOAL_RADIUS);
            if g[0].hypot(g[1]) < GOAL_RADIUS {
                return g;
            }
        }
    }

    fn observation(&self) -> Observation {
        let q = self.arm.q();
        let qd = self.arm.qd();
        let tip = self.fingertip();
        let mut obs = [
            q[0].cos(),
            q[1].cos(),
            q[0].sin(),
            q[1].sin(),
            self.goal[0],
            self.goal[1],
            qd[0],
            qd[1],
            tip[0] - self.goal[0],
            tip[1] - self.goal[1],
        ];
        if self.hide_goal {
            GOAL_DIMS.iter().for_each(|&i| obs[i] = 0.0);
        }
        Observation::Vector(obs.iter().map(|&x| x as f32).collect())
    }
}

impl Env for Reacher {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(
        &mut self,
        seed: Option<u64>,
        options: Option<&Options>,
    ) -> Result<Observation, EnvError> {
        let episode = episode_options(self.spec.id, &self.options, options)?;
        episode.validate(self.spec.id)?;
        if let Some(seed) = seed {
            self.rng = Pcg64::seed_from_u64(seed);
        }
        let noise_q = self.uniform2(QPOS_NOISE);
        let q = episode.initial_qpos.unwrap_or(noise_q);
        self.goal = match episode.goal {
            Some(goal) => goal,
            None => self.sample_goal(),
        };
        let noise_qd = self.uniform2(QVEL_NOISE);
        let qd = episode.initial_qvel.unwrap_or(noise_qd);
        self.arm = Arm::new(q, qd);
        self.hide_goal = episode.hide_goal;
        self.steps = 0;
        self.needs_reset = false;
        Ok(self.observation())
    }

    fn step(&mut self, action: &Action) -> Result<Step, EnvError> {
        if self.needs_reset {
            return Err(EnvError::NeedsReset {
                env: self.spec.id.to_string(),
            });
        }
        let a = self
            .spec
            .action_space
            .check_continuous(self.spec.id, action)?;
        let a = [a[0] as f64, a[1] as f64];
        let torque = a.map(|ai| GEAR * ai.clamp(-1.0, 1.0));
        self.arm.step(torque);
        self.steps += 1;
        let tip = self.fingertip();
        let reward_dist = -(tip[0] - self.goal[0]).hypot(tip[1] - self.goal[1]);
        let reward_ctrl = -(a[0] * a[0] + a[1] * a[1]);
        let truncated = self.spec.truncates_at(self.steps);
        self.needs_reset = truncated;
        Ok(Step {
            obs: self.observation(),
            reward: reward_dist + reward_ctrl,
            terminated: false,
            truncated,
            info: vec![("reward_dist", reward_dist), ("reward_ctrl", reward_ctrl)],
        })
    }

    fn scene(&mut self) -> Option<crate::scene::Scene> {
        Some(scene::scene(self.arm.q(), self.goal))
    }

    fn frame_size(&self) -> (usize, usize) {
        (480, 480)
    }

    fn state(&self) -> Vec<f32> {
        let q = self.arm.q();
        let qd = self.arm.qd();
        let tip = self.fingertip();
        [
            q[0],
            q[1],
            qd[0],
            qd[1],
            self.goal[0],
            self.goal[1],
            tip[0],
            tip[1],
        ]
        .iter()
        .map(|&x| x as f32)
        .collect()
    }

    fn expert(&self) -> Action {
        let a = expert::action(self.arm.q(), self.arm.qd(), self.goal);
        Action::Continuous(a.iter().map(|&x| x as f32).collect())
    }

    fn feedback(&self) -> &dyn FeedbackMap {
        &self.feedback
    }

    fn boxed_clone(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }
}
