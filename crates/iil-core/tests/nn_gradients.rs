//! Finite-difference checks of every layer's parameter and input gradients.
//!
//! The loss is `L = Σ r ⊙ output` for a fixed random `r`, so dL/d(output) = `r`. Central
//! differences with step 1e-3 on f32 parameters, summed in f64; inputs of LeakyReLU are kept
//! away from its kink.

use iil_core::nn::{Activation, ImageShape, Init, LayerSpec, Network};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

const STEP: f32 = 1e-3;

fn loss(net: &mut Network, input: &[f32], batch: usize, r: &[f32]) -> f64 {
    let out = net.forward(input, batch);
    out.iter().zip(r).map(|(&o, &w)| o as f64 * w as f64).sum()
}

fn central_difference(
    net: &mut Network,
    input: &[f32],
    batch: usize,
    r: &[f32],
    mut nudge: impl FnMut(&mut Network, &mut Vec<f32>, f32),
) -> f64 {
    let (mut plus_net, mut minus_net) = (net.clone(), net.clone());
    let (mut plus_in, mut minus_in) = (input.to_vec(), input.to_vec());
    nudge(&mut plus_net, &mut plus_in, STEP);
    nudge(&mut minus_net, &mut minus_in, -STEP);
    (loss(&mut plus_net, &plus_in, batch, r) - loss(&mut minus_net, &minus_in, batch, r))
        / (2.0 * STEP as f64)
}

fn assert_close(what: &str, analytic: f32, numeric: f64) {
    let tolerance = 2e-3 + 1e-2 * numeric.abs();
    assert!(
        (analytic as f64 - numeric).abs() <= tolerance,
        "{what}: backward gives {analytic}, finite difference {numeric}"
    );
}

/// Checks every parameter and every input entry of a network built from `architecture`.
fn check(architecture: &[LayerSpec], batch: usize, input_range: (f32, f32), seed: u64) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut net = Network::from_architecture(architecture, Init::Glorot, &mut rng).unwrap();
    // Non-zero biases, so that they matter in the forward pass too.
    for p in net.params_mut() {
        for x in p.iter_mut() {
            *x += rng.random_range(-0.3..0.3);
        }
    }
    let input: Vec<f32> = (0..batch * net.input_len())
        .map(|_| {
            let x = rng.random_range(input_range.0..input_range.1);
            if rng.random::<bool>() { x } else { -x }
        })
        .collect();
    let r: Vec<f32> = (0..batch * net.output_len())
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    net.forward(&input, batch);
    let grad_input = net.backward(&r).to_vec();
    let grads: Vec<Vec<f32>> = net.grads().iter().map(|g| g.to_vec()).collect();
    assert!(!grads.is_empty() || architecture.iter().all(|s| !has_params(s)));

    for (k, g) in grads.iter().enumerate() {
        for (j, &analytic) in g.iter().enumerate() {
            let numeric = central_difference(&mut net, &input, batch, &r, |n, _, d| {
                n.params_mut()[k][j] += d;
            });
            assert_close(&format!("param tensor {k}[{j}]"), analytic, numeric);
        }
    }
    for (j, &analytic) in grad_input.iter().enumerate() {
        let numeric = central_difference(&mut net, &input, batch, &r, |_, x, d| x[j] += d);
        assert_close(&format!("input[{j}]"), analytic, numeric);
    }
}

fn has_params(spec: &LayerSpec) -> bool {
    matches!(spec, LayerSpec::Linear { .. } | LayerSpec::Conv2d { .. })
}

fn image(height: usize, width: usize, channels: usize) -> ImageShape {
    ImageShape {
        height,
        width,
        channels,
    }
}

#[test]
fn linear() {
    check(
        &[LayerSpec::Linear {
            input: 5,
            output: 3,
        }],
        4,
        (0.1, 1.0),
        1,
    );
}

#[test]
fn leaky_relu_with_its_slope() {
    for slope in [0.2, 0.01, 0.7] {
        let act = LayerSpec::Activation {
            activation: Activation::LeakyRelu(slope),
            len: 6,
        };
        check(&[act], 3, (0.05, 1.5), 2);
    }
}

#[test]
fn tanh() {
    let act = LayerSpec::Activation {
        activation: Activation::Tanh,
        len: 6,
    };
    check(&[act], 3, (0.0, 2.0), 3);
}

#[test]
fn identity() {
    let act = LayerSpec::Activation {
        activation: Activation::Identity,
        len: 4,
    };
    check(&[act], 2, (0.0, 2.0), 4);
}

#[test]
fn flatten() {
    check(
        &[LayerSpec::Flatten {
            input: image(3, 2, 2),
        }],
        2,
        (0.0, 1.0),
        5,
    );
}

#[test]
fn conv2d_stride_one_no_padding() {
    let conv = LayerSpec::Conv2d {
        input: image(5, 5, 2),
        out_channels: 3,
        kernel: 3,
        stride: 1,
        padding: 0,
    };
    check(&[conv], 2, (0.0, 1.0), 6);
}

#[test]
fn conv2d_with_stride_and_padding() {
    let conv = LayerSpec::Conv2d {
        input: image(6, 7, 3),
        out_channels: 2,
        kernel: 3,
        stride: 2,
        padding: 1,
    };
    check(&[conv], 2, (0.0, 1.0), 7);
}

#[test]
fn conv2d_padding_wider_than_a_stride_and_uneven_fit() {
    // The last kernel positions do not reach the bottom/right edge; padding 2 > stride.
    let conv = LayerSpec::Conv2d {
        input: image(7, 5, 2),
        out_channels: 4,
        kernel: 4,
        stride: 3,
        padding: 2,
    };
    check(&[conv], 3, (0.0, 1.0), 8);
}

#[test]
fn conv2d_one_by_one_kernel() {
    let conv = LayerSpec::Conv2d {
        input: image(3, 4, 5),
        out_channels: 2,
        kernel: 1,
        stride: 1,
        padding: 0,
    };
    check(&[conv], 2, (0.0, 1.0), 9);
}

/// Widths whose channels fill SIMD vectors take the vector kernels (16 and 32 output
/// channels: one or two AVX-512 vectors; a patch of 16: the input gradient's vectors).
#[test]
fn conv2d_vector_widths_with_padding() {
    let conv = LayerSpec::Conv2d {
        input: image(5, 5, 4),
        out_channels: 32,
        kernel: 2,
        stride: 2,
        padding: 1,
    };
    check(&[conv], 2, (0.0, 1.0), 11);
}

#[test]
fn conv2d_sixteen_filters_on_three_channels() {
    let conv = LayerSpec::Conv2d {
        input: image(7, 6, 3),
        out_channels: 16,
        kernel: 3,
        stride: 2,
        padding: 1,
    };
    check(&[conv], 3, (0.0, 1.0), 12);
}

#[test]
fn conv2d_eight_filters_eight_wide_patches() {
    let conv = LayerSpec::Conv2d {
        input: image(4, 5, 2),
        out_channels: 8,
        kernel: 2,
        stride: 1,
        padding: 0,
    };
    check(&[conv], 2, (0.0, 1.0), 13);
}

#[test]
fn whole_cnn_with_every_layer_kind() {
    let conv1 = LayerSpec::Conv2d {
        input: image(8, 8, 2),
        out_channels: 3,
        kernel: 4,
        stride: 2,
        padding: 1,
    };
    let conv2 = LayerSpec::Conv2d {
        input: image(4, 4, 3),
        out_channels: 2,
        kernel: 3,
        stride: 1,
        padding: 0,
    };
    let architecture = [
        conv1,
        LayerSpec::Activation {
            activation: Activation::Tanh,
            len: 48,
        },
        conv2,
        LayerSpec::Activation {
            activation: Activation::Tanh,
            len: 8,
        },
        LayerSpec::Flatten {
            input: image(2, 2, 2),
        },
        LayerSpec::Linear {
            input: 8,
            output: 5,
        },
        LayerSpec::Activation {
            activation: Activation::Tanh,
            len: 5,
        },
        LayerSpec::Linear {
            input: 5,
            output: 2,
        },
    ];
    check(&architecture, 2, (0.0, 1.0), 10);
}

#[test]
fn coord_channels() {
    check(
        &[LayerSpec::CoordChannels {
            input: image(3, 4, 2),
        }],
        2,
        (0.0, 1.0),
        14,
    );
}

#[test]
fn soft_argmax() {
    // Inputs up to ±3: sharp softmaxes as well as flat ones.
    check(
        &[LayerSpec::SoftArgmax {
            input: image(4, 5, 3),
        }],
        3,
        (0.0, 3.0),
        15,
    );
}

#[test]
fn soft_argmax_on_a_single_row_and_column() {
    // A 1-pixel axis has the one coordinate 0: its keypoint coordinate is constant.
    check(
        &[LayerSpec::SoftArgmax {
            input: image(1, 6, 2),
        }],
        2,
        (0.0, 1.0),
        16,
    );
    check(
        &[LayerSpec::SoftArgmax {
            input: image(5, 1, 2),
        }],
        2,
        (0.0, 1.0),
        17,
    );
}

/// The keypoint encoder as `CnnConfig` builds it: coordinate channels, a convolution whose 16
/// filters take the vector kernels, the soft-argmax, a dense head.
#[test]
fn whole_cnn_with_coordinates_and_keypoints() {
    let architecture = [
        LayerSpec::CoordChannels {
            input: image(6, 6, 3),
        },
        LayerSpec::Conv2d {
            input: image(6, 6, 5),
            out_channels: 16,
            kernel: 3,
            stride: 1,
            padding: 1,
        },
        LayerSpec::Activation {
            activation: Activation::Tanh,
            len: 6 * 6 * 16,
        },
        LayerSpec::SoftArgmax {
            input: image(6, 6, 16),
        },
        LayerSpec::Linear {
            input: 32,
            output: 3,
        },
    ];
    check(&architecture, 2, (0.0, 1.0), 18);
}

#[test]
fn whole_mlp_leaky_relu_hidden_tanh_output() {
    let architecture = [
        LayerSpec::Linear {
            input: 4,
            output: 16,
        },
        LayerSpec::Activation {
            activation: Activation::LeakyRelu(0.2),
            len: 16,
        },
        LayerSpec::Linear {
            input: 16,
            output: 7,
        },
        LayerSpec::Activation {
            activation: Activation::LeakyRelu(0.2),
            len: 7,
        },
        LayerSpec::Linear {
            input: 7,
            output: 2,
        },
        LayerSpec::Activation {
            activation: Activation::Tanh,
            len: 2,
        },
    ];
    check(&architecture, 3, (0.0, 1.0), 11);
}
