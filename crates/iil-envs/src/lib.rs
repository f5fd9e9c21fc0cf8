//! Physics environments for interactive imitation learning.
//!
//! Cart-pole, a two-link reacher and a lunar lander on rapier2d, and a KUKA arm reaching from
//! camera images on rapier3d, each faithful to its Gymnasium definition, each with an expert
//! (an oracle controller on the privileged state) and its feedback mappings. No learning here.
//! The registry ([`make`], [`spec`], [`registration`]) knows every env by id: [`spec`] tells an
//! env's spaces, limits and pictures without building it, and each env's options are a typed
//! struct whose fields are also its option schema ([`Registration::options`]).
//!
//! ```no_run
//! use iil_envs::{make, spec, Options};
//! assert_eq!(spec("CartPole-v0", &Options::new()).unwrap().max_episode_steps, Some(200));
//! let mut env = make("CartPole-v0", &Options::new()).unwrap();
//! env.reset(Some(0), None).unwrap();
//! let mut episode_return = 0.0;
//! loop {
//!     let action = env.expert();
//!     let step = env.step(&action).unwrap();
//!     episode_return += step.reward;
//!     if step.done() { break; }
//! }
//! println!("expert return {episode_return}");
//! ```

pub mod cartpole;
mod env;
mod error;
pub mod feedback;
mod frame_png;
pub mod kuka;
mod lander;
mod options;
pub mod reacher;
mod registry;
mod sample;
pub mod scene;
mod space;
mod vector;
mod world2d;

pub use env::{Env, EnvSpec, Step};
pub use error::EnvError;
pub use feedback::{ActionCorrection, FeatureCorrection, FeedbackMap, Key, Keys};
pub use frame_png::{png_bytes, write_png};
pub use lander::{LanderOptions, LunarLander};
pub(crate) use options::episode_options;
pub use options::{EnvOption, Options};
pub use registry::{REGISTRY, Registration, STEP_LIMIT_OPTION, ids, make, registration, spec};
pub use sample::sample_action;
pub use space::{Action, Image, Observation, Space};
pub use vector::{EnvVec, ObsRows, StepRows, VecEnv, make_vec};
