//! Builders, configs, determinism and the near-zero init.

use iil_core::nn::{
    Activation, Adam, CnnConfig, ConvSpec, Init, MlpConfig, Network, NnError, fit_batch,
};
use rand::SeedableRng;
use rand_pcg::Pcg64;

fn mlp_config(init: Init) -> MlpConfig {
    MlpConfig {
        input: 4,
        hidden: vec![16, 16],
        output: 2,
        activation: Activation::leaky_relu(),
        output_activation: Activation::Tanh,
        init,
    }
}

/// A 32×32×3 image → conv 8 (4×4, stride 2) → conv 16 (3×3, stride 2) → conv 16 (3×3,
/// stride 1): 15×15 → 7×7 → 5×5 pixels, 400 features → 32 → 4.
fn cnn_config() -> CnnConfig {
    let conv = |out_channels, kernel, stride| ConvSpec {
        out_channels,
        kernel,
        stride,
        padding: 0,
    };
    CnnConfig {
        height: 32,
        width: 32,
        channels: 3,
        convs: vec![conv(8, 4, 2), conv(16, 3, 2), conv(16, 3, 1)],
        coord_channels: false,
        keypoints: false,
        hidden: vec![32],
        output: 4,
        activation: Activation::leaky_relu(),
        output_activation: Activation::Tanh,
        init: Init::Glorot,
    }
}

#[test]
fn mlp_sizes_and_parameter_count() {
    let net = Network::mlp(&mlp_config(Init::Glorot), &mut Pcg64::seed_from_u64(0));
    assert_eq!((net.input_len(), net.output_len()), (4, 2));
    assert_eq!(net.param_count(), 4 * 16 + 16 + 16 * 16 + 16 + 16 * 2 + 2);
    assert_eq!(net.params().len(), 6);
    assert!(net.is_finite());
}

#[test]
fn cnn_sizes_and_parameter_count() {
    let net = Network::cnn(&cnn_config(), &mut Pcg64::seed_from_u64(0));
    assert_eq!((net.input_len(), net.output_len()), (32 * 32 * 3, 4));
    // 32 → 15 → 7 → 5 pixels per side; 5·5·16 = 400 features.
    let convs = (4 * 4 * 3 * 8 + 8) + (3 * 3 * 8 * 16 + 16) + (3 * 3 * 16 * 16 + 16);
    assert_eq!(net.param_count(), convs + 400 * 32 + 32 + 32 * 4 + 4);
}

/// Coordinate channels in front and the soft-argmax instead of flatten: the first convolution
/// takes 5 channels and the head 2 values per channel of the last map (5·5·16 → 32).
#[test]
fn cnn_with_coordinates_and_keypoints_sizes_and_parameter_count() {
    let config = CnnConfig {
        coord_channels: true,
        keypoints: true,
        ..cnn_config()
    };
    let net = Network::cnn(&config, &mut Pcg64::seed_from_u64(0));
    assert_eq!((net.input_len(), net.output_len()), (32 * 32 * 3, 4));
    let convs = (4 * 4 * 5 * 8 + 8) + (3 * 3 * 8 * 16 + 16) + (3 * 3 * 16 * 16 + 16);
    assert_eq!(net.param_count(), convs + 32 * 32 + 32 + 32 * 4 + 4);
}

/// Training skips the input gradient, and with coordinate channels first the layers before
/// the first convolution too: the parameter gradients are those of the full backward pass.
#[test]
fn backward_params_gives_the_full_passes_parameter_gradients() {
    for (coord_channels, keypoints) in [(false, false), (true, false), (true, true)] {
        let config = CnnConfig {
            coord_channels,
            keypoints,
            ..cnn_config()
        };
        let mut net = Network::cnn(&config, &mut Pcg64::seed_from_u64(3));
        let x: Vec<f32> = (0..2 * net.input_len())
            .map(|i| (i as f32 * 0.37).sin())
            .collect();
        let g: Vec<f32> = (0..2 * net.output_len())
            .map(|i| (i as f32).cos())
            .collect();
        net.forward(&x, 2);
        net.backward(&g);
        let full: Vec<Vec<f32>> = net.grads().iter().map(|g| g.to_vec()).collect();
        net.forward(&x, 2);
        net.backward_params(&g);
        let params: Vec<Vec<f32>> = net.grads().iter().map(|g| g.to_vec()).collect();
        assert_eq!(
            full, params,
            "coord_channels {coord_channels}, keypoints {keypoints}"
        );
    }
}

#[test]
fn blending_moves_each_parameter_towards_the_other_network() {
    let mut a = Network::cnn(&cnn_config(), &mut Pcg64::seed_from_u64(1));
    let b = Network::cnn(&cnn_config(), &mut Pcg64::seed_from_u64(2));
    let before = a.clone();
    a.blend_towards(&b, 0.25);
    for ((got, x), y) in a.params().iter().zip(before.params()).zip(b.params()) {
        for ((&g, &x), &y) in got.iter().zip(x).zip(y) {
            assert_eq!(g, 0.25 * x + 0.75 * y);
        }
    }
}

#[test]
fn same_seed_same_weights_after_training() {
    let run = |seed| {
        let mut net = Network::mlp(&mlp_config(Init::He), &mut Pcg64::seed_from_u64(seed));
        let mut adam = Adam::new(1e-3, 0.9, 0.999, 1e-8);
        let x: Vec<f32> = (0..32 * 4).map(|i| (i as f32 * 0.37).sin()).collect();
        let y: Vec<f32> = (0..32 * 2).map(|i| (i as f32 * 0.11).cos()).collect();
        for _ in 0..50 {
            fit_batch(&mut net, &mut adam, &x, &y, 32);
        }
        net
    };
    assert_eq!(run(5), run(5));
    assert_ne!(run(5), run(6));
}

#[test]
fn near_zero_init_outputs_almost_zero() {
    let mut net = Network::mlp(&mlp_config(Init::near_zero()), &mut Pcg64::seed_from_u64(0));
    let out = net.forward(&[1.0, -2.0, 0.5, 3.0], 1);
    assert!(out.iter().all(|y| y.abs() < 1e-6), "{out:?}");
    assert!(
        net.params()
            .iter()
            .flat_map(|p| p.iter())
            .all(|w| w.abs() <= 2e-4)
    );
}

/// A sample's output does not depend on the rest of its batch. Different batch sizes may take
/// different product kernels (summation orders), so they agree to rounding, not bitwise.
#[test]
fn batch_rows_are_independent() {
    let mut cnn = Network::cnn(&cnn_config(), &mut Pcg64::seed_from_u64(1));
    let mut mlp = Network::mlp(&mlp_config(Init::He), &mut Pcg64::seed_from_u64(1));
    for net in [&mut cnn, &mut mlp] {
        let n = net.input_len();
        let x: Vec<f32> = (0..5 * n)
            .map(|i| ((i * 7919) % 255) as f32 / 255.0)
            .collect();
        let batched = net.forward(&x, 5).to_vec();
        let m = net.output_len();
        for b in 0..5 {
            let single = net.forward(&x[b * n..(b + 1) * n], 1).to_vec();
            for (s, t) in single.iter().zip(&batched[b * m..(b + 1) * m]) {
                assert!(
                    (s - t).abs() <= 1e-5 * (1.0 + t.abs()),
                    "sample {b}: {s} vs {t}"
                );
            }
        }
    }
}

#[test]
fn invalid_configs_name_the_field() {
    let mut rng = Pcg64::seed_from_u64(0);
    let mut config = mlp_config(Init::Glorot);
    config.hidden[1] = 0;
    let err = Network::try_mlp(&config, &mut rng).unwrap_err();
    assert!(matches!(err, NnError::InvalidConfig { ref field, .. } if field == "hidden[1]"));

    let mut cnn = cnn_config();
    cnn.convs[1].stride = 0;
    let err = Network::try_cnn(&cnn, &mut rng).unwrap_err();
    assert!(err.to_string().contains("convs[1].stride = 0"), "{err}");

    let mut cnn = cnn_config();
    cnn.convs[2].kernel = 9; // the input of conv 2 is 7×7
    let err = Network::try_cnn(&cnn, &mut rng).unwrap_err();
    assert!(err.to_string().contains("convs[2].kernel = 9"), "{err}");
}
