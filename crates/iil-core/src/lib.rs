//! Networks and interactive imitation learning algorithms.
//!
//! D-COACH (corrections in action space, thesis Table 3.1), TIPS (corrections in state space
//! through a learned forward dynamics model, Table 4.1), HG-DAgger and BC, on f32 slices and a
//! small [`ActionSpace`]: no physics and no env types, so every env and every teacher plugs in.
//! Every algorithm implements [`Agent`], the interface the teaching loop drives; the loop
//! turns env spaces, actions and key mappings into [`ActionSpace`], [`Action`],
//! [`ActionCorrection`] / [`FeatureCorrection`], and an env's φ into a
//! [`tips::StateFeatures`]. Full agent state saves to one safetensors file ([`checkpoint`]).
//!
//! ```
//! use iil_core::{Action, ActionCorrection, ActionSpace, Agent, DCoach, DCoachConfig, Feedback, Mode, Moment, Transition};
//! use iil_core::config::LearnerConfig;
//!
//! let space = ActionSpace::uniform_box(2, -1.0, 1.0);
//! // Policy 32-32, minibatches of 32, 5 updates per event, e 1.0.
//! let config = DCoachConfig { error_constant: 1.0, learner: LearnerConfig::new(&[32, 32], 32).with_updates(5) };
//! let mut agent = DCoach::new(8, space, config, 7).unwrap();
//! let obs = [0.0f32; 8];
//! let proposed = agent.act(&obs, Mode::Train).unwrap();
//! let up = Feedback::Action(ActionCorrection::Shift { h: vec![Some(1.0), None] });
//! let report = agent.feedback(Moment { obs: &obs, action: &proposed }, &up).unwrap();
//! assert_eq!(report.updates.immediate, 5);
//! agent.step_done(Transition { obs: &obs, action: &report.label.action, next_obs: &obs }).unwrap();
//! ```

mod action;
mod action_correction;
mod agent;
pub mod augment;
mod bc;
pub mod buffers;
pub mod checkpoint;
pub mod config;
mod dcoach;
mod error;
mod exploration;
mod feedback;
mod hg_dagger;
mod learner;
mod learner_agent;
pub mod nn;
mod policy;
pub mod tips;

pub use action::{Action, ActionSpace, clip};
pub use action_correction::ActionCorrection;
pub use agent::{Agent, Mode, Moment, Transition};
pub use bc::{Bc, BcConfig};
pub use buffers::{DemoBuffer, ExperienceBuffer};
pub use dcoach::{DCoach, DCoachConfig};
pub use error::CoreError;
pub use exploration::Exploration;
pub use feedback::{
    Algorithm, FeatureCorrection, Feedback, FeedbackKind, FeedbackReport, Label, Updates,
};
pub use hg_dagger::{HgDagger, HgDaggerConfig};
pub use learner::{Append, PolicyLearner};
pub use policy::{Policy, argmax};
pub use tips::{Tips, TipsConfig};
