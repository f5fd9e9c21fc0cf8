//! The options of `KukaReach-v0` and `KukaReachContinuous-v0`.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::reach::{CAMERA_EYE, CAMERA_LOOK_AT};
use super::scene::TARGET_POSITIONS;
use crate::EnvError;

/// What the agent observes.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum KukaObservation {
    /// The camera image, `height × width × 3` u8.
    Image,
    /// Joint angles (7), end-effector position (3) and target position (3), f32.
    Vector,
}

/// The path the expert (the scripted teachers' reference) takes to the target.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum KukaExpert {
    /// Along the axis of largest remaining tip–target error: the tip comes down while it
    /// moves across.
    LargestError,
    /// Across first, along the larger horizontal error while either exceeds half a step, then
    /// straight down: the tip is over the target before it descends.
    DescendLast,
}

/// Options (a JSON object; unknown keys are errors). At `reset`, only `step`, `target`,
/// `start_noise` and `expert` may change; the others fix the spaces or the model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct KukaReachOptions {
    /// End-effector move per step (m): the discrete step, and the continuous step at |a| = 1.
    pub step: f64,
    /// Camera image or vector observations.
    pub observation: KukaObservation,
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// A fixed target position (index into the four places); `None` draws one at each reset.
    pub target: Option<usize>,
    /// The start position of the end effector is the home position plus U(−n, n) per axis (m).
    pub start_noise: f64,
    /// Another URDF file for the arm (default: the bundled `data/kuka_iiwa/kuka_iiwa.urdf`).
    pub urdf: Option<String>,
    /// The camera position (m); it looks at the fixed point `CAMERA_LOOK_AT`. The default,
    /// `CAMERA_EYE`, is behind and above the far edge of the table on the +y side.
    pub camera_eye: [f32; 3],
    /// The expert's path to the target.
    pub expert: KukaExpert,
}

impl Default for KukaReachOptions {
    fn default() -> Self {
        KukaReachOptions {
            step: 0.02,
            observation: KukaObservation::Image,
            width: 64,
            height: 64,
            target: None,
            start_noise: 0.05,
            urdf: None,
            camera_eye: CAMERA_EYE,
            expert: KukaExpert::LargestError,
        }
    }
}

impl KukaReachOptions {
    /// Checks the values; errors name `env`, the option and the value.
    pub fn validate(&self, env: &str) -> Result<(), EnvError> {
        let bad = |message: String| {
            Err(EnvError::BadOption {
                env: env.to_string(),
                message,
            })
        };
        if !(self.step > 0.0 && self.step <= 0.1) {
            return bad(format!("step must be in (0, 0.1] m, got {}", self.step));
        }
        for (name, value) in [("width", self.width), ("height", self.height)] {
            if !(8..=1024).contains(&value) {
                return bad(format!("{name} must be in 8..=1024 pixels, got {value}"));
            }
        }
        if let Some(t) = self.target.filter(|&t| t >= TARGET_POSITIONS.len()) {
            return bad(format!(
                "target must be 0..{}, got {t}",
                TARGET_POSITIONS.len()
            ));
        }
        let eye = self.camera_eye;
        let offset: f32 = (0..3).map(|i| (eye[i] - CAMERA_LOOK_AT[i]).powi(2)).sum();
        // The camera's up is +z: it must not look straight down or up.
        let horizontal = (eye[0] - CAMERA_LOOK_AT[0]).hypot(eye[1] - CAMERA_LOOK_AT[1]);
        if !(eye.iter().all(|v| v.is_finite() && v.abs() <= 10.0)
            && offset.sqrt() >= 0.3
            && horizontal >= 0.05)
        {
            return bad(format!(
                "camera_eye must be finite, within 10 m, at least 0.3 m from the look-at point \
                 {CAMERA_LOOK_AT:?} and not straight above or below it, got {eye:?}"
            ));
        }
        if !(0.0..=0.1).contains(&self.start_noise) {
            return bad(format!(
                "start_noise must be in [0, 0.1] m, got {}",
                self.start_noise
            ));
        }
        Ok(())
    }

    /// Checks that the reset options `episode` only change what may change per episode.
    pub fn check_episode(&self, env: &str, episode: &KukaReachOptions) -> Result<(), EnvError> {
        let fixed = [
            ("observation", self.observation != episode.observation),
            ("width", self.width != episode.width),
            ("height", self.height != episode.height),
            ("urdf", self.urdf != episode.urdf),
            ("camera_eye", self.camera_eye != episode.camera_eye),
        ];
        match fixed.iter().find(|(_, changed)| *changed) {
            Some((name, _)) => Err(EnvError::BadOption {
                env: env.to_string(),
                message: format!("{name} is fixed at make() and cannot change at reset()"),
            }),
            None => episode.validate(env),
        }
    }
}
