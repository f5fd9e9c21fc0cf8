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
