//! The one place where env types (iil-envs) become learning types (iil-core): spaces, actions,
//! key-mapping corrections, observations and an env's φ. (A state-space key mapping,
//! `FeedbackMap::feature_correction`, already is the core's [`iil_core::FeatureCorrection`]:
//! both are `Vec<Option<f32>>`, h per feature of φ.)
//!
//! The two crates deliberately share no types (the core knows no physics, the envs no
//! learning); the teaching loop and the teachers convert here and nowhere else.

use iil_core::tips::StateFeatures;
use iil_core::{ActionCorrection, ActionSpace};
use iil_envs::{Env, Observation, Space};

/// An env value the learning side cannot represent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConvertError {
    /// The env's action space is not one the algorithms work with.
    #[error("{env}: action space {space} is not a Discrete or a bounded Box")]
    ActionSpace {
        /// The env id.
        env: String,
        /// The space.
        space: String,
    },
}

/// The algorithms' description of `env`'s action space (a box needs finite bounds).
pub fn action_space(env: &str, space: &Space) -> Result<ActionSpace, ConvertError> {
    let refuse = || ConvertError::ActionSpace {
        env: env.to_string(),
        space: space.to_string(),
    };
    match space {
        Space::Discrete { n } => Ok(ActionSpace::Discrete { n: *n }),
        Space::Box { low, high } => {
            let finite = low.iter().chain(high).all(|x| x.is_finite());
            finite
                .then(|| ActionSpace::Box {
                    low: low.clone(),
                    high: high.clone(),
                })
                .ok_or_else(refuse)
        }
        Space::Image { .. } => Err(refuse()),
    }
}

/// An env action as the core's (same shape: an index or a vector).
pub fn to_core_action(action: &iil_envs::Action) -> iil_core::Action {
    match action {
        iil_envs::Action::Discrete(i) => iil_core::Action::Discrete(*i),
        iil_envs::Action::Continuous(a) => iil_core::Action::Continuous(a.clone()),
    }
}

/// A core action as the env's.
pub fn to_env_action(action: &iil_core::Action) -> iil_envs::Action {
    match action {
        iil_core::Action::Discrete(i) => iil_envs::Action::Discrete(*i),
        iil_core::Action::Continuous(a) => iil_envs::Action::Continuous(a.clone()),
    }
}

/// An action as a flat vector: a discrete action is its index, a continuous one its values.
pub fn action_values(action: &iil_core::Action) -> Vec<f32> {
    match action {
        iil_core::Action::Discrete(i) => vec![*i as f32],
        iil_core::Action::Continuous(a) => a.clone(),
    }
}

/// What the env's key mapping means in action space, as the core's label mapping.
pub fn action_correction(correction: iil_envs::ActionCorrection) -> ActionCorrection {
    match correction {
        iil_envs::ActionCorrection::Shift { h } => ActionCorrection::Shift { h },
        iil_envs::ActionCorrection::Discrete { action } => ActionCorrection::Discrete { action },
        iil_envs::ActionCorrection::Stop => ActionCorrection::Stop,
    }
}

/// Writes the observation the policy sees into `out`: a vector as it is, an RGB image as its
/// bytes scaled to [0, 1] in HWC order (what the core's image networks take).
pub fn observation_vector(obs: &Observation, out: &mut Vec<f32>) {
    out.clear();
    match obs {
        Observation::Vector(v) => out.extend_from_slice(v),
        Observation::Image(image) => out.extend(image.rgb.iter().map(|&b| f32::from(b) / 255.0)),
    }
}

/// An env's φ ([`iil_envs::FeedbackMap::features`]) as TIPS' [`StateFeatures`]. It keeps its
/// own snapshot of the env, because the feature map belongs to the env.
pub struct EnvFeatures {
    env: Box<dyn Env>,
    dim: usize,
}

impl EnvFeatures {
    /// φ of `env` (a snapshot is taken; the env itself is not borrowed).
    pub fn new(env: &dyn Env) -> Self {
        EnvFeatures {
            dim: env.feedback().feature_names().len(),
            env: env.boxed_clone(),
        }
    }
}

impl StateFeatures for EnvFeatures {
    fn dim(&self) -> usize {
        self.dim
    }

    fn eval(&self, obs: &[f32], out: &mut [f32]) {
        self.env.feedback().features(obs, out);
    }

    fn components_read(&self) -> Option<&[usize]> {
        self.env.feedback().feature_inputs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use iil_envs::{Key, Keys, Options, make};

    #[test]
    fn spaces_convert_and_unbounded_boxes_are_refused() {
        let cartpole = make("CartPole-v0", &Options::new()).unwrap();
        assert_eq!(
            action_space("CartPole-v0", &cartpole.spec().action_space).unwrap(),
            ActionSpace::Discrete { n: 2 }
        );
        let reacher = make("Reacher-v5", &Options::new()).unwrap();
        assert_eq!(
            action_space("Reacher-v5", &reacher.spec().action_space).unwrap(),
            ActionSpace::uniform_box(2, -1.0, 1.0)
        );
        let e = action_space("X-v0", &Space::uniform_box(1, 0.0, f32::INFINITY)).unwrap_err();
        assert!(e.to_string().contains("X-v0"), "{e}");
        assert!(
            action_space(
                "X-v0",
                &Space::Image {
                    height: 2,
                    width: 2
                }
            )
            .is_err()
        );
    }

    #[test]
    fn actions_round_trip() {
        for a in [
            iil_envs::Action::Discrete(3),
            iil_envs::Action::Continuous(vec![0.5, -1.0]),
        ] {
            assert_eq!(to_env_action(&to_core_action(&a)), a);
        }
        assert_eq!(action_values(&iil_core::Action::Discrete(1)), vec![1.0]);
    }

    #[test]
    fn key_mappings_become_core_labels() {
        let reacher = make("Reacher-v5", &Options::new()).unwrap();
        let env_correction = reacher
            .feedback()
            .action_correction(Keys::new(&[Key::Left]), 0.25)
            .unwrap();
        let core = action_correction(env_correction);
        let label = core
            .label(
                &iil_core::Action::Continuous(vec![0.1, 0.6]),
                0.15,
                &ActionSpace::uniform_box(2, -1.0, 1.0),
            )
            .unwrap();
        // LEFT moves the shoulder by +e and zeroes the elbow (the thesis' joint mapping).
        assert_eq!(label, iil_core::Action::Continuous(vec![0.1 + 0.15, 0.0]));
        assert_eq!(
            action_correction(iil_envs::ActionCorrection::Stop),
            ActionCorrection::Stop
        );
    }

    #[test]
    fn env_features_are_the_env_phi() {
        let env = make("CartPole-v0", &Options::new()).unwrap();
        let phi = EnvFeatures::new(env.as_ref());
        assert_eq!(phi.dim(), 1);
        let mut out = [0.0];
        phi.eval(&[0.0, 0.7, 0.0, 0.0], &mut out);
        assert_eq!(out, [0.7]);
        let mut v = Vec::new();
        observation_vector(
            &Observation::Image(iil_envs::Image {
                height: 1,
                width: 1,
                rgb: vec![0, 255, 51],
            }),
            &mut v,
        );
        assert_eq!(v, vec![0.0, 1.0, 0.2]);
    }
}
