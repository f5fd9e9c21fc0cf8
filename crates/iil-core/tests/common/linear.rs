//! Known linear dynamics as exact forward dynamics models, for the encoder tests.

use iil_core::config::{AdamConfig, NetworkConfig};
use iil_core::tips::{DynamicsConfig, ForwardDynamics};
use rand::RngExt;
use rand_pcg::Pcg64;

pub fn dynamics_config(hidden: &[usize]) -> DynamicsConfig {
    DynamicsConfig {
        network: NetworkConfig::new(hidden),
        optimizer: AdamConfig::default(),
        buffer_capacity: 20_000,
        batch_size: 32,
        pretraining_steps: 200,
        pretraining_iterations: 300,
        episode_iterations: 20,
        ignored_components: Vec::new(),
    }
}

/// A random linear system s' = s + W [s; a] + c as an exact (hidden-layer-free) FDM.
pub fn linear_model(n: usize, m: usize, rng: &mut Pcg64) -> (ForwardDynamics, Vec<f32>) {
    let mut fdm = ForwardDynamics::new(n, m, &dynamics_config(&[]), rng).unwrap();
    let w: Vec<f32> = (0..n * (n + m) + n)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let mut params = fdm.network_mut().params_mut();
    params[0].copy_from_slice(&w[..n * (n + m)]);
    params[1].copy_from_slice(&w[n * (n + m)..]);
    (fdm, w)
}

/// s' of the linear model `w` in f64.
pub fn linear_next(w: &[f32], s: &[f32], a: &[f32]) -> Vec<f64> {
    let (n, m) = (s.len(), a.len());
    let x: Vec<f64> = s.iter().chain(a).map(|&v| v as f64).collect();
    (0..n)
        .map(|i| {
            s[i] as f64
                + w[n * (n + m) + i] as f64
                + (0..n + m)
                    .map(|j| w[i * (n + m) + j] as f64 * x[j])
                    .sum::<f64>()
        })
        .collect()
}

pub fn random_vec(rng: &mut Pcg64, n: usize, lo: f32, hi: f32) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(lo..hi)).collect()
}

/// L1 cost and L2 objective of action `a` on the linear model, over φ = obs components.
pub fn costs(
    w: &[f32],
    s: &[f32],
    a: &[f32],
    idx: &[usize],
    desired: &[Option<f32>],
) -> (f64, f64) {
    let next = linear_next(w, s, a);
    idx.iter()
        .zip(desired)
        .filter_map(|(&k, d)| d.map(|d| next[k] - d as f64))
        .fold((0.0, 0.0), |(l1, l2), r| (l1 + r.abs(), l2 + r * r))
}

/// Every point of a `per_dim`^dim grid over [−half, half]^dim.
pub fn grid_points(dim: usize, per_dim: usize, half: f32) -> impl Iterator<Item = Vec<f32>> {
    (0..per_dim.pow(dim as u32)).map(move |mut i| {
        (0..dim)
            .map(|_| {
                let k = i % per_dim;
                i /= per_dim;
                -half + 2.0 * half * k as f32 / (per_dim - 1) as f32
            })
            .collect()
    })
}
