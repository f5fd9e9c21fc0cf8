//! Optimiser golden numbers and checkpoints.

use iil_core::nn::{
    Activation, Adam, Init, MlpConfig, Network, NnError, Optimizer, Sgd, fit_batch,
};
use rand::SeedableRng;
use rand_pcg::Pcg64;

/// `3 → 4 (LeakyReLU 0.2) → 2 (tanh)`, parameter tensor `k` entry `j` = 0.5·sin(0.7·j + k).
fn golden_net() -> Network {
    let config = MlpConfig {
        input: 3,
        hidden: vec![4],
        output: 2,
        activation: Activation::LeakyRelu(0.2),
        output_activation: Activation::Tanh,
        init: Init::Glorot,
    };
    let mut net = Network::mlp(&config, &mut Pcg64::seed_from_u64(0));
    for (k, p) in net.params_mut().into_iter().enumerate() {
        for (j, x) in p.iter_mut().enumerate() {
            *x = 0.5 * (0.7 * j as f32 + k as f32).sin();
        }
    }
    net
}

fn golden_batch() -> (Vec<f32>, Vec<f32>) {
    let x = (0..4)
        .flat_map(|i| (0..3).map(move |j| 0.1 * (i * 3 + j) as f32 - 0.5))
        .collect();
    let y = (0..4)
        .flat_map(|i| (0..2).map(move |j| 0.8 * ((i + j) as f32).cos()))
        .collect();
    (x, y)
}

fn assert_all_close(got: &[f32], want: &[f32], tolerance: f32) {
    assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((g - w).abs() <= tolerance, "[{i}]: got {g}, want {w}");
    }
}

/// Golden values from PyTorch 2.15 (float32): the same network, `nn.MSELoss()` and
/// `torch.optim.Adam(lr=0.05, betas=(0.9, 0.999), eps=1e-8)`, five steps on the batch above.
/// The numbers are pasted as PyTorch printed them (9 digits).
#[test]
#[allow(clippy::excessive_precision)]
fn adam_matches_pytorch_after_five_steps() {
    let adam = five_golden_steps(
        Adam::new(0.05, 0.9, 0.999, 1e-8),
        &[
            0.406126022,
            0.299800605,
            0.236776292,
            0.210733294,
            0.195520714,
        ],
        [
            &[
                -0.214997783,
                0.11838454,
                0.296462446,
                0.350519717,
                0.0461123958,
                -0.314078778,
                -0.308751702,
                -0.364272356,
                -0.188762173,
                0.255901635,
                0.571481884,
                0.732459903,
            ],
            &[0.257032484, 0.317977399, 0.207843557, 0.213936016],
            &[
                0.246723965,
                0.0344480202,
                0.120738529,
                -0.652961791,
                -0.475367516,
                -0.195198968,
                0.198162213,
                0.0632469654,
            ],
            &[-0.0546653122, -0.0784487799],
        ],
    );
    assert_eq!(adam.steps(), 5);
}

/// Five `fit_batch` steps of `adam` on the golden network and batch: the losses and the
/// parameters against PyTorch's (`want`). Returns the optimiser.
fn five_golden_steps(mut adam: Adam, losses: &[f32; 5], want: [&[f32]; 4]) -> Adam {
    let mut net = golden_net();
    let (x, y) = golden_batch();
    let got: Vec<f32> = (0..5)
        .map(|_| fit_batch(&mut net, &mut adam, &x, &y, 4))
        .collect();
    assert_all_close(&got, losses, 1e-6);
    for (got, want) in net.params().iter().zip(want) {
        assert_all_close(got, want, 2e-6);
    }
    adam
}

/// Golden values from PyTorch 2.16 (float32): the network and batch above,
/// `torch.optim.AdamW(lr=0.05, betas=(0.9, 0.999), eps=1e-8, weight_decay=0.5)`, five steps.
#[test]
#[allow(clippy::excessive_precision)]
fn adamw_matches_pytorch_after_five_steps() {
    five_golden_steps(
        Adam::new(0.05, 0.9, 0.999, 1e-8).with_weight_decay(0.5),
        &[
            0.406126022,
            0.29543519,
            0.238951206,
            0.219695836,
            0.207796305,
        ],
        [
            &[
                -0.200185224,
                0.0960324705,
                0.254618108,
                0.31179294,
                0.0429461896,
                -0.274988532,
                -0.271131217,
                -0.320766211,
                -0.166919604,
                0.242744893,
                0.520287156,
                0.661579967,
            ],
            &[0.227139026, 0.279298633, 0.168786287, 0.198042035],
            &[
                0.205962434,
                0.0216661207,
                0.122881874,
                -0.592548072,
                -0.441621602,
                -0.185694695,
                0.188232243,
                0.0400987267,
            ],
            &[-0.0476106182, -0.0769089758],
        ],
    );
}

/// The decay is part of the checkpoint; a plain Adam's checkpoint does not mention it.
#[test]
fn adamw_checkpoint_keeps_its_decay() {
    let (x, y) = golden_batch();
    let mut net = golden_net();
    let mut adam = Adam::new(1e-2, 0.9, 0.999, 1e-8).with_weight_decay(0.25);
    fit_batch(&mut net, &mut adam, &x, &y, 4);
    let restored = Adam::from_safetensors(&adam.to_safetensors()).unwrap();
    assert_eq!(restored.weight_decay, 0.25);
    assert_eq!(restored, adam);
    let plain = Adam::new(1e-2, 0.9, 0.999, 1e-8).to_safetensors();
    let (_, header) = safetensors::SafeTensors::read_metadata(&plain).unwrap();
    assert!(
        !header
            .metadata()
            .as_ref()
            .unwrap()
            .contains_key("weight_decay")
    );
}

#[test]
fn sgd_step_is_parameter_minus_lr_times_gradient() {
    let mut net = golden_net();
    let (x, y) = golden_batch();
    let mut reference = net.clone();
    let out = reference.forward(&x, 4).to_vec();
    let grad_out: Vec<f32> = out
        .iter()
        .zip(&y)
        .map(|(o, t)| 2.0 * (o - t) / 8.0)
        .collect();
    reference.backward(&grad_out);
    let want: Vec<Vec<f32>> = reference
        .params()
        .iter()
        .zip(reference.grads())
        .map(|(p, g)| p.iter().zip(g).map(|(p, g)| p - 0.1 * g).collect())
        .collect();
    fit_batch(&mut net, &mut Sgd { lr: 0.1 }, &x, &y, 4);
    for (got, want) in net.params().iter().zip(&want) {
        assert_all_close(got, want, 0.0);
    }
}

#[test]
fn adam_checkpoint_resumes_bitwise() {
    let (x, y) = golden_batch();
    let mut net = golden_net();
    let mut adam = Adam::new(1e-2, 0.9, 0.999, 1e-8);
    for _ in 0..3 {
        fit_batch(&mut net, &mut adam, &x, &y, 4);
    }
    let mut net2 = Network::from_safetensors(&net.to_safetensors()).unwrap();
    let mut adam2 = Adam::from_safetensors(&adam.to_safetensors()).unwrap();
    assert_eq!(adam2, adam);
    adam2.check_matches(&net2).unwrap();
    for _ in 0..4 {
        let a = fit_batch(&mut net, &mut adam, &x, &y, 4);
        let b = fit_batch(&mut net2, &mut adam2, &x, &y, 4);
        assert_eq!(a.to_bits(), b.to_bits());
    }
    assert_eq!(net, net2);
}

#[test]
fn adam_state_of_another_network_is_rejected() {
    let (x, y) = golden_batch();
    let mut net = golden_net();
    let mut adam = Adam::new(1e-2, 0.9, 0.999, 1e-8);
    fit_batch(&mut net, &mut adam, &x, &y, 4);
    let config = MlpConfig {
        input: 3,
        hidden: vec![5],
        output: 2,
        activation: Activation::Tanh,
        output_activation: Activation::Identity,
        init: Init::He,
    };
    let other = Network::mlp(&config, &mut Pcg64::seed_from_u64(1));
    let err = adam.check_matches(&other).unwrap_err();
    assert!(matches!(err, NnError::ShapeMismatch { .. }));
    let text = err.to_string();
    assert!(text.contains("[32]") && text.contains("[26]"), "{text}");
}

#[test]
fn adam_rejects_a_network_file() {
    let err = Adam::from_safetensors(&golden_net().to_safetensors()).unwrap_err();
    assert!(err.to_string().contains("optimizer"), "{err}");
}

#[test]
fn fit_batch_takes_a_boxed_optimizer() {
    let (x, y) = golden_batch();
    let (mut boxed_net, mut plain_net) = (golden_net(), golden_net());
    let mut boxed: Box<dyn Optimizer> = Box::new(Adam::new(1e-2, 0.9, 0.999, 1e-8));
    let mut plain = Adam::new(1e-2, 0.9, 0.999, 1e-8);
    for _ in 0..3 {
        fit_batch(&mut boxed_net, boxed.as_mut(), &x, &y, 4);
        fit_batch(&mut plain_net, &mut plain, &x, &y, 4);
    }
    assert_eq!(boxed_net, plain_net);
    assert_ne!(plain_net, golden_net());
}
