//! [`Network`]: a sequence of layers with reusable forward and backward buffers.

use super::error::{NnError, invalid};
use super::init::Init;
use super::layer::{Layer, LayerSpec, ParamMut};
use rand_pcg::Pcg64;
use std::fmt;

/// A feed-forward network (MLP or CNN) on f32 batches.
///
/// Inputs and outputs are row-major `batch × len` slices; CNN inputs are channels-last (HWC)
/// images. [`forward`](Network::forward) and [`backward`](Network::backward) keep their
/// buffers between calls, so after the first call with the largest batch they do not allocate.
///
/// Equality compares the architecture and the parameters, not the scratch buffers.
#[derive(Clone)]
pub struct Network {
    layers: Vec<Layer>,
    batch: usize,
    /// `values[0]` is the last input, `values[i + 1]` the output of layer `i`.
    values: Vec<Vec<f32>>,
    /// `deltas[i]` is dL/d`values[i]` after a backward pass.
    deltas: Vec<Vec<f32>>,
}

impl Network {
    /// Builds a network from layer descriptions, checking that consecutive sizes agree.
    pub fn from_architecture(
        architecture: &[LayerSpec],
        init: Init,
        rng: &mut Pcg64,
    ) -> Result<Network, NnError> {
        if architecture.is_empty() {
            return Err(invalid("architecture", "[]", "needs at least one layer"));
        }
        for (i, pair) in architecture.windows(2).enumerate() {
            if pair[0].output_len() != pair[1].input_len() {
                return Err(invalid(
                    format!("layers[{}].input", i + 1),
                    pair[1].input_len(),
                    &format!("layer {i} outputs {} values", pair[0].output_len()),
                ));
            }
        }
        for (i, spec) in architecture.iter().enumerate() {
            spec.validate(&format!("layers[{i}]"))?;
        }
        let layers: Vec<Layer> = architecture
            .iter()
            .map(|s| Layer::new(s, init, rng))
            .collect();
        let n = layers.len() + 1;
        Ok(Network {
            layers,
            batch: 0,
            values: vec![Vec::new(); n],
            deltas: vec![Vec::new(); n],
        })
    }

    /// The layer descriptions (what the safetensors metadata stores).
    pub fn architecture(&self) -> Vec<LayerSpec> {
        self.layers.iter().map(Layer::spec).collect()
    }

    /// The layers, in order.
    pub(crate) fn layers(&self) -> &[Layer] {
        &self.layers
    }

    /// Values per input sample (CNN: `height · width · channels`, HWC).
    pub fn input_len(&self) -> usize {
        self.layers[0].spec().input_len()
    }

    /// Values per output sample.
    pub fn output_len(&self) -> usize {
        self.layers[self.layers.len() - 1].spec().output_len()
    }

    /// Batch forward pass: `input` is `batch × input_len`, the result `batch × output_len`.
    ///
    /// # Panics
    /// If `input.len() != batch · input_len()`.
    pub fn forward(&mut self, input: &[f32], batch: usize) -> &[f32] {
        assert_eq!(
            input.len(),
            batch * self.input_len(),
            "forward: input has {} values, expected batch {batch} × {}",
            input.len(),
            self.input_len()
        );
        self.forward_pass(input, batch, 0)
    }

    /// [`forward`](Network::forward) for a batch whose rows all begin with the same `shared`
    /// values (TIPS' candidates: one state, many actions): a first linear layer takes their
    /// products once. Same result, to the bit where the layer's product is a small one.
    pub(crate) fn forward_shared(&mut self, input: &[f32], batch: usize, shared: usize) -> &[f32] {
        assert_eq!(
            input.len(),
            batch * self.input_len(),
            "forward_shared: input size"
        );
        self.forward_pass(input, batch, shared)
    }

    fn forward_pass(&mut self, input: &[f32], batch: usize, shared: usize) -> &[f32] {
        self.batch = batch;
        self.values[0].clear();
        self.values[0].extend_from_slice(input);
        for (i, layer) in self.layers.iter_mut().enumerate() {
            let (done, rest) = self.values.split_at_mut(i + 1);
            let out = &mut rest[0];
            out.resize(batch * layer.spec().output_len(), 0.0);
            let took_shared = match layer {
                Layer::Linear(l) if i == 0 && shared > 0 => {
                    l.forward_shared(&done[i], out, batch, shared)
                }
                _ => false,
            };
            if !took_shared {
                layer.forward(&done[i], out, batch);
            }
        }
        &self.values[self.layers.len()]
    }

    /// After [`forward`](Network::forward): sets (overwrites) every parameter gradient for
    /// dL/d(output) = `grad_output` and returns dL/d(input), `batch × input_len`.
    ///
    /// # Panics
    /// If `grad_output.len()` differs from the last forward output's length.
    pub fn backward(&mut self, grad_output: &[f32]) -> &[f32] {
        self.backward_pass(grad_output, true);
        &self.deltas[0]
    }

    /// Like [`backward`](Network::backward) but skips the gradient with respect to the input,
    /// which training does not need (for a CNN it is the costliest part of the first layer).
    pub fn backward_params(&mut self, grad_output: &[f32]) {
        self.backward_pass(grad_output, false);
    }

    fn backward_pass(&mut self, grad_output: &[f32], input_gradient: bool) {
        let (output, delta) = self.output_and_grad();
        assert_eq!(
            grad_output.len(),
            output.len(),
            "backward: grad_output has {} values, the last forward output {}",
            grad_output.len(),
            output.len()
        );
        delta.copy_from_slice(grad_output);
        self.backpropagate(input_gradient);
    }

    /// The last forward output and the buffer for dL/d(output), sized like it; a loss writes
    /// its gradient there and then calls [`backpropagate`](Network::backpropagate).
    pub(crate) fn output_and_grad(&mut self) -> (&[f32], &mut [f32]) {
        let last = self.layers.len();
        let n = self.values[last].len();
        self.deltas[last].resize(n, 0.0);
        (&self.values[last], &mut self.deltas[last])
    }

    /// Backward pass from the gradient stored by [`output_and_grad`](Network::output_and_grad).
    /// Without `input_gradient` it stops at the first layer with parameters: the layers
    /// before it (CoordConv's channels) have nothing to learn, and the gradient with respect
    /// to that layer's input is the costliest part of a first convolution.
    pub(crate) fn backpropagate(&mut self, input_gradient: bool) {
        let first_trainable = if input_gradient {
            0
        } else {
            let trainable = self.layers.iter().position(|l| l.params().is_some());
            trainable.unwrap_or(0)
        };
        let layers = self.layers.iter_mut().enumerate().skip(first_trainable);
        for (i, layer) in layers.rev() {
            let (below, above) = self.deltas.split_at_mut(i + 1);
            let grad_input = if i > first_trainable || input_gradient {
                below[i].resize(self.batch * layer.spec().input_len(), 0.0);
                Some(&mut below[i][..])
            } else {
                None
            };
            let (input, output) = (&self.values[i], &self.values[i + 1]);
            layer.backward(input, output, &above[0], grad_input, self.batch);
        }
    }

    /// Number of trainable scalars.
    pub fn param_count(&self) -> usize {
        let tensors = self.layers.iter().filter_map(Layer::params).flatten();
        tensors.map(<[f32]>::len).sum()
    }

    /// Parameter tensors in file order: for each layer with parameters, weight then bias.
    pub fn params(&self) -> Vec<&[f32]> {
        self.layers
            .iter()
            .filter_map(Layer::params)
            .flatten()
            .collect()
    }

    /// Mutable parameter tensors, in the order of [`params`](Network::params).
    pub fn params_mut(&mut self) -> Vec<&mut [f32]> {
        self.layers
            .iter_mut()
            .filter_map(Layer::params_mut)
            .flatten()
            .collect()
    }

    /// Gradients from the last backward pass, in the order of [`params`](Network::params).
    pub fn grads(&self) -> Vec<&[f32]> {
        self.layers
            .iter()
            .filter_map(Layer::grads)
            .flatten()
            .collect()
    }

    /// Calls `f(parameters, gradient)` for every parameter tensor in the order of
    /// [`params`](Network::params), without allocating (what the optimisers use).
    pub fn visit_params_mut(&mut self, mut f: impl FnMut(&mut [f32], &[f32])) {
        for layer in &mut self.layers {
            for ParamMut { value, grad } in layer.params_with_grads().into_iter().flatten() {
                f(value, grad);
            }
        }
    }

    /// Moves every parameter towards `other`'s: `θ ← decay · θ + (1 − decay) · θ_other` (an
    /// exponential moving average of another network's weights, Polyak averaging). Both
    /// networks must have the same architecture.
    ///
    /// # Panics
    /// If the architectures differ.
    pub fn blend_towards(&mut self, other: &Network, decay: f32) {
        assert_eq!(
            self.layers.len(),
            other.layers.len(),
            "blend_towards: layers"
        );
        for (mine, theirs) in self.layers.iter_mut().zip(&other.layers) {
            let (Some(mine), Some(theirs)) = (mine.params_mut(), theirs.params()) else {
                continue;
            };
            for (a, b) in mine.into_iter().zip(theirs) {
                assert_eq!(a.len(), b.len(), "blend_towards: tensor sizes");
                for (a, &b) in a.iter_mut().zip(b) {
                    *a = decay * *a + (1.0 - decay) * b;
                }
            }
        }
    }

    /// Whether every parameter is finite (no NaN or infinity).
    pub fn is_finite(&self) -> bool {
        self.params()
            .iter()
            .all(|p| p.iter().all(|x| x.is_finite()))
    }

    /// Safetensors name and row-major shape of every parameter tensor, in the order of
    /// [`params`](Network::params): `"{layer}.weight"`, `"{layer}.bias"`, where `layer` is the
    /// index in [`architecture`](Network::architecture) (the `nn.Sequential` convention).
    pub fn tensor_layout(&self) -> Vec<(String, Vec<usize>)> {
        let mut layout = Vec::new();
        for (i, layer) in self.layers.iter().enumerate() {
            if let Some([w, b]) = layer.param_shapes() {
                layout.push((format!("{i}.weight"), w));
                layout.push((format!("{i}.bias"), b));
            }
        }
        layout
    }
}

impl PartialEq for Network {
    fn eq(&self, other: &Self) -> bool {
        self.architecture() == other.architecture() && self.params() == other.params()
    }
}

impl fmt::Debug for Network {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Network")
            .field("architecture", &self.architecture())
            .field("param_count", &self.param_count())
            .finish()
    }
}
