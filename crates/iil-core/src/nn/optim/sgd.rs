//! Plain stochastic gradient descent.

use super::Optimizer;
use crate::nn::network::Network;

/// `θ ← θ − lr · g`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sgd {
    /// Learning rate.
    pub lr: f32,
}

impl Optimizer for Sgd {
    fn step(&mut self, net: &mut Network) {
        let lr = self.lr;
        net.visit_params_mut(|value, grad| {
            for (p, &g) in value.iter_mut().zip(grad) {
                *p -= lr * g;
            }
        });
    }
}
