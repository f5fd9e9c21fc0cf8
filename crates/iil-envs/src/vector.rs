//! N envs of one id stepped in one call: [`VecEnv`], with Gymnasium 1.x's vector conventions
//! (its `SyncVectorEnv`'s default `AutoresetMode.NEXT_STEP`: the step after an env's episode
//! ended resets that env instead of stepping it, with reward 0 and both flags false).
//!
//! [`make_vec`] gives the cart-poles all in one rapier world (`cartpole::CartPoleVec`: each
//! cart runs bit for bit as a single `CartPole` does, and rapier's fixed cost of a world step
//! is paid once for all of them) and every other id as N separate envs ([`EnvVec`]).

use crate::{Action, Env, EnvError, EnvSpec, Image, Observation, Options};

/// N envs of one id with next-step autoreset. The results of a call are written row by row
/// into the caller's buffers (row i is env i), e.g. straight into numpy arrays.
pub trait VecEnv: Send + Sync {
    /// One env's id, spaces and limits.
    fn spec(&self) -> &EnvSpec;

    /// The number of envs.
    fn num_envs(&self) -> usize;

    /// Resets every env, env i with `seeds[i]` (else it continues its PRNG stream) and
    /// `options` for this episode; writes the first observations into `obs`.
    ///
    /// # Panics
    /// If `seeds` or `obs` is not sized for [`VecEnv::num_envs`] envs of the spec's spaces.
    fn reset(
        &mut self,
        seeds: &[Option<u64>],
        options: Option<&Options>,
        obs: ObsRows<'_>,
    ) -> Result<(), EnvError>;

    /// Steps env i with `actions[i]`, or resets it (default options) if its episode ended at
    /// the previous step. Every action is checked against the action space before any env
    /// moves: a bad one leaves every env as it was.
    ///
    /// # Panics
    /// If `out` is not sized for [`VecEnv::num_envs`] envs of the spec's spaces.
    fn step(&mut self, actions: &[Action], out: StepRows<'_>) -> Result<(), EnvError>;

    /// Each env's picture of its current state (`None` for envs that draw none).
    fn render(&mut self) -> Vec<Option<Image>>;

    /// Env i's full privileged state ([`Env::state`]).
    fn state(&self, i: usize) -> Vec<f32>;
}

/// The observations of a batch, flat and row by row: f32 vectors or uint8 images.
pub enum ObsRows<'a> {
    Vector(&'a mut [f32]),
    Image(&'a mut [u8]),
}

impl ObsRows<'_> {
    /// Writes `obs` as row `i` (of `dim` values).
    fn write(&mut self, i: usize, dim: usize, obs: &Observation, id: &str) -> Result<(), EnvError> {
        match (self, obs) {
            (ObsRows::Vector(rows), Observation::Vector(v)) => {
                rows[i * dim..(i + 1) * dim].copy_from_slice(v)
            }
            (ObsRows::Image(rows), Observation::Image(image)) => {
                rows[i * dim..(i + 1) * dim].copy_from_slice(&image.rgb)
            }
            _ => {
                return Err(EnvError::BadOption {
                    env: id.to_string(),
                    message: "an observation does not belong to the observation space".into(),
                });
            }
        }
        Ok(())
    }

    /// Row `i` of a batch of f32 vectors of `dim` values, `None` for images.
    pub(crate) fn vector_row(&mut self, i: usize, dim: usize) -> Option<&mut [f32]> {
        match self {
            ObsRows::Vector(rows) => Some(&mut rows[i * dim..(i + 1) * dim]),
            ObsRows::Image(_) => None,
        }
    }
}

/// Where a step of the batch goes: row i of each buffer belongs to env i.
pub struct StepRows<'a> {
    pub obs: ObsRows<'a>,
    pub rewards: &'a mut [f64],
    pub terminated: &'a mut [bool],
    pub truncated: &'a mut [bool],
    /// Each env's extra figures of this step (empty after an autoreset).
    pub info: &'a mut [Vec<(&'static str, f64)>],
}

/// Checks that there are `n` actions, each in the action space of `spec`.
pub(crate) fn check_actions(spec: &EnvSpec, actions: &[Action], n: usize) -> Result<(), EnvError> {
    if actions.len() != n {
        return Err(EnvError::BadAction {
            env: spec.id.to_string(),
            space: spec.action_space.to_string(),
            value: format!("{} actions", actions.len()),
            reason: format!("expected one per env, {n}"),
        });
    }
    actions
        .iter()
        .try_for_each(|action| spec.action_space.check_action(spec.id, action))
}

/// The envs `id` (with `options`) as a [`VecEnv`] of `num_envs` envs.
pub fn make_vec(id: &str, num_envs: usize, options: &Options) -> Result<Box<dyn VecEnv>, EnvError> {
    if num_envs == 0 {
        return Err(EnvError::BadOption {
            env: id.to_string(),
            message: "num_envs must be >= 1, got 0".into(),
        });
    }
    if let Some(cartpoles) = crate::cartpole::CartPoleVec::of_id(id, num_envs, options) {
        return Ok(Box::new(cartpoles?));
    }
    let envs = (0..num_envs)
        .map(|_| crate::make(id, options))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Box::new(EnvVec::new(envs)))
}

/// Any envs of one id, each stepped on its own, in order.
pub struct EnvVec {
    envs: Vec<Box<dyn Env>>,
    /// The env's episode ended at the last step: the next step resets it.
    autoreset: Vec<bool>,
}

impl EnvVec {
    /// The envs `envs` (at least one, all of one id) as one vector env.
    ///
    /// # Panics
    /// If `envs` is empty.
    pub fn new(envs: Vec<Box<dyn Env>>) -> Self {
        assert!(!envs.is_empty(), "a vector env needs at least one env");
        Self {
            autoreset: vec![false; envs.len()],
            envs,
        }
    }

    fn obs_dim(&self) -> usize {
        self.spec().observation_space.flat_dim()
    }
}

impl VecEnv for EnvVec {
    fn spec(&self) -> &EnvSpec {
        self.envs[0].spec()
    }

    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    fn reset(
        &mut self,
        seeds: &[Option<u64>],
        options: Option<&Options>,
        mut obs: ObsRows<'_>,
    ) -> Result<(), EnvError> {
        assert_eq!(seeds.len(), self.envs.len(), "one seed per env");
        let dim = self.obs_dim();
        for (i, (env, seed)) in self.envs.iter_mut().zip(seeds).enumerate() {
            let first = env.reset(*seed, options)?;
            obs.write(i, dim, &first, env.spec().id)?;
        }
        self.autoreset.fill(false);
        Ok(())
    }

    fn step(&mut self, actions: &[Action], mut out: StepRows<'_>) -> Result<(), EnvError> {
        check_actions(self.spec(), actions, self.envs.len())?;
        let dim = self.obs_dim();
        for (i, (env, action)) in self.envs.iter_mut().zip(actions).enumerate() {
            let id = env.spec().id;
            if self.autoreset[i] {
                out.obs.write(i, dim, &env.reset(None, None)?, id)?;
                (out.rewards[i], out.terminated[i], out.truncated[i]) = (0.0, false, false);
                out.info[i].clear();
                self.autoreset[i] = false;
                continue;
            }
            let step = env.step(action)?;
            out.obs.write(i, dim, &step.obs, id)?;
            (out.rewards[i], out.terminated[i], out.truncated[i]) =
                (step.reward, step.terminated, step.truncated);
            self.autoreset[i] = step.done();
            out.info[i] = step.info;
        }
        Ok(())
    }

    fn render(&mut self) -> Vec<Option<Image>> {
        self.envs.iter_mut().map(|env| env.render()).collect()
    }

    fn state(&self, i: usize) -> Vec<f32> {
        self.envs[i].state()
    }
}
