//! Weight initialisation schemes.

use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

/// The default σ of [`Init::NearZero`], as in the TIPS code.
pub const DEFAULT_NEAR_ZERO_STD: f32 = 1e-4;

/// How a layer's weights are drawn; biases always start at zero.
///
/// `fan_in`/`fan_out` are `in`/`out` for a linear layer and `k²·in_channels`/`k²·out_channels`
/// for a convolution.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Init {
    /// Glorot (Xavier) uniform: `U(−a, a)`, `a = √(6 / (fan_in + fan_out))`.
    Glorot,
    /// He (Kaiming) normal: `N(0, 2 / fan_in)`.
    He,
    /// Truncated normal `N(0, std²)` restricted to ±2σ (resampled), which makes a fresh network
    /// output ≈ 0; the TIPS code uses σ = 1e-4.
    NearZero {
        /// Standard deviation before truncation.
        std: f32,
    },
}

impl Init {
    /// `NearZero` with the default σ = 1e-4.
    pub fn near_zero() -> Self {
        Init::NearZero {
            std: DEFAULT_NEAR_ZERO_STD,
        }
    }

    /// Fills `weights` for a layer with the given fans.
    pub(crate) fn fill(self, weights: &mut [f32], fan_in: usize, fan_out: usize, rng: &mut Pcg64) {
        match self {
            Init::Glorot => {
                let a = (6.0 / (fan_in + fan_out) as f32).sqrt();
                for w in weights {
                    *w = rng.random_range(-a..a);
                }
            }
            Init::He => {
                let std = (2.0 / fan_in as f32).sqrt();
                for w in weights {
                    let z: f32 = StandardNormal.sample(rng);
                    *w = std * z;
                }
            }
            Init::NearZero { std } => {
                for w in weights {
                    *w = std * truncated_standard_normal(rng);
                }
            }
        }
    }
}

impl Default for Init {
    /// Glorot.
    fn default() -> Self {
        Init::Glorot
    }
}

/// A standard normal sample restricted to [−2, 2] by rejection.
fn truncated_standard_normal(rng: &mut Pcg64) -> f32 {
    loop {
        let z: f32 = StandardNormal.sample(rng);
        if z.abs() <= 2.0 {
            return z;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn stats(init: Init, n: usize) -> (f32, f32, f32) {
        let mut w = vec![0.0; n];
        init.fill(&mut w, 100, 50, &mut Pcg64::seed_from_u64(1));
        let mean = w.iter().sum::<f32>() / n as f32;
        let var = w.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / n as f32;
        let max = w.iter().fold(0.0f32, |m, x| m.max(x.abs()));
        (mean, var.sqrt(), max)
    }

    #[test]
    fn glorot_is_uniform_within_its_limit() {
        let a = (6.0f32 / 150.0).sqrt();
        let (mean, std, max) = stats(Init::Glorot, 20000);
        assert!(mean.abs() < 0.01 * a);
        assert!((std - a / 3f32.sqrt()).abs() < 0.02 * a, "std {std}");
        assert!(max <= a);
    }

    #[test]
    fn he_has_variance_two_over_fan_in() {
        let (mean, std, _) = stats(Init::He, 20000);
        assert!(mean.abs() < 0.005);
        assert!((std - (0.02f32).sqrt()).abs() < 0.005, "std {std}");
    }

    #[test]
    fn near_zero_is_truncated_at_two_sigma() {
        let (mean, std, max) = stats(Init::near_zero(), 20000);
        assert!(mean.abs() < 5e-6);
        // The standard deviation of N(0,1) truncated to ±2 is 0.8796.
        assert!((std / 1e-4 - 0.8796).abs() < 0.02, "std {std}");
        assert!(max <= 2e-4);
    }
}
