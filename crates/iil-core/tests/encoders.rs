//! TIPS' action encoders on known linear models: the sampling encoder picks the best
//! candidate, the QP encoder matches a brute-force grid optimum and never leaves the box.

mod common;

use common::linear::{costs, grid_points, linear_model, linear_next, random_vec};
use common::values;
use iil_core::tips::{
    ActionEncoder, Candidates, Deviation, EncodeRequest, EncodingQp, Linearised, ObsComponents,
    QpConfig, QpEncoder, SamplingEncoder, StateFeatures,
};
use iil_core::{Action, ActionSpace};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

#[test]
fn sampling_encoder_picks_the_best_action_of_a_known_linear_model() {
    let mut rng = Pcg64::seed_from_u64(1);
    let (mut fdm, w) = linear_model(4, 3, &mut rng);
    let space = ActionSpace::Discrete { n: 3 };
    let phi = ObsComponents(vec![1, 3]);
    let mut encoder = SamplingEncoder::new(Candidates::AllActions);
    for _ in 0..100 {
        let s = random_vec(&mut rng, 4, -1.0, 1.0);
        let desired = [
            Some(rng.random_range(-2.0..2.0)),
            if rng.random_bool(0.5) {
                Some(rng.random_range(-2.0..2.0))
            } else {
                None
            },
        ];
        let request = EncodeRequest {
            state: &s,
            desired: &desired,
            proposed: &Action::Discrete(0),
            space: &space,
        };
        let got = encoder.encode(request, &mut fdm, &phi, &mut rng).unwrap();
        let costs: Vec<f64> = (0..3)
            .map(|i| {
                let one_hot: Vec<f32> = (0..3).map(|j| if i == j { 1.0 } else { 0.0 }).collect();
                let next = linear_next(&w, &s, &one_hot);
                [1, 3]
                    .iter()
                    .zip(&desired)
                    .filter_map(|(&k, d)| d.map(|d| (next[k] - d as f64).abs()))
                    .sum()
            })
            .collect();
        let best = (0..3)
            .min_by(|&a, &b| costs[a].total_cmp(&costs[b]))
            .unwrap();
        let Action::Discrete(i) = got.action else {
            panic!("discrete space gave {:?}", got.action)
        };
        assert!(
            i == best || (costs[i] - costs[best]).abs() < 1e-5,
            "chose {i} ({}), best {best} ({})",
            costs[i],
            costs[best]
        );
        assert!((got.cost as f64 - costs[i]).abs() < 1e-4);
    }
}

#[test]
fn sampling_encoder_with_many_box_candidates_nears_the_grid_optimum() {
    let mut rng = Pcg64::seed_from_u64(2);
    let (mut fdm, w) = linear_model(3, 2, &mut rng);
    let space = ActionSpace::uniform_box(2, -1.0, 1.0);
    let idx = [0, 2];
    let phi = ObsComponents(idx.to_vec());
    let mut encoder = SamplingEncoder::new(Candidates::UniformBox {
        n: 4000,
        low: vec![-0.5; 2],
        high: vec![0.5; 2],
    });
    for _ in 0..20 {
        let s = random_vec(&mut rng, 3, -1.0, 1.0);
        let desired = [
            Some(rng.random_range(-2.0..2.0)),
            Some(rng.random_range(-2.0..2.0)),
        ];
        let request = EncodeRequest {
            state: &s,
            desired: &desired,
            proposed: &Action::Continuous(vec![0.0; 2]),
            space: &space,
        };
        let got = encoder.encode(request, &mut fdm, &phi, &mut rng).unwrap();
        let a = values(&got.action);
        assert!(
            a.iter().all(|v| (-0.5..=0.5).contains(v)),
            "{a:?} left the candidate box"
        );
        let grid = grid_points(2, 201, 0.5)
            .map(|g| costs(&w, &s, &g, &idx, &desired).0)
            .fold(f64::INFINITY, f64::min);
        let chosen = costs(&w, &s, a, &idx, &desired).0;
        assert!(
            chosen <= grid + 0.05,
            "sampled {chosen}, grid optimum {grid}"
        );
    }
}

#[test]
fn qp_encoder_matches_the_grid_optimum_on_linear_models_and_stays_in_the_box() {
    let mut rng = Pcg64::seed_from_u64(3);
    for (trial, &(m, per_dim)) in [(2usize, 201usize), (3, 41)]
        .iter()
        .cycle()
        .take(80)
        .enumerate()
    {
        let n = 4;
        let (mut fdm, w) = linear_model(n, m, &mut rng);
        let space = ActionSpace::uniform_box(m, -1.0, 1.0);
        let idx = [0, 1, 3];
        let phi = ObsComponents(idx.to_vec());
        // Every combination of dimension, λ and deviation.
        let lambda = if (trial / 2) % 2 == 0 { 0.0 } else { 0.1 };
        let deviation = if (trial / 4) % 2 == 0 {
            Deviation::Squared
        } else {
            Deviation::Absolute
        };
        let mut qp = QpEncoder::new(QpConfig {
            deviation,
            regularisation: lambda,
            relinearisations: 0,
            low: vec![-1.0; m],
            high: vec![1.0; m],
        });
        let s = random_vec(&mut rng, n, -1.0, 1.0);
        // Far targets put the optimum on the box boundary.
        let spread = if trial % 3 == 0 { 6.0 } else { 1.5 };
        let desired: Vec<Option<f32>> = (0..3)
            .map(|k| (k != 2 || trial % 4 == 0).then(|| rng.random_range(-spread..spread)))
            .collect();
        let a0 = random_vec(&mut rng, m, -1.0, 1.0);
        let objective = |a: &[f32]| {
            let (l1, l2) = costs(&w, &s, a, &idx, &desired);
            (if deviation == Deviation::Squared {
                l2
            } else {
                l1
            }) + lambda as f64
                * a.iter()
                    .zip(&a0)
                    .map(|(x, y)| ((x - y) as f64).powi(2))
                    .sum::<f64>()
        };
        let request = EncodeRequest {
            state: &s,
            desired: &desired,
            proposed: &Action::Continuous(a0.clone()),
            space: &space,
        };
        let got = qp.encode(request, &mut fdm, &phi, &mut rng).unwrap();
        let a = values(&got.action);
        assert!(
            a.iter().all(|v| (-1.0..=1.0).contains(v)),
            "trial {trial}: {a:?} left the box"
        );
        let grid = grid_points(m, per_dim, 1.0)
            .map(|g| objective(&g))
            .fold(f64::INFINITY, f64::min);
        assert!(
            objective(a) <= grid + 1e-4,
            "trial {trial}: QP {} > grid {grid}",
            objective(a)
        );
    }
}

/// φ = (x0², x0 + x1): nonlinear, so one linearisation is not exact.
struct Curved;
impl StateFeatures for Curved {
    fn dim(&self) -> usize {
        2
    }
    fn eval(&self, obs: &[f32], out: &mut [f32]) {
        out[0] = obs[0] * obs[0];
        out[1] = obs[0] + obs[1];
    }
}

#[test]
fn relinearising_brings_the_qp_closer_to_the_optimum_of_a_nonlinear_feature_map() {
    let mut rng = Pcg64::seed_from_u64(4);
    let space = ActionSpace::uniform_box(2, -1.0, 1.0);
    let (mut gap_once, mut gap_relinearised) = (0.0, 0.0);
    for _ in 0..30 {
        let (mut fdm, w) = linear_model(3, 2, &mut rng);
        let s = random_vec(&mut rng, 3, -1.0, 1.0);
        let desired = [rng.random_range(0.0..2.0), rng.random_range(-1.0..1.0)];
        let objective = |a: &[f32]| {
            let next = linear_next(&w, &s, a);
            (next[0] * next[0] - desired[0] as f64).powi(2)
                + (next[0] + next[1] - desired[1] as f64).powi(2)
        };
        let optimum = grid_points(2, 201, 1.0)
            .map(|g| objective(&g))
            .fold(f64::INFINITY, f64::min);
        let wanted = [Some(desired[0]), Some(desired[1])];
        let request = EncodeRequest {
            state: &s,
            desired: &wanted,
            proposed: &Action::Continuous(vec![0.0; 2]),
            space: &space,
        };
        let mut gap = |relinearisations| {
            let mut qp = QpEncoder::new(QpConfig {
                deviation: Deviation::Squared,
                regularisation: 0.0,
                relinearisations,
                low: vec![-1.0; 2],
                high: vec![1.0; 2],
            });
            let got = qp
                .encode(request, &mut fdm, &Curved, &mut Pcg64::seed_from_u64(0))
                .unwrap();
            objective(values(&got.action)) - optimum
        };
        gap_once += gap(0);
        gap_relinearised += gap(4);
    }
    assert!(
        gap_relinearised < 0.5 * gap_once,
        "mean gap to the optimum: {gap_once} once, {gap_relinearised} re-linearised"
    );
}

proptest::proptest! {
    /// The linearised problem's step keeps a0 + d inside the box (up to the solver's tolerance,
    /// before the encoder's final clamp) for any Jacobian, residual and box.
    #[test]
    fn encoding_qp_never_leaves_the_box(
        m in 1usize..=4,
        c in 1usize..=3,
        seed in 0u64..10_000,
        lambda in 0.0f32..1.0,
        absolute in proptest::bool::ANY,
    ) {
        let mut rng = Pcg64::seed_from_u64(seed);
        let jac = random_vec(&mut rng, c * m, -3.0, 3.0);
        let r = random_vec(&mut rng, c, -10.0, 10.0);
        let low = random_vec(&mut rng, m, -1.0, 0.0);
        let high: Vec<f32> = low.iter().map(|l| l + rng.random_range(0.01..2.0)).collect();
        let a0: Vec<f32> = low.iter().zip(&high).map(|(l, h)| rng.random_range(*l..=*h)).collect();
        let deviation = if absolute { Deviation::Absolute } else { Deviation::Squared };
        let problem = Linearised { jac: &jac, r: &r, a0: &a0, low: &low, high: &high, lambda };
        let d = EncodingQp::default().solve(deviation, problem).unwrap();
        for i in 0..m {
            let a = a0[i] + d[i];
            proptest::prop_assert!(a >= low[i] - 1e-5 && a <= high[i] + 1e-5, "a[{}] = {} outside [{}, {}]", i, a, low[i], high[i]);
        }
    }
}
