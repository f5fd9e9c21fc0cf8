//! Speed of the teaching step (goals from `docs/algorithms.md`, "Speed goals"):
//! - D-COACH feedback step, policy 4-16-16-2, 1 immediate + 1 batch update of 32: ≤ 5 µs;
//! - TIPS encoding, LunarLanderContinuous sizes (500 candidates, FDM 10-64-64-8): ≤ 50 µs;
//! - the QP encoding: ≤ 30 µs;
//! - sampling vs QP: achieved internal cost and time on a trained model (printed).
//!
//! Criterion measures wall time; each workload also prints its median thread CPU time
//! (`CLOCK_THREAD_CPUTIME_ID`), which is what counts on a machine shared with other jobs.
//!
//! `cargo bench -p iil-core --bench algorithms`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use iil_core::config::LearnerConfig;
use iil_core::tips::{
    ActionEncoder, Candidates, CorrectionReference, Deviation, DynamicsConfig, EncodeRequest,
    EncoderConfig, ForwardDynamics, ObsComponents, QpConfig, QpEncoder, SamplingEncoder,
};
use iil_core::{
    Action, ActionCorrection, ActionSpace, Agent, DCoach, DCoachConfig, ExperienceBuffer, Feedback,
    Moment, Tips, TipsConfig,
};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

#[path = "support/cpu_time.rs"]
mod cpu_time;
use cpu_time::thread_cpu_ns;

/// Prints the median over 30 rounds of the mean thread CPU time of `iters` calls of `f`.
fn print_cpu_time(name: &str, iters: usize, mut f: impl FnMut()) {
    let mut rounds: Vec<f64> = (0..30)
        .map(|_| {
            let start = thread_cpu_ns();
            (0..iters).for_each(|_| f());
            (thread_cpu_ns() - start) as f64 * 1e-3 / iters as f64
        })
        .collect();
    rounds.sort_by(f64::total_cmp);
    println!("{name}: thread CPU time {:.2} µs (median)", rounds[15]);
}

/// A pool of random steps (observation, proposed action, correction), taken in turn, so that
/// the policy keeps learning (a constant label would drive the gradients to subnormal floats
/// and time something no run does).
struct StepPool {
    steps: Vec<([f32; 4], Action, Feedback)>,
    next: usize,
}

impl StepPool {
    fn new(rng: &mut Pcg64) -> Self {
        let mut unit = || rng.random_range(-1.0f32..1.0);
        let steps = (0..256)
            .map(|_| {
                let obs = [unit(), unit(), unit(), unit()];
                let action = Action::Continuous(vec![unit(), unit()]);
                let h = vec![Some(unit().signum()), Some(unit().signum())];
                let feedback = Feedback::Action(ActionCorrection::Shift { h });
                (obs, action, feedback)
            })
            .collect();
        StepPool { steps, next: 0 }
    }

    fn feed(&mut self, agent: &mut DCoach) -> iil_core::FeedbackReport {
        let (obs, action, feedback) = &self.steps[self.next];
        self.next = (self.next + 1) % self.steps.len();
        agent.feedback(Moment { obs, action }, feedback).unwrap()
    }
}

fn dcoach_feedback_step(c: &mut Criterion) {
    let space = ActionSpace::uniform_box(2, -1.0, 1.0);
    let config = DCoachConfig {
        error_constant: 0.5,
        learner: LearnerConfig::new(&[16, 16], 32),
    };
    let mut agent = DCoach::new(4, space, config, 0).unwrap();
    let mut pool = StepPool::new(&mut Pcg64::seed_from_u64(1));
    // Fill B beyond N so that every step makes its batch update.
    for _ in 0..64 {
        pool.feed(&mut agent);
    }
    print_cpu_time("dcoach_feedback_step_4-16-16-2_batch32", 200, || {
        black_box(pool.feed(&mut agent));
    });
    c.bench_function("dcoach_feedback_step_4-16-16-2_batch32", |b| {
        b.iter(|| {
            let report = pool.feed(&mut agent);
            assert_eq!((report.updates.immediate, report.updates.batch), (1, 1));
            black_box(report)
        })
    });
}

/// LunarLanderContinuous' FDM (its TIPS preset's): 64-64, minibatches of 32, 20000 random-policy
/// transitions.
fn llc_dynamics() -> DynamicsConfig {
    DynamicsConfig::new(&[64, 64], 32, 20_000)
}

/// LunarLanderContinuous' TIPS preset (e 0.15 on (v_y, ω), policy 32-32, N 32) with `encoder`, on
/// 8-D observations, φ = (v_y, ω).
fn llc_tips(encoder: EncoderConfig) -> Tips {
    let config = TipsConfig {
        error_constant: vec![0.15; 2],
        learner: LearnerConfig::new(&[32, 32], 32),
        dynamics: llc_dynamics(),
        encoder,
        reference: CorrectionReference::Current,
    };
    Tips::new(
        8,
        ActionSpace::uniform_box(2, -1.0, 1.0),
        Box::new(ObsComponents(vec![3, 5])),
        config,
        0,
    )
    .unwrap()
}

fn qp_config(deviation: Deviation, relinearisations: usize) -> QpConfig {
    QpConfig {
        deviation,
        regularisation: 1e-3,
        relinearisations,
        low: vec![-1.0; 2],
        high: vec![1.0; 2],
    }
}

fn tips_encoding(c: &mut Criterion) {
    let obs = [0.1, 0.8, -0.2, -0.3, 0.05, 0.1, 0.0, 0.0];
    let action = Action::Continuous(vec![0.2, -0.1]);
    let feedback = Feedback::State(vec![Some(1.0), Some(-1.0)]);
    let sampling = EncoderConfig::Sampling {
        candidates: Candidates::UniformBox {
            n: 500,
            low: vec![-1.0; 2],
            high: vec![1.0; 2],
        },
    };
    for (name, encoder) in [
        ("tips_encoding_llc_sampling_500", sampling),
        (
            "tips_encoding_llc_qp",
            EncoderConfig::Qp(qp_config(Deviation::Squared, 0)),
        ),
        (
            "tips_encoding_llc_qp_absolute",
            EncoderConfig::Qp(qp_config(Deviation::Absolute, 0)),
        ),
    ] {
        let mut agent = llc_tips(encoder);
        let mut encode = || {
            let at = Moment {
                obs: &obs,
                action: &action,
            };
            black_box(agent.label(at, &feedback).unwrap())
        };
        print_cpu_time(name, 50, || {
            encode();
        });
        c.bench_function(name, |b| b.iter(&mut encode));
    }
}

/// A smooth nonlinear 8-D system with a 2-D action, for a trained FDM:
/// s' = s + 0.05·(tanh(M s) + B a + C a²).
struct System {
    m: Vec<f32>,
    b: Vec<f32>,
    c: Vec<f32>,
}

impl System {
    fn new(rng: &mut Pcg64) -> Self {
        let mut r = |n: usize| {
            (0..n)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect::<Vec<f32>>()
        };
        System {
            m: r(64),
            b: r(16),
            c: r(16),
        }
    }

    fn next(&self, s: &[f32], a: &[f32]) -> Vec<f32> {
        (0..8)
            .map(|i| {
                let ms: f32 = (0..8).map(|j| self.m[i * 8 + j] * s[j]).sum();
                let ba: f32 = (0..2)
                    .map(|j| self.b[i * 2 + j] * a[j] + self.c[i * 2 + j] * a[j] * a[j])
                    .sum();
                s[i] + 0.05 * (ms.tanh() + ba)
            })
            .collect()
    }
}

fn encoder_comparison(_: &mut Criterion) {
    let mut rng = Pcg64::seed_from_u64(2);
    let system = System::new(&mut rng);
    let mut e = ExperienceBuffer::new(8, 2, 20_000);
    for _ in 0..20_000 {
        let s: Vec<f32> = (0..8).map(|_| rng.random_range(-1.0..1.0)).collect();
        let a: Vec<f32> = (0..2).map(|_| rng.random_range(-1.0..1.0)).collect();
        e.push(&s, &a, &system.next(&s, &a));
    }
    let config = llc_dynamics();
    let mut fdm = ForwardDynamics::new(8, 2, &config, &mut rng).unwrap();
    fdm.normalise_from(&e);
    fdm.train(&e, 5000, 32, &mut rng);
    let space = ActionSpace::uniform_box(2, -1.0, 1.0);
    let phi = ObsComponents(vec![3, 5]);
    let mut encoders: Vec<(&str, Box<dyn ActionEncoder>)> = vec![
        (
            "sampling 500",
            Box::new(SamplingEncoder::new(Candidates::UniformBox {
                n: 500,
                low: vec![-1.0; 2],
                high: vec![1.0; 2],
            })),
        ),
        (
            "QP squared",
            Box::new(QpEncoder::new(qp_config(Deviation::Squared, 0))),
        ),
        (
            "QP squared, 2 re-lin.",
            Box::new(QpEncoder::new(qp_config(Deviation::Squared, 2))),
        ),
        (
            "QP absolute",
            Box::new(QpEncoder::new(qp_config(Deviation::Absolute, 0))),
        ),
        (
            "QP absolute, 2 re-lin.",
            Box::new(QpEncoder::new(qp_config(Deviation::Absolute, 2))),
        ),
    ];
    let problems: Vec<(Vec<f32>, [Option<f32>; 2])> = (0..300)
        .map(|_| {
            let s: Vec<f32> = (0..8).map(|_| rng.random_range(-1.0..1.0)).collect();
            let h = [
                rng.random_range(-1..=1) as f32,
                rng.random_range(-1..=1) as f32,
            ];
            let desired = [
                Some(s[3] + 0.15 * h[0]),
                if h[1] == 0.0 && h[0] != 0.0 {
                    None
                } else {
                    Some(s[5] + 0.15 * h[1])
                },
            ];
            (s, desired)
        })
        .collect();
    println!(
        "encoder comparison on a trained 10-64-64-8 FDM, {} corrections (internal L1 cost under the model):",
        problems.len()
    );
    for (name, encoder) in encoders.iter_mut() {
        let (mut cost, mut true_cost) = (0.0f64, 0.0f64);
        let start = thread_cpu_ns();
        for (s, desired) in &problems {
            let request = EncodeRequest {
                state: s,
                desired,
                proposed: &Action::Continuous(vec![0.0, 0.0]),
                space: &space,
            };
            let got = encoder.encode(request, &mut fdm, &phi, &mut rng).unwrap();
            cost += got.cost as f64;
            let Action::Continuous(a) = &got.action else {
                unreachable!("box actions are continuous")
            };
            let next = system.next(s, a);
            true_cost += desired
                .iter()
                .zip([3, 5])
                .filter_map(|(d, k)| d.map(|d| (next[k] - d).abs() as f64))
                .sum::<f64>();
        }
        let per = (thread_cpu_ns() - start) as f64 * 1e-3 / problems.len() as f64;
        let n = problems.len() as f64;
        println!(
            "  {name:<26} mean cost {:.5} (true system {:.5}), {per:.1} µs CPU per encoding",
            cost / n,
            true_cost / n
        );
    }
}

criterion_group!(
    benches,
    dcoach_feedback_step,
    tips_encoding,
    encoder_comparison
);
criterion_main!(benches);
