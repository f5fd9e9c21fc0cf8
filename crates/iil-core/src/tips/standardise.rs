//! The standardisation of [`super::ForwardDynamics`]' inputs and target: per-component mean
//! and deviation of the pre-training data, and the affine maps built from them.

/// Per-component affine standardisation of the inputs and the target.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Normalisation {
    pub in_mean: Vec<f32>,
    pub in_std: Vec<f32>,
    pub out_mean: Vec<f32>,
    pub out_std: Vec<f32>,
}

/// Sets the `ignored` components of `x` to 0.
pub(super) fn zero(ignored: &[usize], x: &mut [f32]) {
    for &i in ignored {
        x[i] = 0.0;
    }
}

/// `x[i] = (x[i] − mean[i]) / std[i]`.
pub(super) fn normalise(x: &mut [f32], mean: &[f32], std: &[f32]) {
    for ((v, m), s) in x.iter_mut().zip(mean).zip(std) {
        *v = (*v - m) / s;
    }
}

/// Running mean and deviation per component (in f64).
pub(super) struct Stats {
    n: usize,
    sum: Vec<f64>,
    sum_sq: Vec<f64>,
}

impl Stats {
    pub fn new(dim: usize) -> Self {
        Stats {
            n: 0,
            sum: vec![0.0; dim],
            sum_sq: vec![0.0; dim],
        }
    }

    pub fn add(&mut self, x: &[f32]) {
        self.n += 1;
        for ((s, q), &v) in self.sum.iter_mut().zip(&mut self.sum_sq).zip(x) {
            *s += v as f64;
            *q += (v as f64) * (v as f64);
        }
    }

    /// (mean, std) with std < 1e-6 replaced by 1.
    pub fn finish(&self) -> (Vec<f32>, Vec<f32>) {
        let n = self.n.max(1) as f64;
        let mean: Vec<f64> = self.sum.iter().map(|s| s / n).collect();
        let std = self
            .sum_sq
            .iter()
            .zip(&mean)
            .map(|(q, m)| {
                let sd = (q / n - m * m).max(0.0).sqrt();
                if sd < 1e-6 { 1.0 } else { sd as f32 }
            })
            .collect();
        (mean.into_iter().map(|m| m as f32).collect(), std)
    }
}
