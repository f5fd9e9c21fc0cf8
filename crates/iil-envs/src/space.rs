//! Observation and action spaces, and the values that live in them.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::EnvError;

/// A space of actions or observations, as Gymnasium's `Discrete` and `Box`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Space {
    /// `{0, 1, ..., n - 1}`.
    Discrete { n: usize },
    /// A vector of f32 with per-component bounds (infinite bounds allowed).
    Box { low: Vec<f32>, high: Vec<f32> },
    /// An RGB image: Gymnasium's `Box(0, 255, (height, width, 3), uint8)`.
    Image { height: usize, width: usize },
}

impl Space {
    /// A box with the same bounds `[low, high]` in each of `dim` components.
    pub fn uniform_box(dim: usize, low: f32, high: f32) -> Self {
        Space::Box {
            low: vec![low; dim],
            high: vec![high; dim],
        }
    }

    /// Number of scalar components of a value of this space (1 for `Discrete`).
    pub fn flat_dim(&self) -> usize {
        match self {
            Space::Discrete { .. } => 1,
            Space::Box { low, .. } => low.len(),
            Space::Image { height, width } => height * width * 3,
        }
    }

    /// Checks that `action` belongs to this space; the error names `env`, the space and the value.
    pub fn check_action(&self, env: &str, action: &Action) -> Result<(), EnvError> {
        let bad = |reason: &str| EnvError::BadAction {
            env: env.to_string(),
            space: self.to_string(),
            value: action.to_string(),
            reason: reason.to_string(),
        };
        match (self, action) {
            (Space::Discrete { n }, Action::Discrete(i)) if i >= n => {
                Err(bad("index out of range"))
            }
            (Space::Discrete { .. }, Action::Discrete(_)) => Ok(()),
            (Space::Box { low, .. }, Action::Continuous(a)) if a.len() != low.len() => {
                Err(bad("wrong length"))
            }
            (Space::Box { .. }, Action::Continuous(a)) if a.iter().any(|x| !x.is_finite()) => {
                Err(bad("not finite"))
            }
            (Space::Box { .. }, Action::Continuous(_)) => Ok(()),
            (Space::Discrete { .. }, Action::Continuous(_)) => {
                Err(bad("expected a discrete action"))
            }
            (Space::Box { .. }, Action::Discrete(_)) => Err(bad("expected a continuous action")),
            (Space::Image { .. }, _) => Err(bad("images are not actions")),
        }
    }

    /// Checks `action` as [`Space::check_action`] does and returns its values: for the envs
    /// whose action space is a `Box`.
    pub fn check_continuous<'a>(
        &self,
        env: &str,
        action: &'a Action,
    ) -> Result<&'a [f32], EnvError> {
        self.check_action(env, action)?;
        match action {
            Action::Continuous(a) => Ok(a),
            Action::Discrete(_) => Err(EnvError::BadAction {
                env: env.to_string(),
                space: self.to_string(),
                value: action.to_string(),
                reason: "expected a continuous action".to_string(),
            }),
        }
    }
}

impl fmt::Display for Space {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Space::Discrete { n } => write!(f, "Discrete({n})"),
            Space::Box { low, high } => {
                write!(f, "Box(low={low:?}, high={high:?}, shape=({},))", low.len())
            }
            Space::Image { height, width } => {
                write!(f, "Box(0, 255, ({height}, {width}, 3), uint8)")
            }
        }
    }
}

/// An action: an index into a `Discrete` space or a vector in a `Box`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Action {
    Discrete(usize),
    Continuous(Vec<f32>),
}

impl fmt::Display for Action {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Action::Discrete(i) => write!(f, "{i}"),
            Action::Continuous(a) => write!(f, "{a:?}"),
        }
    }
}

/// An RGB image, row-major, `height × width × 3` bytes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    pub height: usize,
    pub width: usize,
    pub rgb: Vec<u8>,
}

/// An observation: a vector of f32 or an image.
#[derive(Clone, Debug, PartialEq)]
pub enum Observation {
    Vector(Vec<f32>),
    Image(Image),
}

impl Observation {
    /// The vector, or `None` for an image observation.
    pub fn as_vector(&self) -> Option<&[f32]> {
        match self {
            Observation::Vector(v) => Some(v),
            Observation::Image(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_continuous_returns_the_values_or_the_error() {
        let space = Space::uniform_box(2, -1.0, 1.0);
        let action = Action::Continuous(vec![0.5, -0.25]);
        assert_eq!(
            space.check_continuous("E-v0", &action).unwrap(),
            &[0.5, -0.25]
        );
        let e = space
            .check_continuous("E-v0", &Action::Discrete(1))
            .unwrap_err()
            .to_string();
        assert!(e.contains("E-v0") && e.contains("continuous"), "{e}");
        let e = Space::Discrete { n: 2 }
            .check_continuous("D-v0", &Action::Discrete(1))
            .unwrap_err()
            .to_string();
        assert!(e.contains("D-v0") && e.contains("Discrete(2)"), "{e}");
    }
}
