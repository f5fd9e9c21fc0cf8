//! Every env by id: `make("CartPole-v0", &options)` builds one, `spec("CartPole-v0", &options)`
//! says what it would be without building it, `registration(id).options()` lists what options it
//! takes. Options are parsed once, into the env's typed options struct, here.

use std::borrow::Cow;

use schemars::JsonSchema;
use serde::{Serialize, de::DeserializeOwned};

use crate::options::{merge_options, option_schema};
use crate::{
    Env, EnvError, EnvOption, EnvSpec, Options, cartpole::CartPole, kuka::KukaReach,
    lander::LunarLander, reacher::Reacher,
};

/// What the registry needs of the envs of one module: their typed options, and their spec and
/// construction from those options.
pub(crate) trait Family {
    /// The options: serde, unknown keys denied, every key defaulted.
    type Options: Clone + Default + Serialize + DeserializeOwned + JsonSchema;

    /// The options of `id` when none are given.
    fn defaults(_id: &str) -> Self::Options {
        Self::Options::default()
    }

    /// The spec of the env `id` under `options`, which it checks; builds nothing.
    fn spec(id: &'static str, options: &Self::Options) -> Result<EnvSpec, EnvError>;

    /// The env of `spec` (from [`Family::spec`]) with `options`.
    fn make(spec: EnvSpec, options: Self::Options) -> Result<Box<dyn Env>, EnvError>;
}

/// One registered env id.
pub struct Registration {
    /// The id.
    pub id: &'static str,
    /// One line for `--help` and listings.
    pub summary: &'static str,
    spec: fn(&'static str, &Options) -> Result<EnvSpec, EnvError>,
    make: Make,
    options: fn(&'static str) -> Vec<EnvOption>,
}

/// Builds the env of an id with options.
type Make = fn(&'static str, &Options) -> Result<Box<dyn Env>, EnvError>;

impl Registration {
    /// The id `id` of the family `F`.
    const fn of<F: Family>(id: &'static str, summary: &'static str) -> Self {
        Registration {
            id,
            summary,
            spec: |id, options| Ok(parse::<F>(id, options)?.0),
            make: |id, options| {
                let (spec, options) = parse::<F>(id, options)?;
                F::make(spec, options)
            },
            options: |id| {
                let mut options = option_schema(&F::defaults(id));
                if let Ok(EnvSpec {
                    max_episode_steps: Some(limit),
                    ..
                }) = F::spec(id, &F::defaults(id))
                {
                    options.push(step_limit_option(limit));
                }
                options
            },
        }
    }

    /// The spec of this env under `options` (a JSON object of its options; unknown keys and bad
    /// values are errors naming them), without building it.
    pub fn spec(&self, options: &Options) -> Result<EnvSpec, EnvError> {
        (self.spec)(self.id, options)
    }

    /// Builds this env with `options`.
    pub fn make(&self, options: &Options) -> Result<Box<dyn Env>, EnvError> {
        (self.make)(self.id, options)
    }

    /// The options this env takes, by name, with this id's defaults.
    pub fn options(&self) -> Vec<EnvOption> {
        (self.options)(self.id)
    }
}

/// `options` over `id`'s defaults, and the spec they give.
pub(crate) fn parse<F: Family>(
    id: &'static str,
    options: &Options,
) -> Result<(EnvSpec, F::Options), EnvError> {
    let (limit, own) = step_limit(id, options)?;
    let options = merge_options(id, &F::defaults(id), &own, &[STEP_LIMIT_OPTION])?;
    let mut spec = F::spec(id, &options)?;
    if let Some(limit) = limit {
        spec.max_episode_steps = limit;
    }
    Ok((spec, options))
}

/// The option every env takes besides its own: the step at which an episode is truncated
/// (default: the id's limit), as `gymnasium.make_vec(id, n, max_episode_steps=N)` sets it, or
/// `null` for no limit of the env's own (`gymnasium.make`'s envs: its `TimeLimit` cuts them).
pub const STEP_LIMIT_OPTION: &str = "max_episode_steps";

/// `options` without [`STEP_LIMIT_OPTION`], and its value if given: a positive integer, or
/// `None` for no limit.
fn step_limit<'a>(
    id: &str,
    options: &'a Options,
) -> Result<(Option<Option<usize>>, Cow<'a, Options>), EnvError> {
    let Some(value) = options.get(STEP_LIMIT_OPTION) else {
        return Ok((None, Cow::Borrowed(options)));
    };
    let mut own = options.clone();
    own.remove(STEP_LIMIT_OPTION);
    if value.is_null() {
        return Ok((Some(None), Cow::Owned(own)));
    }
    match value.as_u64().and_then(|n| usize::try_from(n).ok()) {
        Some(n) if n >= 1 => Ok((Some(Some(n)), Cow::Owned(own))),
        _ => Err(EnvError::BadOption {
            env: id.to_string(),
            message: format!("`{STEP_LIMIT_OPTION}` = {value} is not a positive integer or null"),
        }),
    }
}

/// The schema entry of [`STEP_LIMIT_OPTION`] with the id's limit as its default.
fn step_limit_option(default: usize) -> EnvOption {
    EnvOption {
        name: STEP_LIMIT_OPTION.to_string(),
        default: default.into(),
        schema: serde_json::json!({
            "type": ["integer", "null"],
            "minimum": 1,
            "description": "The step at which an episode is truncated (every env takes it); \
                null: no limit of the env's own.",
        }),
    }
}

/// All registered envs, in a stable order.
pub const REGISTRY: &[Registration] = &[
    Registration::of::<CartPole>(
        "CartPole-v0",
        "cart-pole on rapier2d, Discrete(2), 200 steps",
    ),
    Registration::of::<CartPole>(
        "CartPole-v1",
        "cart-pole on rapier2d, Discrete(2), 500 steps",
    ),
    Registration::of::<Reacher>(
        crate::reacher::REACHER_ID,
        "two-link arm reaching a random target (Gymnasium Reacher-v5 on rapier2d)",
    ),
    Registration::of::<Reacher>(
        crate::reacher::REACHER_FIXED_GOAL_ID,
        "Reacher-v5 with the target fixed at (0.1, 0.1) and hidden from the agent",
    ),
    Registration::of::<KukaReach>(
        "KukaReach-v0",
        "KUKA iiwa reaches one of 4 targets from camera images, Discrete(6) tip moves",
    ),
    Registration::of::<KukaReach>(
        "KukaReachContinuous-v0",
        "KUKA iiwa reaches one of 4 targets from camera images, Box(3) tip velocity",
    ),
    Registration::of::<LunarLander>(
        "LunarLander-v3",
        "Gymnasium's lunar lander on rapier2d, Discrete(4) engines",
    ),
    Registration::of::<LunarLander>(
        "LunarLanderContinuous-v3",
        "Gymnasium's lunar lander on rapier2d, continuous [main, lateral] throttles",
    ),
];

/// The registered ids.
pub fn ids() -> impl Iterator<Item = &'static str> {
    REGISTRY.iter().map(|r| r.id)
}

/// The registration of `id`; an unknown id is an error listing the known ones.
pub fn registration(id: &str) -> Result<&'static Registration, EnvError> {
    REGISTRY
        .iter()
        .find(|r| r.id == id)
        .ok_or_else(|| EnvError::unknown_id(id))
}

/// Builds the env `id` with `options` (its own option struct; unknown keys are errors).
pub fn make(id: &str, options: &Options) -> Result<Box<dyn Env>, EnvError> {
    registration(id)?.make(options)
}

/// The spec of the env `id` under `options`, without building it: what `make(id,
/// options)?.spec()` is.
pub fn spec(id: &str, options: &Options) -> Result<EnvSpec, EnvError> {
    registration(id)?.spec(options)
}
