//! A network learns a known function (fixed seeds, so the stated errors are reproducible).

use iil_core::nn::{Activation, Adam, CnnConfig, ConvSpec, Init, MlpConfig, Network, fit_batch};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

fn mean_squared_error(net: &mut Network, x: &[f32], y: &[f32], batch: usize) -> f32 {
    let out = net.forward(x, batch);
    out.iter().zip(y).map(|(o, t)| (o - t).powi(2)).sum::<f32>() / y.len() as f32
}

/// f(a, b) = (sin(2a)·cos(b), a·b / 2) on [−1, 1]²; MSE on 256 held-out points < 1e-3
/// after 800 Adam steps on batches of 32 (0.149 before training; 1.9e-4 measured).
#[test]
fn mlp_learns_a_smooth_2d_function() {
    let mut rng = Pcg64::seed_from_u64(42);
    let config = MlpConfig {
        input: 2,
        hidden: vec![32, 32],
        output: 2,
        activation: Activation::leaky_relu(),
        output_activation: Activation::Identity,
        init: Init::Glorot,
    };
    let mut net = Network::mlp(&config, &mut rng);
    let mut adam = Adam::new(3e-3, 0.9, 0.999, 1e-8);
    let sample = |rng: &mut Pcg64, n: usize| {
        let x: Vec<f32> = (0..2 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let y = x
            .chunks(2)
            .flat_map(|p| [(2.0 * p[0]).sin() * p[1].cos(), p[0] * p[1] / 2.0]);
        let y: Vec<f32> = y.collect();
        (x, y)
    };
    let (test_x, test_y) = sample(&mut rng, 256);
    let before = mean_squared_error(&mut net, &test_x, &test_y, 256);
    for _ in 0..800 {
        let (x, y) = sample(&mut rng, 32);
        fit_batch(&mut net, &mut adam, &x, &y, 32);
    }
    let after = mean_squared_error(&mut net, &test_x, &test_y, 256);
    assert!(after < 1e-3, "test MSE {after} (before training {before})");
}

/// A 16×16 RGB image holds one bright 3×3 square at a random place; the CNN regresses the
/// square's centre (row, column) scaled to [−1, 1]. MSE on 64 held-out images < 5e-3 after
/// 250 Adam steps on batches of 16, i.e. an RMS error below half a pixel (0.43 before
/// training; 8.6e-4 measured).
#[test]
fn cnn_learns_where_the_square_is() {
    const SIDE: usize = 16;
    let mut rng = Pcg64::seed_from_u64(7);
    let config = CnnConfig {
        height: SIDE,
        width: SIDE,
        channels: 3,
        convs: vec![
            ConvSpec {
                out_channels: 8,
                kernel: 3,
                stride: 1,
                padding: 1,
            },
            ConvSpec {
                out_channels: 8,
                kernel: 4,
                stride: 2,
                padding: 1,
            },
        ],
        coord_channels: false,
        keypoints: false,
        hidden: vec![32],
        output: 2,
        activation: Activation::leaky_relu(),
        output_activation: Activation::Identity,
        init: Init::He,
    };
    let mut net = Network::cnn(&config, &mut rng);
    let mut adam = Adam::new(1e-3, 0.9, 0.999, 1e-8);
    let sample = |rng: &mut Pcg64, n: usize| {
        let mut x = vec![0.0f32; n * SIDE * SIDE * 3];
        let mut y = Vec::with_capacity(2 * n);
        for image in x.chunks_mut(SIDE * SIDE * 3) {
            let (r, c) = (rng.random_range(1..SIDE - 1), rng.random_range(1..SIDE - 1));
            for pr in r - 1..=r + 1 {
                for pc in c - 1..=c + 1 {
                    let px = (pr * SIDE + pc) * 3;
                    image[px..px + 3].copy_from_slice(&[1.0, 0.5, 0.25]);
                }
            }
            let scale = |v: usize| 2.0 * (v as f32 - 1.0) / (SIDE as f32 - 3.0) - 1.0;
            y.extend([scale(r), scale(c)]);
        }
        (x, y)
    };
    let (test_x, test_y) = sample(&mut rng, 64);
    let before = mean_squared_error(&mut net, &test_x, &test_y, 64);
    for _ in 0..250 {
        let (x, y) = sample(&mut rng, 16);
        fit_batch(&mut net, &mut adam, &x, &y, 16);
    }
    let after = mean_squared_error(&mut net, &test_x, &test_y, 64);
    assert!(after < 5e-3, "test MSE {after} (before training {before})");
}
