//! The `Env` trait every environment implements, and what it returns.

use serde::Serialize;

use crate::scene::Scene;
use crate::{
    Action, EnvError, Image, ObsRows, Observation, Options, Space, VecEnv, feedback::FeedbackMap,
};

/// What an environment is: its id, spaces, episode limit, solved threshold, control period and
/// pictures. [`crate::spec`] gives it for an id and options without building the env.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnvSpec {
    /// The registered id.
    pub id: &'static str,
    /// What [`Env::reset`] and [`Env::step`] observe.
    pub observation_space: Space,
    /// What [`Env::step`] takes.
    pub action_space: Space,
    /// Truncation limit: an episode never runs longer than this many steps. `None`: the env has
    /// no limit of its own and something outside it ends episodes (Gymnasium's `TimeLimit`
    /// over `gymnasium.make`'s envs, so that `make(id, max_episode_steps=N)` holds for any N).
    pub max_episode_steps: Option<usize>,
    /// The evaluation mean return at which the task counts as solved.
    pub solved_threshold: f64,
    /// Simulated seconds per `step`.
    pub control_dt: f64,
    /// Names of the components of [`Env::state`], in order.
    pub state_names: Vec<&'static str>,
    /// Gymnasium's render modes: `["rgb_array"]` for an env whose [`Env::render`] draws a
    /// picture, empty for one that draws none.
    pub render_modes: &'static [&'static str],
}

impl EnvSpec {
    /// Whether an episode that has run `steps` steps is cut by the step limit.
    pub fn truncates_at(&self, steps: usize) -> bool {
        self.max_episode_steps.is_some_and(|limit| steps >= limit)
    }
}

/// The result of one [`Env::step`], as Gymnasium's `(obs, reward, terminated, truncated, info)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    pub obs: Observation,
    pub reward: f64,
    /// The episode reached a terminal state of the task (success, failure).
    pub terminated: bool,
    /// The episode was cut by the step limit.
    pub truncated: bool,
    /// Extra per-step figures (`"final_distance"`, `"target"`, ...); empty for most envs.
    pub info: Vec<(&'static str, f64)>,
}

impl Step {
    /// The episode is over, for either reason.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A simulated task. `Clone` (through [`Env::boxed_clone`]) is a full snapshot: a teacher may
/// clone the env, try an action on the clone and throw it away.
pub trait Env: Send + Sync {
    /// Id, spaces, limits.
    fn spec(&self) -> &EnvSpec;

    /// Starts an episode. `seed` reseeds the env's PRNG (else it continues its stream);
    /// `options` override the env's construction options for this episode only.
    fn reset(
        &mut self,
        seed: Option<u64>,
        options: Option<&Options>,
    ) -> Result<Observation, EnvError>;

    /// Advances one control period with `action`, which must belong to the action space.
    fn step(&mut self, action: &Action) -> Result<Step, EnvError>;

    /// The full privileged physical state (names in [`EnvSpec::state_names`]).
    fn state(&self) -> Vec<f32>;

    /// The oracle controller's action for the current state.
    fn expert(&self) -> Action;

    /// How feedback keys become corrections in action space and in state space.
    fn feedback(&self) -> &dyn FeedbackMap;

    /// A snapshot of the whole env, PRNG included.
    fn boxed_clone(&self) -> Box<dyn Env>;

    /// The episodes of this env's next `n` resets side by side: a [`VecEnv`] whose env i
    /// starts where the (i+1)-th of `n` resets of this env would (the first with `seed`, the
    /// others continuing the PRNG stream, default options), its first observations written
    /// into `obs`, and steps bit for bit as that episode would here until it ends. This env
    /// does not move.
    ///
    /// `None` (the default) where that cannot be: where the episodes do not share a world
    /// cheaper than they run alone, or where an episode's start depends on the one before it
    /// beyond the reset's own draws (the landers draw their engines' dispersion from the
    /// stream at every step, so each episode starts where the steps of the last one left it).
    fn next_episodes(
        &self,
        n: usize,
        seed: Option<u64>,
        obs: ObsRows<'_>,
    ) -> Option<Result<Box<dyn VecEnv>, EnvError>> {
        let _ = (n, seed, obs);
        None
    }

    /// What a person watching sees now (`scene`); `None` for an env that draws nothing (the
    /// default), whose [`EnvSpec::render_modes`] is empty.
    fn scene(&mut self) -> Option<Scene> {
        None
    }

    /// The width and height of [`Env::render`]'s pictures (Gymnasium's, where Gymnasium has
    /// the env).
    fn frame_size(&self) -> (usize, usize) {
        (600, 400)
    }

    /// A picture of the current state for a person watching (Gymnasium's
    /// `render_mode="rgb_array"`): the scene drawn at the frame size.
    fn render(&mut self) -> Option<Image> {
        let (width, height) = self.frame_size();
        Some(self.scene()?.raster(width, height))
    }
}

impl Clone for Box<dyn Env> {
    fn clone(&self) -> Self {
        self.boxed_clone()
    }
}
