//! Every env by id: `make("CartPole-v0", &options)`.

use crate::{Env, EnvError, Options};

/// One registered env id.
pub struct Registration {
    pub id: &'static str,
    /// One line for `--help` and listings.
    pub summary: &'static str,
    pub make: fn(&Options) -> Result<Box<dyn Env>, EnvError>,
}

/// All registered envs, in a stable order.
pub const REGISTRY: &[Registration] = &[
    Registration {
        id: "LunarLander-v3",
        summary: "Gymnasium's lunar lander on rapier2d, Discrete(4) engines",
        make: crate::lander::make_discrete,
    },
    Registration {
        id: "LunarLanderContinuous-v3",
        summary: "Gymnasium's lunar lander on rapier2d, continuous [main, lateral] throttles",
        make: crate::lander::make_continuous,
    },
];

/// The registered ids.
pub fn ids() -> impl Iterator<Item = &'static str> {
    REGISTRY.iter().map(|r| r.id)
}

/// Builds the env `id` with `options` (its own option struct; unknown keys are errors).
pub fn make(id: &str, options: &Options) -> Result<Box<dyn Env>, EnvError> {
    let registration = REGISTRY
        .iter()
        .find(|r| r.id == id)
        .ok_or_else(|| EnvError::UnknownId {
            id: id.to_string(),
            known: ids().collect::<Vec<_>>().join(", "),
        })?;
    (registration.make)(options)
}
