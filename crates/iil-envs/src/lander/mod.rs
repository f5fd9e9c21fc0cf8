//! Lunar lander on rapier2d: `LunarLander-v3` and `LunarLanderContinuous-v3`.
//!
//! Files: `world` (bodies, contacts), `legs` (assembly, multibody joints with limits and motors), `terrain`, `engines` (impulses, wind),
//! `reward` (observation, shaping, termination, rest rule), `episode` (one step), `expert`,
//! `feedback`.

mod engines;
mod episode;
mod expert;
mod feedback;
mod legs;
mod reward;
mod scene;
mod terrain;
mod world;

#[cfg(test)]
mod tests;

use rand::SeedableRng;
use rand_pcg::Pcg64;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::registry::Family;
use crate::{
    Action, Env, EnvError, EnvSpec, Observation, Options, Space, Step, episode_options,
    feedback::FeedbackMap,
};
use engines::Throttle;
use episode::Episode;
use feedback::LanderFeedback;
use reward::Outcome;
use terrain::Terrain;

/// Names of the components of [`Env::state`] for the lander (world units: m, m/s, rad, rad/s).
pub const STATE_NAMES: [&str; 14] = [
    "x",
    "y",
    "vx",
    "vy",
    "angle",
    "angular_velocity",
    "leg1_contact",
    "leg2_contact",
    "leg1_joint_angle",
    "leg2_joint_angle",
    "helipad_x1",
    "helipad_x2",
    "helipad_surface_y",
    "rest_time",
];

const MAX_EPISODE_STEPS: usize = 1000;
const SOLVED_THRESHOLD: f64 = 200.0;

/// The lander's options, as Gymnasium's `LunarLander` arguments (`continuous` is the id).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct LanderOptions {
    /// Gravity along y in m/s², in (−12, 0).
    pub gravity: f64,
    /// Wind and turbulence on the lander while no leg touches the ground.
    pub enable_wind: bool,
    /// Maximum wind force (N); Gymnasium recommends 0–20.
    pub wind_power: f64,
    /// Maximum turbulence torque (N·m); Gymnasium recommends 0–2.
    pub turbulence_power: f64,
}

impl Default for LanderOptions {
    fn default() -> Self {
        LanderOptions {
            gravity: -10.0,
            enable_wind: false,
            wind_power: 15.0,
            turbulence_power: 1.5,
        }
    }
}

impl LanderOptions {
    fn validate(&self, env: &str) -> Result<(), EnvError> {
        let bad = |message: String| EnvError::BadOption {
            env: env.to_string(),
            message,
        };
        if !(self.gravity > -12.0 && self.gravity < 0.0) {
            return Err(bad(format!("gravity {} must be in (-12, 0)", self.gravity)));
        }
        for (name, value) in [
            ("wind_power", self.wind_power),
            ("turbulence_power", self.turbulence_power),
        ] {
            if !value.is_finite() {
                return Err(bad(format!("{name} {value} must be finite")));
            }
        }
        Ok(())
    }
}

/// Gymnasium's lunar lander (`box2d/lunar_lander.py`, v3) on rapier2d.
///
/// The lander starts at the top centre of a 20 m × 13.3 m viewport (600 × 400 px at 30 px/m)
/// with a random push and must land on the pad at (0, 0) between the two flags.
///
/// ## Action space
/// | id | space | meaning |
/// |----|-------|---------|
/// | `LunarLander-v3` | `Discrete(4)` | 0 nothing, 1 left engine, 2 main engine, 3 right engine |
/// | `LunarLanderContinuous-v3` | `Box(-1, 1, (2,))` | `[main, lateral]`: main off for ≤ 0, else 50–100 % power; lateral \|a\| ≤ 0.5 off, a < −0.5 left engine, a > 0.5 right engine at 50–100 % (clipped to [−1, 1]) |
///
/// ## Observation space: `Box(8)`
/// | dim | meaning | bounds |
/// |-----|---------|--------|
/// | 0 | x: (x − 10 m) / 10 m | ±2.5 |
/// | 1 | y: (y − helipad_y − 0.6 m) / 6.67 m | ±2.5 |
/// | 2 | vx · 10/50 (m/s) | ±10 |
/// | 3 | vy · 6.67/50 (m/s) | ±10 |
/// | 4 | angle (rad, counter-clockwise, not wrapped) | ±2π |
/// | 5 | angular velocity · 20/50 (rad/s, counter-clockwise) | ±10 |
/// | 6, 7 | leg 1 (the +x leg), leg 2 touches the ground (0/1) | 0–1 |
///
/// ## Reward
/// shaping = −100·√(x² + y²) − 100·√(vx² + vy²) − 100·|angle| + 10·leg1 + 10·leg2 (in
/// observation units); reward = shaping − previous shaping − 0.30·main power − 0.03·side
/// power. A crash or leaving the viewport replaces it with −100, coming to rest with +100.
/// Solved at a mean return of 200.
///
/// ## Episode end
/// Terminated when the body (not a leg) touches the ground or |x| ≥ 1 (−100), or when every
/// body has been at rest — linear speed < 0.01 m/s and angular speed < 2°/s — for 0.5 s
/// (+100; Box2D's sleep rule, which Gymnasium's "not awake" is, measured here on the bodies'
/// velocities so it does not depend on the engine's sleeping). Truncated after 1000 steps.
///
/// ## Starting state
/// Terrain: 12 heights uniform in [0, H/2), the five middle ones at the helipad's height,
/// smoothed over 3 neighbours (×0.33); the pad spans x ∈ [8, 12] m. The lander (density 5,
/// friction 0.1) at (10, 13.33) m with a force uniform in [−1000, 1000]² N during the reset
/// step; its legs (boxes 4 × 16 px, density 1, friction 0.2) on revolute joints with limits
/// 0.4–0.9 rad, motors at 0.3 rad/s and torque 40 N·m (the spring). The reset step's
/// observation is the first one.
///
/// ## Options (`make` and `reset`)
/// | key | default | meaning |
/// |-----|---------|---------|
/// | `gravity` | −10.0 | gravity (m/s²), in (−12, 0) |
/// | `enable_wind` | false | wind `tanh(sin(0.02 t) + sin(0.01π t))`·`wind_power` along x and turbulence of the same form ·`turbulence_power` as torque, from random phases, while no leg touches |
/// | `wind_power` | 15.0 | N |
/// | `turbulence_power` | 1.5 | N·m |
///
/// ## Expert and feedback
/// The expert is Gymnasium's `heuristic`, unchanged, on the observation; it solves both ids
/// here as on Box2D (measured below). Feedback: see `feedback.rs` (`docs/envs.md`, "Feedback
/// mappings"): continuous UP/DOWN → main ±1, LEFT/RIGHT → lateral ∓/±1; discrete DOWN → 0,
/// LEFT → 1, UP → 2, RIGHT → 3; state space φ = (`obs[3]`, `obs[5]`).
///
/// ## Physics: rapier instead of Box2D
/// Same bodies, masses (lander 4.817 kg, legs 0.0711 kg), joints, limits and motors, densities,
/// friction (geometric mean, as Box2D) and restitution 0, engine impulses and their points,
/// 1 physics step per 0.02 s (Box2D's 180/60 iterations become 4 rapier substeps of 10
/// sweeps; 14–19 µs per step under a random policy, `cargo bench -p iil-envs --bench
/// env_steps -- LunarLander`, 19–22 µs under the heuristic, `--bench lander`, on a shared
/// machine; Gymnasium's is about 40 µs on the same machine). Where the engines differ:
/// - Leg assembly: Gymnasium creates the legs 0.6 m from their joints and Box2D assembles them
///   in the reset step, solving its velocities with the legs hanging and then moving them to
///   ≈ 0.542 rad. This port does the same explicitly, so the reset's spin follows the push as
///   in Box2D: ω/vx = −0.113 for most seeds here (−0.06 … −0.114, mean −0.106 over 17
///   seeds), −0.1133 for every seed in Gymnasium.
/// - Leg joints: after the reset step the legs hang on rapier multibody (reduced-coordinate)
///   revolute joints carrying Box2D's limits and motor (0.3 rad/s towards the retracted limit,
///   at most 40 N·m). With rapier's impulse joints the solver does not converge for legs this
///   light (1.4 % of the mass, 0.9 m from their joints): even 50 sweeps per substep let the
///   legs fold under the standing lander's weight until the body touches down (Box2D holds it
///   with the same 40 N·m). In reduced coordinates the joints hold exactly, and a landed lander
///   comes to rest with its legs against their retracted limits (0.400 rad; Box2D 0.394–0.397,
///   its limit slop) and the motors saturated, as in Box2D, so the rest rule fires.
/// - Engine impulses act as forces over the step (impulse × 50 Hz): a rapier multibody takes
///   forces, not velocity changes. The step's momentum change is the impulse, as in Box2D; the
///   displacement within the step is 3/8 · impulse/mass · 0.02 s shorter (≤ 3 mm for the
///   main engine) because rapier spreads the force over its 4 substeps.
/// - Rapier writes a multibody's velocities into its bodies one substep early; this port
///   reads them from the multibody after each step (otherwise a step would show 3/4 of its
///   gravity), and gives the root its angle, which rapier 2D does not take from the body.
/// - Contacts count from 0.02 m (Box2D's two polygon skins), read from the contacts found at
///   the start of the step, as Box2D's listener; rapier lets shapes rest in contact where
///   Box2D keeps them ≈ 0.015 m apart.
///
/// Measured (`cargo test -p iil-envs --release --lib lander -- --nocapture`;
/// `python scripts/lander_reference.py` for Gymnasium):
/// | figure | Gymnasium (Box2D) | here |
/// |--------|-------------------|------|
/// | free fall from rest at the top: first leg contact | 68–69 steps, crash next step | 70 steps, crash next step |
/// | side engine, one step from rest: Δω | −0.099 rad/s | +0.105 (left), −0.094 (right) rad/s, one dispersion draw |
/// | standing on flat ground from 0.1 m above at −0.5 m/s: at rest (+100) | — | after 63 steps |
/// | heuristic, seeds 0–99, `LunarLander-v3` | mean 252.8, 253 steps, 95 at rest, 4 crashes | mean 246.9, 248 steps, 95 at rest, 5 crashes |
/// | heuristic, seeds 0–99, `LunarLanderContinuous-v3` | mean 280.3, 207 steps, 99 at rest, 1 crash | mean 282.8, 206 steps, 100 at rest, 0 crashes |
/// | random policy, 300 episodes: observation extremes (angle, angular velocity) | ±3.8, −7.0 … 6.3 | −4.5 … 5.0, −8.3 … 8.9 (inside the Box, as Gymnasium's) |
///
/// ## Version history
/// v3 as Gymnasium 1.4 (observation bounds ±2.5, ±10, ±2π; wind phases drawn per reset).
#[derive(Clone)]
pub struct LunarLander {
    spec: EnvSpec,
    feedback: LanderFeedback,
    options: LanderOptions,
    rng: Pcg64,
    episode: Episode,
    /// `step` is allowed: reset was called and the episode is not over.
    running: bool,
    /// The engines of the last step (drawn as flames; none after a reset).
    throttle: Throttle,
}

impl Family for LunarLander {
    type Options = LanderOptions;

    fn spec(id: &'static str, options: &LanderOptions) -> Result<EnvSpec, EnvError> {
        let action_space = match id {
            "LunarLander-v3" => Space::Discrete { n: 4 },
            "LunarLanderContinuous-v3" => Space::uniform_box(2, -1.0, 1.0),
            _ => return Err(EnvError::unknown_id(id)),
        };
        options.validate(id)?;
        let tau = std::f32::consts::TAU;
        Ok(EnvSpec {
            id,
            observation_space: Space::Box {
                low: vec![-2.5, -2.5, -10.0, -10.0, -tau, -10.0, 0.0, 0.0],
                high: vec![2.5, 2.5, 10.0, 10.0, tau, 10.0, 1.0, 1.0],
            },
            action_space,
            max_episode_steps: Some(MAX_EPISODE_STEPS),
            solved_threshold: SOLVED_THRESHOLD,
            control_dt: 1.0 / f64::from(world::FPS),
            state_names: STATE_NAMES.to_vec(),
            render_modes: &["rgb_array"],
        })
    }

    fn make(spec: EnvSpec, options: LanderOptions) -> Result<Box<dyn Env>, EnvError> {
        Ok(Box::new(Self::build(spec, options)))
    }
}

impl LunarLander {
    /// `LunarLander-v3` (`continuous` false) or `LunarLanderContinuous-v3` with `options`.
    pub fn new(continuous: bool, options: LanderOptions) -> Result<Self, EnvError> {
        let id = if continuous {
            "LunarLanderContinuous-v3"
        } else {
            "LunarLander-v3"
        };
        Ok(Self::build(<Self as Family>::spec(id, &options)?, options))
    }

    /// The lander of `spec` with the checked `options`.
    fn build(spec: EnvSpec, options: LanderOptions) -> Self {
        let continuous = matches!(spec.action_space, Space::Box { .. });
        let mut rng = Pcg64::seed_from_u64(0);
        let episode = Episode::start(Terrain::random(&mut rng), &options, &mut rng);
        LunarLander {
            spec,
            feedback: LanderFeedback { continuous },
            options,
            rng,
            episode,
            running: false,
            throttle: Throttle::default(),
        }
    }

    fn continuous(&self) -> bool {
        self.feedback.continuous
    }

    /// The engines' throttle for a checked action.
    fn throttle(&self, action: &Action) -> Throttle {
        match action {
            Action::Discrete(a) => Throttle::discrete(*a),
            Action::Continuous(a) => Throttle::continuous([a[0], a[1]]),
        }
    }
}

impl Env for LunarLander {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(
        &mut self,
        seed: Option<u64>,
        options: Option<&Options>,
    ) -> Result<Observation, EnvError> {
        let episode_options = episode_options(self.spec.id, &self.options, options)?;
        episode_options.validate(self.spec.id)?;
        if let Some(seed) = seed {
            self.rng = Pcg64::seed_from_u64(seed);
        }
        let terrain = Terrain::random(&mut self.rng);
        self.episode = Episode::start(terrain, &episode_options, &mut self.rng);
        self.running = true;
        self.throttle = Throttle::default();
        Ok(Observation::Vector(self.episode.obs.to_vec()))
    }

    fn step(&mut self, action: &Action) -> Result<Step, EnvError> {
        if !self.running {
            return Err(EnvError::needs_reset(self.spec.id));
        }
        self.spec.action_space.check_action(self.spec.id, action)?;
        let throttle = self.throttle(action);
        self.throttle = throttle;
        let t = self.episode.advance(throttle, &mut self.rng);
        let terminated = t.outcome != Outcome::Flying;
        let truncated = self.spec.truncates_at(self.episode.steps);
        self.running = !(terminated || truncated);
        Ok(Step {
            obs: Observation::Vector(t.obs.to_vec()),
            reward: t.reward,
            terminated,
            truncated,
            info: Vec::new(),
        })
    }

    fn state(&self) -> Vec<f32> {
        self.episode.state()
    }

    fn scene(&mut self) -> Option<crate::scene::Scene> {
        Some(scene::scene(
            &self.episode,
            self.throttle,
            self.continuous(),
        ))
    }

    fn expert(&self) -> Action {
        let todo = expert::heuristic(&self.episode.obs);
        if self.continuous() {
            Action::Continuous(expert::continuous_action(todo).to_vec())
        } else {
            Action::Discrete(expert::discrete_action(todo))
        }
    }

    fn feedback(&self) -> &dyn FeedbackMap {
        &self.feedback
    }

    fn boxed_clone(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }
}
