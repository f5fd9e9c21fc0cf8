//! # CartPole (`CartPole-v0`, `CartPole-v1`)
//!
//! Gymnasium 1.4's `classic_control/cartpole.py` on rapier2d: a pole on an unactuated hinge at
//! the centre of a cart that slides on a frictionless rail; push the cart left or right to keep
//! the pole upright.
//!
//! | | |
//! |---|---|
//! | Action space | `Discrete(2)`: 0 = push left (−10 N), 1 = push right (+10 N), held 0.02 s |
//! | Observation space | `Box([-4.8, -inf, -0.419, -inf], [4.8, inf, 0.419, inf], (4,), f32)` |
//! | State ([`Env::state`]) | the observation: `x, x_dot, theta, theta_dot` |
//!
//! | Obs | Meaning | Unit |
//! |---|---|---|
//! | 0 | cart position x | m |
//! | 1 | cart velocity ẋ | m/s |
//! | 2 | pole angle θ from upright, positive leaning towards +x | rad |
//! | 3 | pole angular velocity θ̇ | rad/s |
//!
//! **Physics.** Gravity 9.8 m/s², cart 1.0 kg, pole a uniform rod of length 1.0 m (l = 0.5)
//! and mass 0.1 kg, no friction anywhere, no colliders. The rail is the cart's locked axes
//! (no vertical motion, no rotation: exact, and one joint fewer to solve than a prismatic joint
//! to a fixed body, which cost 20% of the step); the pole is on a revolute impulse joint at the
//! cart's centre. One rapier step of 0.02 s with 4 solver sub-steps and no stabilization pass
//! per env step, and one world per env, restarted (not rebuilt) by `reset`. Rapier's sub-step
//! is a kick then a drift (symplectic Euler, first order); the world runs it as the
//! drift–kick–drift leapfrog (Störmer–Verlet, second order) by keeping its positions half a
//! sub-step ahead of the state's time — a half drift before the first step, read back when
//! observing — so each kick spans exactly one sub-step of the held push. Measured on the
//! falling cases of the fidelity test, the leapfrog is off by 9.3e-3 rad at 2 sub-steps,
//! 4.2e-3 at 3, 2.3e-3 at 4 and 5.9e-4 at 8 (the plain scheme, in episode: 1.3e-2 at 8
//! sub-steps, 6.7e-3 at 16); 4 holds the 0.01 rad tolerance with a margin of four. Rapier's
//! multibody (reduced-coordinate) joints were tried and cost 2.4 times as much per step at 16
//! sub-steps. The soft joint lets the pivot slip off the cart's centre by < 0.5 mm (2
//! sub-steps: 1.7 mm).
//!
//! **Reward.** +1 for every step, the terminating step included (Gymnasium's default,
//! `sutton_barto_reward=False`).
//!
//! **Episode end.** Terminated when |θ| > 12° (0.2095 rad) or |x| > 2.4 after the step;
//! truncated after 200 steps (`CartPole-v0`, solved at a mean return of 195) or 500 steps
//! (`CartPole-v1`, solved at 475). A step after the episode ended is an error
//! ([`EnvError::NeedsReset`]) where Gymnasium warns and returns reward 0.
//!
//! **Reset.** Each state component ~ U(−r, r), r = `init_range`.
//!
//! **Options** (at `make` and per episode at `reset`):
//!
//! | Option | Type | Default | Meaning |
//! |---|---|---|---|
//! | `init_range` | f32 ≥ 0 | 0.05 | half-width r of the uniform reset interval (the thesis uses 0.02, 0.01, 5e-3, 1e-4, 1e-5, 1e-6) |
//! | `initial_state` | `[f32; 4]` or null | null | a fixed start `[x, x_dot, theta, theta_dot]`, overriding `init_range` |
//!
//! **Difference from Gymnasium's physics** (measured by `tests::fidelity_*`, 50 steps from the
//! same states and actions, against the exact ODE of `docs/envs.md` integrated by RK4 at dt/10):
//!
//! | Cases | this port: θ, x (ẋ, θ̇) | Gymnasium's explicit Euler: θ, x (ẋ, θ̇) |
//! |---|---|---|
//! | 12 in-episode runs (4 starts, expert with 0/10/20% flipped pushes, \|θ\| ≤ 0.14) | 4.9e-5 rad, 5.1e-6 m (1.1e-5 m/s, 2.0e-4 rad/s) | 6.6e-2 rad, 7.7e-3 m (1.2e-2 m/s, 2.6e-1 rad/s) |
//! | 3 runs where the pole falls over (\|θ\| up to 4.75 rad) | 2.3e-3 rad, 8.4e-5 m (8.4e-4 m/s, 5.9e-3 rad/s) | 3.1e-1 rad, 8.2e-2 m (1.2e-1 m/s, 1.2 rad/s) |
//!
//! So this port is over a hundred times closer to the exact cart-pole than Gymnasium's own
//! integration. Reset draws come from our PCG stream, not NumPy's: seeds do not match
//! Gymnasium's.
//!
//! **Speed.** About 525k steps per CPU second under a random policy, resets included, against
//! Gymnasium's 130k: 3.9–4.2× over three runs of `benchmarks/env_speed.py --seconds 3` on a
//! busy 2-core machine (before the leapfrog and the locked rail: 1.3×). A step is about 22k
//! instructions (callgrind), 96% of them inside rapier's pipeline step, nearly all of that its
//! fixed cost per world step (the staged solver's set-up and stage synchronisation); with
//! rapier's statistics counters on (its default) it was 24k. The vector form
//! ([`CartPoleVec`], `make_vec`) puts its carts in one world: 8 carts cost about 8k
//! instructions each per step, and each runs bit for bit as this env does.
//!
//! **Expert.** A discrete-time LQR on the model linearised at the upright rest state; it pushes
//! in the direction of the LQR force. It holds all 500 steps of `CartPole-v1` from every
//! default start.
//!
//! **Feedback.** Action space: LEFT → 0, RIGHT → 1. State space: φ = ẋ + 2l·θ̇·cos θ, the pole
//! tip's horizontal velocity; LEFT/RIGHT ask for φ ∓ e (fine keys ∓ fine·e).
//!
//! **Versions.** v1: episodes of 500 steps (v0: 200). Both as Gymnasium 1.4.

mod expert;
mod feedback;
mod physics;
mod scene;
mod vector;

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

pub use feedback::CartPoleFeedback;
use physics::{CartPolePhysics, CartPoleState, FORCE_MAG, TAU};
pub use vector::CartPoleVec;

use crate::registry::Family;
use crate::{
    Action, Env, EnvError, EnvSpec, ObsRows, Observation, Options, Space, Step, VecEnv,
    episode_options, feedback::FeedbackMap,
};

/// Termination angle: 12° in radians, as Gymnasium computes it.
const THETA_THRESHOLD: f32 = 12.0 * 2.0 * std::f32::consts::PI / 360.0;
/// Termination distance of the cart from the rail's centre (m).
const X_THRESHOLD: f32 = 2.4;
/// Gymnasium's picture of a cart-pole (width, height).
const FRAME_SIZE: (usize, usize) = (600, 400);

/// The options of a cart-pole (see the module documentation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct CartPoleOptions {
    /// Half-width of the uniform reset interval of every state component.
    pub init_range: f32,
    /// A fixed start state `[x, x_dot, theta, theta_dot]`, overriding `init_range`.
    pub initial_state: Option<Vec<f32>>,
}

impl Default for CartPoleOptions {
    fn default() -> Self {
        Self {
            init_range: 0.05,
            initial_state: None,
        }
    }
}

/// Where an episode starts.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Start {
    /// Each component ~ U(−r, r).
    Uniform(f32),
    /// This state.
    Fixed(CartPoleState),
}

impl CartPoleOptions {
    /// The start these options ask for; an error naming the env and the value if there is none.
    fn start(&self, env: &str) -> Result<Start, EnvError> {
        let bad = |message: String| EnvError::BadOption {
            env: env.to_string(),
            message,
        };
        if !(self.init_range.is_finite() && self.init_range >= 0.0) {
            return Err(bad(format!(
                "init_range must be finite and ≥ 0, got {}",
                self.init_range
            )));
        }
        match &self.initial_state {
            None => Ok(Start::Uniform(self.init_range)),
            Some(s) => match <CartPoleState>::try_from(s.as_slice()) {
                Ok(state) if state.iter().all(|v| v.is_finite()) => Ok(Start::Fixed(state)),
                _ => Err(bad(format!(
                    "initial_state must be 4 finite numbers [x, x_dot, theta, theta_dot], got {s:?}"
                ))),
            },
        }
    }
}

/// A cart-pole episode runner: `CartPole-v0` or `CartPole-v1`.
#[derive(Clone)]
pub struct CartPole {
    spec: EnvSpec,
    options: CartPoleOptions,
    /// The world, built once and restarted by every reset.
    physics: CartPolePhysics,
    episode: Episode,
}

/// One cart-pole's episode: its reset draws, whether it runs, its last state and step count.
/// The single env and the vector (`vector`) keep one per cart.
#[derive(Clone)]
struct Episode {
    rng: Pcg64,
    /// Whether an episode is running (reset and not ended).
    running: bool,
    /// The last observed state (kept after the episode ends, for `state()` and the expert).
    state: CartPoleState,
    steps: usize,
}

impl Episode {
    fn new() -> Self {
        Self {
            rng: Pcg64::seed_from_u64(0),
            running: false,
            state: [0.0; 4],
            steps: 0,
        }
    }

    /// Starts an episode at `start` (drawn from the PRNG, reseeded first by `seed`); returns
    /// the state it begins in.
    fn begin(&mut self, seed: Option<u64>, start: Start) -> CartPoleState {
        if let Some(seed) = seed {
            self.rng = Pcg64::seed_from_u64(seed);
        }
        self.state = match start {
            Start::Fixed(state) => state,
            Start::Uniform(r) => {
                let r = f64::from(r);
                std::array::from_fn(|_| (r * (2.0 * self.rng.random::<f64>() - 1.0)) as f32)
            }
        };
        self.running = true;
        self.steps = 0;
        self.state
    }

    /// Records the state after a step of an episode under `spec`'s step limit:
    /// `(terminated, truncated)`.
    fn advance(&mut self, state: CartPoleState, spec: &EnvSpec) -> (bool, bool) {
        self.state = state;
        self.steps += 1;
        let [x, _, theta, _] = state;
        let terminated = !(-X_THRESHOLD..=X_THRESHOLD).contains(&x)
            || !(-THETA_THRESHOLD..=THETA_THRESHOLD).contains(&theta);
        let truncated = spec.truncates_at(self.steps);
        self.running = !(terminated || truncated);
        (terminated, truncated)
    }
}

/// The push of an action of `Discrete(2)`: 1 pushes right, 0 left.
fn force(action: &Action) -> f32 {
    if *action == Action::Discrete(1) {
        FORCE_MAG
    } else {
        -FORCE_MAG
    }
}

/// The cart-pole ids: id, step limit, solved threshold.
const VERSIONS: [(&str, usize, f64); 2] =
    [("CartPole-v0", 200, 195.0), ("CartPole-v1", 500, 475.0)];

impl Family for CartPole {
    type Options = CartPoleOptions;

    fn spec(id: &'static str, options: &CartPoleOptions) -> Result<EnvSpec, EnvError> {
        let &(_, max_episode_steps, solved_threshold) = VERSIONS
            .iter()
            .find(|v| v.0 == id)
            .ok_or_else(|| EnvError::unknown_id(id))?;
        options.start(id)?;
        let high = [
            2.0 * X_THRESHOLD,
            f32::INFINITY,
            2.0 * THETA_THRESHOLD,
            f32::INFINITY,
        ];
        Ok(EnvSpec {
            id,
            observation_space: Space::Box {
                low: high.iter().map(|h| -h).collect(),
                high: high.to_vec(),
            },
            action_space: Space::Discrete { n: 2 },
            max_episode_steps: Some(max_episode_steps),
            solved_threshold,
            control_dt: f64::from(TAU),
            state_names: vec!["x", "x_dot", "theta", "theta_dot"],
            render_modes: &["rgb_array"],
        })
    }

    fn make(spec: EnvSpec, options: CartPoleOptions) -> Result<Box<dyn Env>, EnvError> {
        Ok(Box::new(CartPole {
            spec,
            options,
            physics: CartPolePhysics::build([0.0; 4]),
            episode: Episode::new(),
        }))
    }
}

impl Env for CartPole {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(
        &mut self,
        seed: Option<u64>,
        options: Option<&Options>,
    ) -> Result<Observation, EnvError> {
        let start = episode_options(self.spec.id, &self.options, options)?.start(self.spec.id)?;
        let state = self.episode.begin(seed, start);
        self.physics.restart(state);
        Ok(Observation::Vector(state.to_vec()))
    }

    fn step(&mut self, action: &Action) -> Result<Step, EnvError> {
        self.spec.action_space.check_action(self.spec.id, action)?;
        if !self.episode.running {
            return Err(EnvError::needs_reset(self.spec.id));
        }
        self.physics.step(force(action));
        let (terminated, truncated) = self.episode.advance(self.physics.state(), &self.spec);
        Ok(Step {
            obs: Observation::Vector(self.episode.state.to_vec()),
            reward: 1.0,
            terminated,
            truncated,
            info: Vec::new(),
        })
    }

    fn state(&self) -> Vec<f32> {
        self.episode.state.to_vec()
    }

    fn scene(&mut self) -> Option<crate::scene::Scene> {
        Some(scene::scene(&self.episode.state))
    }

    fn frame_size(&self) -> (usize, usize) {
        FRAME_SIZE
    }

    fn expert(&self) -> Action {
        Action::Discrete(usize::from(expert::pushes_right(&self.episode.state)))
    }

    fn feedback(&self) -> &dyn FeedbackMap {
        &CartPoleFeedback
    }

    fn boxed_clone(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }

    /// The carts of the next `n` episodes in one world ([`CartPoleVec`]): the stream is drawn
    /// only at reset, and carts in one world run bit for bit as alone.
    fn next_episodes(
        &self,
        n: usize,
        seed: Option<u64>,
        obs: ObsRows<'_>,
    ) -> Option<Result<Box<dyn VecEnv>, EnvError>> {
        let vector = CartPoleVec::next_episodes(self, n, seed, obs);
        Some(vector.map(|v| Box::new(v) as Box<dyn VecEnv>))
    }
}

#[cfg(test)]
mod tests;
