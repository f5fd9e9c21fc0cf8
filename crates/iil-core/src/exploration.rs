//! Training-time action sampling (thesis 5.4.4): the executed action is drawn from
//! N(π(s), σ²) and clipped to the box; evaluation always uses the mean.

use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use crate::{Action, ActionSpace, CoreError, action::clip};

/// How training episodes pick the executed action from π(s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Exploration {
    /// Execute π(s) (the standard deterministic policy).
    Mean,
    /// Execute clip(π(s) + σ·z), z ~ N(0, I) (continuous spaces only; thesis σ = 0.2).
    Gaussian {
        /// σ, in action units.
        sigma: f32,
    },
}

impl Exploration {
    /// Checks σ ≥ 0 and that Gaussian sampling is only asked of a box.
    pub fn validate(&self, field: &str, space: &ActionSpace) -> Result<(), CoreError> {
        match (self, space) {
            (Exploration::Gaussian { sigma }, _) if !(*sigma >= 0.0 && sigma.is_finite()) => {
                Err(CoreError::config(
                    format!("{field}.sigma"),
                    format!("must be finite and ≥ 0, got {sigma}"),
                ))
            }
            (Exploration::Gaussian { .. }, ActionSpace::Discrete { .. }) => Err(CoreError::config(
                field,
                "Gaussian sampling needs a continuous action space",
            )),
            _ => Ok(()),
        }
    }

    /// The executed action for the mean action `mean`.
    pub fn apply(&self, mean: Action, space: &ActionSpace, rng: &mut Pcg64) -> Action {
        match (self, mean, space) {
            (
                Exploration::Gaussian { sigma },
                Action::Continuous(mut a),
                ActionSpace::Box { low, high },
            ) => {
                for x in a.iter_mut() {
                    let z: f32 = StandardNormal.sample(rng);
                    *x += sigma * z;
                }
                clip(&mut a, low, high);
                Action::Continuous(a)
            }
            (_, mean, _) => mean,
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    #[test]
    fn gaussian_has_the_asked_spread_and_stays_in_the_box() {
        let space = ActionSpace::uniform_box(1, -1.0, 1.0);
        let noise = Exploration::Gaussian { sigma: 0.2 };
        let mut rng = Pcg64::seed_from_u64(5);
        let xs: Vec<f32> = (0..20_000)
            .map(
                |_| match noise.apply(Action::Continuous(vec![0.0]), &space, &mut rng) {
                    Action::Continuous(a) => a[0],
                    Action::Discrete(_) => unreachable!("a box action stays continuous"),
                },
            )
            .collect();
        let mean = xs.iter().sum::<f32>() / xs.len() as f32;
        let std = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / xs.len() as f32).sqrt();
        assert!(
            mean.abs() < 0.01 && (std - 0.2).abs() < 0.01,
            "mean {mean} std {std}"
        );
        let near_edge = noise.apply(Action::Continuous(vec![0.99]), &space, &mut rng);
        assert!(matches!(near_edge, Action::Continuous(a) if a[0] <= 1.0));
    }

    #[test]
    fn validation_names_sigma() {
        let space = ActionSpace::uniform_box(1, -1.0, 1.0);
        let err = Exploration::Gaussian { sigma: -0.1 }
            .validate("exploration", &space)
            .unwrap_err();
        assert!(err.to_string().contains("exploration.sigma"), "{err}");
        assert!(
            Exploration::Gaussian { sigma: 0.2 }
                .validate("x", &ActionSpace::Discrete { n: 2 })
                .is_err()
        );
    }
}
