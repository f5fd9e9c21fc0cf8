//! Optimisers and the supervised training step.

mod adam;
mod sgd;

pub use adam::Adam;
pub use sgd::Sgd;

use super::loss::mse;
use super::network::Network;

/// Updates a network's parameters from the gradients of its last backward pass.
pub trait Optimizer {
    /// One update of every parameter.
    fn step(&mut self, net: &mut Network);
}

/// One supervised step on a batch: forward, MSE against `targets`, backward, optimiser step.
/// Returns the loss before the step. Allocation-free after the first call with this batch size.
///
/// # Panics
/// If `inputs` is not `batch × input_len` or `targets` not `batch × output_len`.
pub fn fit_batch(
    net: &mut Network,
    opt: &mut (impl Optimizer + ?Sized),
    inputs: &[f32],
    targets: &[f32],
    batch: usize,
) -> f32 {
    net.forward(inputs, batch);
    let (output, grad) = net.output_and_grad();
    let loss = mse(output, targets, grad);
    net.backpropagate(false);
    opt.step(net);
    loss
}
