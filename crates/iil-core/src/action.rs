//! Actions and the small action-space description the algorithms work with (no env types).

use rand::RngExt;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use crate::CoreError;

/// An action space: `n` discrete actions or a box of continuous ones.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ActionSpace {
    /// `{0, 1, ..., n - 1}`.
    Discrete {
        /// Number of actions.
        n: usize,
    },
    /// A vector with per-component finite bounds.
    Box {
        /// Lower bounds.
        low: Vec<f32>,
        /// Upper bounds.
        high: Vec<f32>,
    },
}

/// An action: an index into a discrete space or a vector in a box.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Action {
    /// An index into a discrete space.
    Discrete(usize),
    /// A vector in a box.
    Continuous(Vec<f32>),
}

impl ActionSpace {
    /// A box `[low, high]` in each of `dim` components.
    pub fn uniform_box(dim: usize, low: f32, high: f32) -> Self {
        ActionSpace::Box {
            low: vec![low; dim],
            high: vec![high; dim],
        }
    }

    /// Number of policy outputs: `n` for a discrete space (one per action), the box dimension.
    pub fn policy_outputs(&self) -> usize {
        match self {
            ActionSpace::Discrete { n } => *n,
            ActionSpace::Box { low, .. } => low.len(),
        }
    }

    /// Checks the space itself: `n ≥ 1`, a non-empty box with finite `low < high`.
    pub fn validate(&self, field: &str) -> Result<(), CoreError> {
        match self {
            ActionSpace::Discrete { n: 0 } => Err(CoreError::config(field, "n must be ≥ 1")),
            ActionSpace::Discrete { .. } => Ok(()),
            ActionSpace::Box { low, high } => {
                if low.is_empty() || low.len() != high.len() {
                    return Err(CoreError::config(
                        field,
                        format!(
                            "low ({}) and high ({}) must be non-empty and of equal length",
                            low.len(),
                            high.len()
                        ),
                    ));
                }
                match low
                    .iter()
                    .zip(high)
                    .position(|(l, h)| !(l.is_finite() && h.is_finite() && l < h))
                {
                    Some(i) => Err(CoreError::config(
                        field,
                        format!(
                            "component {i}: need finite low < high, got [{}, {}]",
                            low[i], high[i]
                        ),
                    )),
                    None => Ok(()),
                }
            }
        }
    }

    /// The bounds of a box, or an error naming `what` for a discrete space.
    pub fn bounds(&self, what: &str) -> Result<(&[f32], &[f32]), CoreError> {
        match self {
            ActionSpace::Box { low, high } => Ok((low, high)),
            ActionSpace::Discrete { n } => Err(CoreError::shape(
                what,
                "a box action space",
                format!("Discrete({n})"),
            )),
        }
    }

    /// Checks that `action` belongs to this space.
    pub fn check(&self, what: &str, action: &Action) -> Result<(), CoreError> {
        match (self, action) {
            (ActionSpace::Discrete { n }, Action::Discrete(i)) if i < n => Ok(()),
            (ActionSpace::Box { low, .. }, Action::Continuous(a))
                if a.len() == low.len() && a.iter().all(|x| x.is_finite()) =>
            {
                Ok(())
            }
            _ => Err(CoreError::shape(
                what,
                format!("an action of {self:?}"),
                format!("{action:?}"),
            )),
        }
    }

    /// A uniformly random action (the random policy of TIPS' pre-training).
    pub fn sample(&self, rng: &mut Pcg64) -> Action {
        match self {
            ActionSpace::Discrete { n } => Action::Discrete(rng.random_range(0..*n)),
            ActionSpace::Box { low, high } => Action::Continuous(
                low.iter()
                    .zip(high)
                    .map(|(&l, &h)| rng.random_range(l..=h))
                    .collect(),
            ),
        }
    }
}

impl Action {
    /// Writes the action as a network vector of `space.policy_outputs()` values: one-hot for a
    /// discrete action, the values themselves for a continuous one.
    pub fn write_vector(&self, out: &mut [f32]) {
        match self {
            Action::Discrete(i) => {
                out.fill(0.0);
                out[*i] = 1.0;
            }
            Action::Continuous(a) => out.copy_from_slice(a),
        }
    }
}

/// Clips `x` to `[low, high]` component-wise.
pub fn clip(x: &mut [f32], low: &[f32], high: &[f32]) {
    for ((v, &l), &h) in x.iter_mut().zip(low).zip(high) {
        *v = v.clamp(l, h);
    }
}
