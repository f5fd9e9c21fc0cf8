//! Every env by id: `make("CartPole-v0", &options)`.

use crate::{Env, EnvError, Options, cartpole::CartPole, reacher::Reacher};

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
        id: "CartPole-v0",
        summary: "cart-pole on rapier2d, Discrete(2), 200 steps",
        make: CartPole::v0,
    },
    Registration {
        id: "CartPole-v1",
        summary: "cart-pole on rapier2d, Discrete(2), 500 steps",
        make: CartPole::v1,
    },
    Registration {
        id: crate::reacher::REACHER_ID,
        summary: "two-link arm reaching a random target (Gymnasium Reacher-v5 on rapier2d)",
        make: Reacher::make_standard,
    },
    Registration {
        id: crate::reacher::REACHER_FIXED_GOAL_ID,
        summary: "Reacher-v5 with the target fixed at (0.1, 0.1) and hidden from the agent",
        make: Reacher::make_fixed_goal,
    },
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
