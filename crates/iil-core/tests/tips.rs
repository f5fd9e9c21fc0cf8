//! TIPS as thesis Table 4.1: encoders on known linear models, the QP against a brute-force
//! grid, the forward dynamics model learning a linear system, and the agent's schedule.

mod common;

use common::{step, values};
use iil_core::config::{AdamConfig, LearnerConfig, NetworkConfig};
use iil_core::tips::{
    ActionEncoder, Candidates, DynamicsConfig, EncodeRequest, EncoderConfig, ForwardDynamics,
    ObsComponents, QpConfig, QpEncoder, SamplingEncoder, StateFeatures,
};
use iil_core::{
    Action, ActionSpace, Agent, ExperienceBuffer, Feedback, Mode, Tips, TipsConfig, Transition,
};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

fn dynamics_config(hidden: &[usize]) -> DynamicsConfig {
    DynamicsConfig {
        network: NetworkConfig::new(hidden),
        optimizer: AdamConfig::default(),
        buffer_capacity: 20_000,
        batch_size: 32,
        pretraining_steps: 200,
        pretraining_iterations: 300,
        episode_iterations: 20,
    }
}

/// A random linear system s' = s + W [s; a] + c as an exact (hidden-layer-free) FDM.
fn linear_model(n: usize, m: usize, rng: &mut Pcg64) -> (ForwardDynamics, Vec<f32>) {
    let mut fdm = ForwardDynamics::new(n, m, &dynamics_config(&[]), rng);
    let w: Vec<f32> = (0..n * (n + m) + n)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let mut params = fdm.network_mut().params_mut();
    params[0].copy_from_slice(&w[..n * (n + m)]);
    params[1].copy_from_slice(&w[n * (n + m)..]);
    (fdm, w)
}

/// s' of the linear model `w` in f64.
fn linear_next(w: &[f32], s: &[f32], a: &[f32]) -> Vec<f64> {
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

fn random_vec(rng: &mut Pcg64, n: usize, lo: f32, hi: f32) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(lo..hi)).collect()
}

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

/// L1 cost and L2 objective of action `a` on the linear model, over φ = obs components.
fn costs(w: &[f32], s: &[f32], a: &[f32], idx: &[usize], desired: &[Option<f32>]) -> (f64, f64) {
    let next = linear_next(w, s, a);
    idx.iter()
        .zip(desired)
        .filter_map(|(&k, d)| d.map(|d| next[k] - d as f64))
        .fold((0.0, 0.0), |(l1, l2), r| (l1 + r.abs(), l2 + r * r))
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

/// Every point of a `per_dim`^dim grid over [−half, half]^dim.
fn grid_points(dim: usize, per_dim: usize, half: f32) -> impl Iterator<Item = Vec<f32>> {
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

#[test]
fn qp_encoder_matches_the_grid_optimum_on_linear_models_and_stays_in_the_box() {
    let mut rng = Pcg64::seed_from_u64(3);
    for (trial, &(m, per_dim)) in [(2usize, 201usize), (3, 41)]
        .iter()
        .cycle()
        .take(60)
        .enumerate()
    {
        let n = 4;
        let (mut fdm, w) = linear_model(n, m, &mut rng);
        let space = ActionSpace::uniform_box(m, -1.0, 1.0);
        let idx = [0, 1, 3];
        let phi = ObsComponents(idx.to_vec());
        let lambda = if trial % 2 == 0 { 0.0 } else { 0.1 };
        let mut qp = QpEncoder::new(QpConfig {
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
            costs(&w, &s, a, &idx, &desired).1
                + lambda as f64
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

/// s' = s + A s + B a for a fixed stable A and B (n = 4, m = 2).
fn known_system(s: &[f32], a: &[f32]) -> Vec<f32> {
    let a_mat = [
        [0.0, 0.1, 0.0, 0.0],
        [-0.1, 0.0, 0.05, 0.0],
        [0.0, 0.0, -0.05, 0.1],
        [0.02, 0.0, 0.0, -0.1],
    ];
    let b_mat = [[0.1, 0.0], [0.0, 0.2], [0.05, -0.05], [0.0, 0.1]];
    (0..4)
        .map(|i| {
            s[i] + (0..4).map(|j| a_mat[i][j] * s[j]).sum::<f32>()
                + (0..2).map(|j| b_mat[i][j] * a[j]).sum::<f32>()
        })
        .collect()
}

#[test]
fn forward_dynamics_learns_a_known_linear_system() {
    let mut rng = Pcg64::seed_from_u64(5);
    let mut e = ExperienceBuffer::new(4, 2, 5000);
    for _ in 0..5000 {
        let (s, a) = (
            random_vec(&mut rng, 4, -1.0, 1.0),
            random_vec(&mut rng, 2, -1.0, 1.0),
        );
        e.push(&s, &a, &known_system(&s, &a));
    }
    let mut fdm = ForwardDynamics::new(4, 2, &dynamics_config(&[32, 32]), &mut rng);
    fdm.normalise_from(&e);
    let (updates, _) = fdm.train(&e, 3000, 32, &mut rng);
    assert_eq!(updates, 3000);
    let (mut err, mut size) = (0.0f32, 0.0f32);
    let mut pred = [0.0; 4];
    for _ in 0..500 {
        let (s, a) = (
            random_vec(&mut rng, 4, -1.0, 1.0),
            random_vec(&mut rng, 2, -1.0, 1.0),
        );
        let next = known_system(&s, &a);
        fdm.predict(&s, &a, 1, &mut pred);
        err += pred
            .iter()
            .zip(&next)
            .map(|(p, t)| (p - t).powi(2))
            .sum::<f32>();
        size += next
            .iter()
            .zip(&s)
            .map(|(t, x)| (t - x).powi(2))
            .sum::<f32>();
    }
    let relative = (err / size).sqrt();
    assert!(relative < 0.05, "relative RMS error of s' − s: {relative}");
}

fn toy_tips_config(encoder: EncoderConfig) -> TipsConfig {
    let mut learner = LearnerConfig::new(&[16, 16], 8);
    learner.optimizer.lr = 3e-3;
    TipsConfig {
        error_constant: vec![0.1],
        learner,
        dynamics: dynamics_config(&[16, 16]),
        encoder,
    }
}

/// The toy system: position x, s' = x + 0.1·a (a ∈ [−1, 1]).
fn toy_next(x: f32, a: &Action) -> f32 {
    (x + 0.1 * values(a)[0]).clamp(-1.0, 1.0)
}

fn pretrain(agent: &mut Tips, rng: &mut Pcg64) {
    let mut last = None;
    for _ in 0..agent.pretraining_steps() {
        let x = rng.random_range(-1.0..1.0);
        let a = agent.act(&[x], Mode::Random).unwrap();
        assert!(last.is_none(), "pre-training finished early");
        last = agent
            .pretrain(Transition {
                obs: &[x],
                action: &a,
                next_obs: &[toy_next(x, &a)],
            })
            .unwrap();
    }
    let updates = last.expect("the last pre-training transition fits the model");
    assert_eq!(updates.dynamics, 300);
    assert!(
        agent
            .pretrain(Transition {
                obs: &[0.0],
                action: &Action::Continuous(vec![0.0]),
                next_obs: &[0.0]
            })
            .is_err()
    );
}

#[test]
fn tips_agent_follows_table_4_1_and_learns_from_state_corrections() {
    for encoder in [
        EncoderConfig::Sampling {
            candidates: Candidates::UniformBox {
                n: 50,
                low: vec![-1.0],
                high: vec![1.0],
            },
        },
        EncoderConfig::Qp(QpConfig {
            regularisation: 0.0,
            relinearisations: 0,
            low: vec![-1.0],
            high: vec![1.0],
        }),
    ] {
        let space = ActionSpace::uniform_box(1, -1.0, 1.0);
        let mut agent = Tips::new(
            1,
            space,
            Box::new(ObsComponents(vec![0])),
            toy_tips_config(encoder.clone()),
            6,
        )
        .unwrap();
        let mut rng = Pcg64::seed_from_u64(7);
        pretrain(&mut agent, &mut rng);
        assert_eq!(agent.experience().len(), 200);
        // The teacher wants x → 0: "move towards the origin" on φ = x.
        let mut feedbacks = 0;
        for episode in 0..12 {
            let mut x = if episode % 2 == 0 { 0.8 } else { -0.8 };
            for _ in 0..30 {
                let out = step(
                    &mut agent,
                    &[x],
                    |a| vec![toy_next(x, a)],
                    |_| (x.abs() > 0.05).then(|| Feedback::State(vec![Some(-x.signum())])),
                )
                .unwrap();
                if let Some(report) = &out.report {
                    feedbacks += 1;
                    let desired = report.label.desired_state.as_ref().unwrap()[0].unwrap();
                    assert!((desired - (x - 0.1 * x.signum())).abs() < 1e-6);
                    assert!(report.label.cost.is_some() && report.updates.immediate == 1);
                }
                x = toy_next(x, &out.executed);
            }
            let updates = agent.end_episode().unwrap();
            assert_eq!(updates.dynamics, 20);
        }
        assert!(feedbacks > 0);
        // Evaluation: the policy alone now drives x to the origin.
        for start in [0.8f32, -0.8] {
            let mut x = start;
            for _ in 0..30 {
                let a = agent.act(&[x], Mode::Eval).unwrap();
                x = toy_next(x, &a);
            }
            assert!(
                x.abs() < 0.15,
                "{encoder:?}: from {start} the policy ends at {x}"
            );
        }
    }
}
