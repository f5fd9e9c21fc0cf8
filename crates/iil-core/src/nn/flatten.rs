//! Flatten: an HWC image becomes a vector of `height · width · channels` values.
//!
//! Images are stored channels-last, so flattening keeps the memory order (the Keras order the
//! original TensorFlow D-COACH code flattens in); the layer only changes the shape the network
//! reports, and copies the values through.

/// `output = input`, reshaped; both are `batch × len`.
pub(crate) fn forward(input: &[f32], output: &mut [f32]) {
    output.copy_from_slice(input);
}

/// The gradient passes through unchanged.
pub(crate) fn backward(grad_output: &[f32], grad_input: &mut [f32]) {
    grad_input.copy_from_slice(grad_output);
}
