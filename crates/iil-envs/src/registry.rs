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
        id: "KukaReach-v0",
        summary: "KUKA iiwa reaches one of 4 targets from camera images, Discrete(6) tip moves",
        make: crate::kuka::make_discrete,
    },
    Registration {
        id: "KukaReachContinuous-v0",
        summary: "KUKA iiwa reaches one of 4 targets from camera images, Box(3) tip velocity",
        make: crate::kuka::make_continuous,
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
