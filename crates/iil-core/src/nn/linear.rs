//! Fully connected layer `y = x·Wᵀ + b`.

use super::gemm::{Mat, gemm};
use super::init::Init;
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

/// `sums[j] = Σ_i rows[i][j]` for a row-major matrix with `cols` columns.
pub(crate) fn sum_rows(rows: &[f32], cols: usize, sums: &mut [f32]) {
    sums.fill(0.0);
    for row in rows.chunks_exact(cols) {
        for (s, &g) in sums.iter_mut().zip(row) {
            *s += g;
        }
    }
}
