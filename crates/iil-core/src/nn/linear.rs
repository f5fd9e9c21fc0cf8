//! Fully connected layer `y = x·Wᵀ + b`.

use super::gemm::{Mat, gemm};
use super::init::Init;
use super::simd::multiversion;
use rand_pcg::Pcg64;

/// A fully connected layer. `weight` is row-major `[output, input]` (PyTorch's layout),
/// `bias` is `[output]`.
#[derive(Clone, Debug)]
pub(crate) struct Linear {
    pub input: usize,
    pub output: usize,
    pub weight: Vec<f32>,
    pub bias: Vec<f32>,
    pub grad_weight: Vec<f32>,
    pub grad_bias: Vec<f32>,
}

impl Linear {
    /// A layer with weights drawn by `init` and zero biases.
    pub fn new(input: usize, output: usize, init: Init, rng: &mut Pcg64) -> Self {
        let mut weight = vec![0.0; output * input];
        init.fill(&mut weight, input, output, rng);
        Linear {
            input,
            output,
            weight,
            bias: vec![0.0; output],
            grad_weight: vec![0.0; output * input],
            grad_bias: vec![0.0; output],
        }
    }

    /// `output (batch × out) = input (batch × in) · Wᵀ + b`.
    pub fn forward(&self, input: &[f32], output: &mut [f32], batch: usize) {
        for row in output.chunks_exact_mut(self.output) {
            row.copy_from_slice(&self.bias);
        }
        gemm(
            output,
            Mat::new(input, batch, self.input),
            Mat::t(&self.weight, self.output, self.input),
            1.0,
        );
    }

    /// [`Self::forward`] for a batch whose rows all begin with the same `shared` values: their
    /// products join the bias once, and each row adds only the rest. The sums run in the order
    /// of the small GEMM (bias, then inputs in turn), so the bits are those of `forward`
    /// wherever that takes the small GEMM. Returns `false` (and writes nothing) when the
    /// per-row weights do not fit its stack buffer.
    pub fn forward_shared(
        &self,
        input: &[f32],
        output: &mut [f32],
        batch: usize,
        shared: usize,
    ) -> bool {
        let rest = self.input - shared.min(self.input);
        if rest * self.output > SHARED_REST || self.output > SHARED_REST || batch == 0 {
            return false;
        }
        shared_rows(&self.weight, &self.bias, input, output, self.input, rest);
        true
    }

    /// Sets the parameter gradients and, if asked, `grad_input = grad_output · W`.
    pub fn backward(
        &mut self,
        input: &[f32],
        grad_output: &[f32],
        grad_input: Option<&mut [f32]>,
        batch: usize,
    ) {
        gemm(
            &mut self.grad_weight,
            Mat::t(grad_output, batch, self.output),
            Mat::new(input, batch, self.input),
            0.0,
        );
        sum_rows(grad_output, self.output, &mut self.grad_bias);
        if let Some(grad_input) = grad_input {
            gemm(
                grad_input,
                Mat::new(grad_output, batch, self.output),
                Mat::new(&self.weight, self.output, self.input),
                0.0,
            );
        }
    }
}

multiversion! {
    /// The body of [`Linear::forward_shared`] for a layer with `n` inputs, the last `rest` of
    /// them per row.
    fn shared_rows(
        weight: &[f32],
        bias: &[f32],
        input: &[f32],
        output: &mut [f32],
        n: usize,
        rest: usize,
    ) {
        let out = bias.len();
        let mut w_rest = [0.0f32; SHARED_REST];
        let mut base = [0.0f32; SHARED_REST];
        let base = &mut base[..out];
        for ((b, &bias), w_row) in base.iter_mut().zip(bias).zip(weight.chunks_exact(n)).take(out) {
            *b = bias;
            for (&w, &x) in w_row[..n - rest].iter().zip(&input[..n - rest]) {
                *b = w.mul_add(x, *b);
            }
        }
        for (j, w_row) in weight.chunks_exact(n).enumerate() {
            for (p, &w) in w_row[n - rest..].iter().enumerate() {
                w_rest[p * out + j] = w;
            }
        }
        let w_rest = &w_rest[..rest * out];
        for (row, x) in output.chunks_exact_mut(out).zip(input.chunks_exact(n)) {
            row.copy_from_slice(base);
            for (w_p, &x) in w_rest.chunks_exact(out).zip(&x[n - rest..]) {
                for (y, &w) in row.iter_mut().zip(w_p) {
                    *y = w.mul_add(x, *y);
                }
            }
        }
    }
}

/// Largest per-row weight block (and output width) of [`Linear::forward_shared`], in values.
const SHARED_REST: usize = 1024;

multiversion! {
    /// `sums[j] = Σ_i rows[i][j]` for a row-major matrix with `cols` columns.
    fn sum_rows(rows: &[f32], cols: usize, sums: &mut [f32]) {
        sums.fill(0.0);
        for row in rows.chunks_exact(cols) {
            for (s, &g) in sums.iter_mut().zip(row) {
                *s += g;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Rows sharing their first 8 of 10 inputs: the shared pass gives forward's bits.
    #[test]
    fn shared_prefix_gives_the_bits_of_forward() {
        let mut rng = Pcg64::seed_from_u64(3);
        let mut layer = Linear::new(10, 64, Init::Glorot, &mut rng);
        layer
            .bias
            .iter_mut()
            .enumerate()
            .for_each(|(j, b)| *b = (j as f32).sin());
        let (batch, state): (usize, Vec<f32>) = (13, (0..8).map(|i| (i as f32).cos()).collect());
        let input: Vec<f32> = (0..batch)
            .flat_map(|r| {
                let action = [(r as f32 * 0.3).sin(), (r as f32 * 0.7).cos()];
                state.iter().copied().chain(action)
            })
            .collect();
        let (mut want, mut got) = (vec![0.0; batch * 64], vec![0.0; batch * 64]);
        layer.forward(&input, &mut want, batch);
        assert!(layer.forward_shared(&input, &mut got, batch, 8));
        assert!(
            got.iter()
                .zip(&want)
                .all(|(x, y)| x.to_bits() == y.to_bits())
        );
    }
}
