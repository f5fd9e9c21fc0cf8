//! Element-wise activation functions and their derivatives.

use super::simd::multiversion;
use serde::{Deserialize, Serialize};

/// The default negative slope of [`Activation::LeakyRelu`] (0.2, as in the TIPS code).
pub const DEFAULT_LEAKY_SLOPE: f32 = 0.2;

/// An element-wise nonlinearity, also usable as a layer of its own.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Activation {
    /// `x` for `x > 0`, `slope · x` otherwise.
    LeakyRelu(f32),
    /// Hyperbolic tangent.
    Tanh,
    /// No nonlinearity.
    Identity,
}

impl Activation {
    /// LeakyReLU with the default slope 0.2.
    pub fn leaky_relu() -> Self {
        Activation::LeakyRelu(DEFAULT_LEAKY_SLOPE)
    }

    /// `output[i] = f(input[i])`.
    pub(crate) fn forward(self, input: &[f32], output: &mut [f32]) {
        match self {
            Activation::LeakyRelu(slope) => leaky_relu(input, output, slope),
            Activation::Tanh => {
                for (y, &x) in output.iter_mut().zip(input) {
                    *y = x.tanh();
                }
            }
            Activation::Identity => output.copy_from_slice(input),
        }
    }

    /// `grad_input[i] = f'(input[i]) · grad_output[i]`; `output` is `f(input)` (tanh' uses it).
    pub(crate) fn backward(
        self,
        input: &[f32],
        output: &[f32],
        grad_output: &[f32],
        grad_input: &mut [f32],
    ) {
        match self {
            Activation::LeakyRelu(slope) => {
                leaky_relu_backward(input, grad_output, grad_input, slope)
            }
            Activation::Tanh => {
                for ((gi, &g), &y) in grad_input.iter_mut().zip(grad_output).zip(output) {
                    *gi = g * (1.0 - y * y);
                }
            }
            Activation::Identity => grad_input.copy_from_slice(grad_output),
        }
    }
}

multiversion! {
    /// `output[i] = LeakyReLU(input[i])` (the hidden layers of every network, so worth the
    /// wider vectors).
    fn leaky_relu(input: &[f32], output: &mut [f32], slope: f32) {
        for (y, &x) in output.iter_mut().zip(input) {
            *y = if x > 0.0 { x } else { slope * x };
        }
    }
}

multiversion! {
    /// `grad_input[i] = LeakyReLU'(input[i]) · grad_output[i]`.
    fn leaky_relu_backward(input: &[f32], grad_output: &[f32], grad_input: &mut [f32], slope: f32) {
        for ((gi, &g), &x) in grad_input.iter_mut().zip(grad_output).zip(input) {
            *gi = if x > 0.0 { g } else { slope * g };
        }
    }
}

impl Default for Activation {
    /// LeakyReLU(0.2).
    fn default() -> Self {
        Activation::leaky_relu()
    }
}
