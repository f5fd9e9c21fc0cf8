//! [`Network::infer_shared`]: an inference-only forward pass for a large batch whose rows
//! share their first inputs (TIPS' candidates: one state, many actions), giving only the
//! outputs the caller reads.
//!
//! An MLP takes a panel of samples at a time through one fused pass per linear layer
//! ([`super::panel_gemm`]): the shared inputs join the first layer's bias once, every hidden
//! layer writes its activations straight into the panel the next layer reads, and the last
//! layer computes only the requested outputs. Each
//! value is summed in the order of the row blocks of [`Network::forward`]'s small GEMM (bias,
//! then the inputs in turn), so it has `forward`'s bits wherever that takes them: a batch of
//! at least 4 rows through layers with at least 8 outputs and at most 4096 weights (every FDM
//! of the thesis but CartPole's 4-output one); elsewhere the two agree to rounding.
//! Other networks (CNNs) run `forward`.

use super::activation::Activation;
use super::layer::Layer;
use super::linear::Linear;
use super::network::Network;
use super::panel_gemm::{FusedLinear, Isa, fused_layer, panels};
use super::simd::multiversion;

/// Scratch of [`Network::infer_shared`], kept between calls so that a pass does not allocate
/// once the buffers have grown to the largest batch.
#[derive(Clone, Debug, Default)]
pub struct InferenceBuffers {
    /// A panel's activations: a layer reads one and writes the other.
    panels: [Vec<f32>; 2],
    /// The first layer's bias with the shared inputs' products.
    base: Vec<f32>,
    /// The last layer's rows for the requested outputs.
    weight: Vec<f32>,
    bias: Vec<f32>,
    /// The result, row-major.
    out: Vec<f32>,
}

/// A linear layer and the activation after it (`Identity` if none).
type Stage<'a> = (&'a Linear, Activation);

/// The first stage of `layers` and the layers after it, or `None` if `layers` does not begin
/// with a linear layer.
fn split_stage(layers: &[Layer]) -> Option<(Stage<'_>, &[Layer])> {
    match layers {
        [
            Layer::Linear(l),
            Layer::Activation { activation, .. },
            rest @ ..,
        ] => Some(((l, *activation), rest)),
        [Layer::Linear(l), rest @ ..] => Some(((l, Activation::Identity), rest)),
        _ => None,
    }
}

/// Whether `layers` is a sequence of stages (an MLP).
fn is_mlp(mut layers: &[Layer]) -> bool {
    while !layers.is_empty() {
        match split_stage(layers) {
            Some((_, rest)) => layers = rest,
            None => return false,
        }
    }
    true
}

impl Network {
    /// The network's outputs `outputs` for `batch` rows whose inputs are `shared` followed by
    /// the row's own values in `rest` (row-major `batch × (input_len − shared.len())`); the
    /// result is row-major `batch × outputs.len()`. The same values as
    /// [`forward`](Network::forward) on the full rows (see the module documentation for the
    /// bits), without its buffers: no backward pass may follow.
    ///
    /// # Panics
    /// If `shared` is longer than the input, `rest` does not hold `batch` rows of the rest, or
    /// an output index is not below [`output_len`](Network::output_len).
    pub fn infer_shared<'b>(
        &mut self,
        shared: &[f32],
        rest: &[f32],
        batch: usize,
        outputs: &[usize],
        buffers: &'b mut InferenceBuffers,
    ) -> &'b [f32] {
        let (input, output) = (self.input_len(), self.output_len());
        assert!(shared.len() <= input, "infer_shared: shared inputs");
        assert_eq!(
            rest.len(),
            batch * (input - shared.len()),
            "infer_shared: rest has {} values, expected batch {batch} × {}",
            rest.len(),
            input - shared.len()
        );
        if let Some(&j) = outputs.iter().find(|&&j| j >= output) {
            panic!("infer_shared: output {j} of a network with {output}");
        }
        let query = Query {
            shared,
            rest,
            width: input - shared.len(),
            batch,
            outputs,
        };
        if is_mlp(self.layers()) {
            infer_mlp(self.layers(), query, Isa::detect(), buffers);
        } else {
            infer_by_forward(self, query, buffers);
        }
        &buffers.out
    }
}

/// The arguments of [`Network::infer_shared`].
#[derive(Clone, Copy)]
struct Query<'a> {
    shared: &'a [f32],
    rest: &'a [f32],
    /// Values per row in `rest`.
    width: usize,
    batch: usize,
    outputs: &'a [usize],
}

/// The stages of `layers` (an MLP, see [`is_mlp`]).
fn stages(mut layers: &[Layer]) -> impl Iterator<Item = Stage<'_>> {
    std::iter::from_fn(move || {
        let (stage, rest) = split_stage(layers)?;
        layers = rest;
        Some(stage)
    })
}

/// The fused passes of an MLP (checked by [`is_mlp`]) with the kernel copy `isa`, a panel at
/// a time.
fn infer_mlp(layers: &[Layer], q: Query<'_>, isa: Isa, buffers: &mut InferenceBuffers) {
    let InferenceBuffers {
        panels: [x, y],
        base,
        weight,
        bias,
        out,
    } = buffers;
    let count = stages(layers).count();
    let (Some((first, _)), Some((last, _))) = (stages(layers).next(), stages(layers).last()) else {
        return;
    };
    base.resize(first.output, 0.0);
    shared_base(&first.weight, &first.bias, first.input, q.shared, base);
    let last_bias = if count == 1 { &base[..] } else { &last.bias };
    gather_rows(&last.weight, last.input, last_bias, q.outputs, weight, bias);
    let k = q.outputs.len();
    out.resize(q.batch * k, 0.0);
    for panel in panels(q.batch, isa) {
        panel.scatter(q.rest, q.width, grown(x, panel.len(q.width)));
        for (s, (linear, activation)) in stages(layers).enumerate() {
            let mut layer = FusedLinear {
                weight: &linear.weight,
                stride: linear.input,
                first: 0,
                inputs: linear.input,
                bias: &linear.bias,
                activation,
            };
            if s == 0 {
                (layer.first, layer.inputs, layer.bias) = (q.shared.len(), q.width, &base[..]);
            }
            if s + 1 == count {
                (layer.weight, layer.bias) = (&weight[..], &bias[..]);
            }
            fused_layer(panel, layer, x, grown(y, panel.len(layer.bias.len())));
            std::mem::swap(x, y);
        }
        panel.gather(x, k, out);
    }
}

/// `v` grown to at least `len` values (never shrunk, so that the layers' buffers are not
/// refilled on every pass).
fn grown(v: &mut Vec<f32>, len: usize) -> &mut [f32] {
    if v.len() < len {
        v.resize(len, 0.0);
    }
    v
}

multiversion! {
    /// `base = bias + W[:, ..shared] · shared` for a weight with rows of `stride` values, each
    /// sum in the order of the small GEMM.
    fn shared_base(weight: &[f32], bias: &[f32], stride: usize, shared: &[f32], base: &mut [f32]) {
        for ((b, &bias), w_row) in base.iter_mut().zip(bias).zip(weight.chunks_exact(stride)) {
            *b = w_row
                .iter()
                .zip(shared)
                .fold(bias, |s, (&w, &x)| w.mul_add(x, s));
        }
    }
}

/// Copies the rows `outputs` of a weight with rows of `stride` values, and of its bias.
fn gather_rows(
    from_weight: &[f32],
    stride: usize,
    from_bias: &[f32],
    outputs: &[usize],
    weight: &mut Vec<f32>,
    bias: &mut Vec<f32>,
) {
    weight.clear();
    bias.clear();
    for &j in outputs {
        weight.extend_from_slice(&from_weight[j * stride..(j + 1) * stride]);
        bias.push(from_bias[j]);
    }
}

/// Any other network: the full rows through [`Network::forward`].
fn infer_by_forward(net: &mut Network, q: Query<'_>, buffers: &mut InferenceBuffers) {
    let (rows, width) = (&mut buffers.panels[0], q.width);
    rows.clear();
    for i in 0..q.batch {
        rows.extend_from_slice(q.shared);
        rows.extend_from_slice(&q.rest[i * width..(i + 1) * width]);
    }
    let n = net.output_len();
    let y = net.forward(rows, q.batch);
    buffers.out.clear();
    for row in y.chunks_exact(n) {
        buffers.out.extend(q.outputs.iter().map(|&j| row[j]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::{CnnConfig, ConvSpec, Init, MlpConfig};
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64;

    fn mlp(input: usize, hidden: &[usize], output: usize, out_act: Activation) -> Network {
        let config = MlpConfig {
            input,
            hidden: hidden.to_vec(),
            output,
            activation: Activation::LeakyRelu(0.2),
            output_activation: out_act,
            init: Init::Glorot,
        };
        let mut net = Network::mlp(&config, &mut Pcg64::seed_from_u64(input as u64));
        // Non-zero biases, so that a missed bias shows.
        let mut rng = Pcg64::seed_from_u64(9);
        for p in net.params_mut() {
            p.iter_mut().for_each(|x| *x += rng.random_range(-0.1..0.1));
        }
        net
    }

    /// `forward` on the full rows, restricted to `outputs`.
    fn by_forward(
        net: &mut Network,
        shared: &[f32],
        rest: &[f32],
        batch: usize,
        outputs: &[usize],
    ) -> Vec<f32> {
        let w = rest.len() / batch;
        let rows: Vec<f32> = (0..batch)
            .flat_map(|i| shared.iter().chain(&rest[i * w..(i + 1) * w]).copied())
            .collect();
        let n = net.output_len();
        let y = net.forward(&rows, batch).to_vec();
        y.chunks_exact(n)
            .flat_map(|row| outputs.iter().map(|&j| row[j]).collect::<Vec<_>>())
            .collect()
    }

    /// Equal bits where `forward` sums in row blocks (a batch of ≥ 4 rows, layers of ≥ 8
    /// outputs), else equal to rounding.
    fn assert_agree(got: &[f32], want: &[f32], exact: bool, case: &str) {
        assert_eq!(got.len(), want.len(), "{case}");
        for (g, w) in got.iter().zip(want) {
            let ok = if exact {
                g.to_bits() == w.to_bits()
            } else {
                (g - w).abs() <= 1e-5 * (1.0 + w.abs())
            };
            assert!(ok, "{case}: {g} vs {w}");
        }
    }

    /// (input, hidden widths, output, shared inputs, output activation, outputs asked).
    type Case<'a> = (usize, &'a [usize], usize, usize, Activation, &'a [usize]);

    #[test]
    fn mlps_agree_with_forward_in_every_kernel_copy() {
        let mut rng = Pcg64::seed_from_u64(1);
        let all: Vec<usize> = (0..8).collect();
        let cases: [Case<'_>; 6] = [
            (10, &[64, 64], 8, 8, Activation::Identity, &[3, 5]),
            (10, &[64, 64], 8, 0, Activation::Identity, &all),
            (4, &[32, 32], 10, 2, Activation::Tanh, &[9, 0, 9]),
            (6, &[16, 16], 4, 2, Activation::Tanh, &[3, 0, 3]),
            (3, &[], 5, 3, Activation::LeakyRelu(0.2), &[4]),
            (5, &[7], 9, 1, Activation::Identity, &[]),
        ];
        for (input, hidden, output, shared_len, out_act, outputs) in cases {
            let mut net = mlp(input, hidden, output, out_act);
            for batch in [1, 2, 47, 500] {
                let shared: Vec<f32> = (0..shared_len)
                    .map(|_| rng.random_range(-2.0..2.0))
                    .collect();
                let rest: Vec<f32> = (0..batch * (input - shared_len))
                    .map(|_| rng.random_range(-2.0..2.0))
                    .collect();
                let want = by_forward(&mut net, &shared, &rest, batch, outputs);
                let exact = batch >= 4 && hidden.iter().chain([&output]).all(|&w| w >= 8);
                let q = Query {
                    shared: &shared,
                    rest: &rest,
                    width: input - shared_len,
                    batch,
                    outputs,
                };
                let case = format!("{input}-{hidden:?}-{output}, batch {batch}");
                for isa in Isa::available() {
                    let mut buffers = InferenceBuffers::default();
                    infer_mlp(net.layers(), q, isa, &mut buffers);
                    assert_agree(&buffers.out, &want, exact, &format!("{isa:?} {case}"));
                }
                let mut buffers = InferenceBuffers::default();
                let got = net.infer_shared(&shared, &rest, batch, outputs, &mut buffers);
                assert_agree(got, &want, exact, &case);
            }
        }
    }

    #[test]
    fn other_networks_take_forward() {
        let config = CnnConfig {
            height: 4,
            width: 4,
            channels: 1,
            convs: vec![ConvSpec {
                out_channels: 2,
                kernel: 3,
                stride: 1,
                padding: 1,
            }],
            coord_channels: false,
            keypoints: false,
            hidden: vec![5],
            output: 3,
            activation: Activation::LeakyRelu(0.2),
            output_activation: Activation::Tanh,
            init: Init::Glorot,
        };
        let mut net = Network::cnn(&config, &mut Pcg64::seed_from_u64(2));
        assert!(!is_mlp(net.layers()));
        let shared: Vec<f32> = (0..6).map(|i| (i as f32).sin()).collect();
        let rest: Vec<f32> = (0..3 * 10).map(|i| (i as f32 * 0.3).cos()).collect();
        let want = by_forward(&mut net, &shared, &rest, 3, &[2, 0]);
        let mut buffers = InferenceBuffers::default();
        assert_eq!(
            net.infer_shared(&shared, &rest, 3, &[2, 0], &mut buffers),
            &want[..]
        );
    }
}
