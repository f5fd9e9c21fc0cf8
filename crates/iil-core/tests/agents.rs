//! Every algorithm through the one `Agent` interface: save → load continues bit for bit,
//! the same seed gives the same run, checkpoints refuse the wrong agent, HG-DAgger and BC
//! learn from interventions.

mod common;

use common::{StepOutcome, step, values};
use iil_core::config::{AdamConfig, LearnerConfig, NetworkConfig};
use iil_core::tips::{
    Candidates, CorrectionReference, DynamicsConfig, EncoderConfig, ObsComponents, QpConfig,
};
use iil_core::{
    Action, ActionCorrection, ActionSpace, Agent, Bc, BcConfig, DCoach, DCoachConfig, Exploration,
    Feedback, HgDagger, HgDaggerConfig, Mode, Tips, TipsConfig, Transition, Updates,
};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    DCoach,
    /// D-COACH with minibatches balanced over the pairs' groups (the episode's, below) and
    /// evaluation on a moving average of the weights.
    DCoachOptions,
    TipsSampling,
    TipsQp,
    HgDagger,
    Bc,
}

const KINDS: [Kind; 6] = [
    Kind::DCoach,
    Kind::DCoachOptions,
    Kind::TipsSampling,
    Kind::TipsQp,
    Kind::HgDagger,
    Kind::Bc,
];

fn space() -> ActionSpace {
    ActionSpace::uniform_box(2, -1.0, 1.0)
}

fn learner() -> LearnerConfig {
    let mut l = LearnerConfig::new(&[16, 16], 8);
    l.update_interval = 4;
    l.exploration = Exploration::Gaussian { sigma: 0.2 };
    l
}

fn make(kind: Kind, seed: u64) -> Box<dyn Agent> {
    let tips_config = |encoder| TipsConfig {
        error_constant: vec![0.1, 0.2],
        learner: learner(),
        dynamics: DynamicsConfig {
            network: NetworkConfig::new(&[16, 16]),
            optimizer: AdamConfig::default(),
            buffer_capacity: 500,
            batch_size: 16,
            pretraining_steps: 40,
            pretraining_iterations: 30,
            episode_iterations: 5,
            ignored_components: vec![1],
        },
        encoder,
        reference: CorrectionReference::Current,
    };
    let tips = |encoder| -> Box<dyn Agent> {
        Box::new(
            Tips::new(
                3,
                space(),
                Box::new(ObsComponents(vec![0, 2])),
                tips_config(encoder),
                seed,
            )
            .unwrap(),
        )
    };
    match kind {
        Kind::DCoach => Box::new(
            DCoach::new(
                3,
                space(),
                DCoachConfig {
                    error_constant: 0.3,
                    learner: learner(),
                },
                seed,
            )
            .unwrap(),
        ),
        Kind::DCoachOptions => Box::new(
            DCoach::new(
                3,
                space(),
                DCoachConfig {
                    error_constant: 0.3,
                    learner: LearnerConfig {
                        balance_groups: true,
                        average_decay: Some(0.9),
                        ..learner()
                    },
                },
                seed,
            )
            .unwrap(),
        ),
        Kind::TipsSampling => tips(EncoderConfig::Sampling {
            candidates: Candidates::UniformBox {
                n: 30,
                low: vec![-1.0; 2],
                high: vec![1.0; 2],
            },
        }),
        Kind::TipsQp => tips(EncoderConfig::Qp(QpConfig {
            deviation: iil_core::tips::Deviation::Absolute,
            regularisation: 0.01,
            relinearisations: 1,
            low: vec![-1.0; 2],
            high: vec![1.0; 2],
        })),
        Kind::HgDagger => {
            Box::new(HgDagger::new(3, space(), HgDaggerConfig::new(&[16, 16], 8), seed).unwrap())
        }
        Kind::Bc => Box::new(Bc::new(3, space(), BcConfig::new(&[16, 16], 8), seed).unwrap()),
    }
}

/// A small deterministic world: s' = clip(s + 0.1·(a0, a1, a0 − a1)).
fn world(s: &[f32], a: &Action) -> Vec<f32> {
    let a = values(a);
    [a[0], a[1], a[0] - a[1]]
        .iter()
        .zip(s)
        .map(|(d, x)| (x + 0.1 * d).clamp(-1.0, 1.0))
        .collect()
}

/// The teacher wants a*(s) = (−s0, s1 − s2); it corrects on two steps of three.
fn teacher(kind: Kind, t: usize, s: &[f32], a: &Action) -> Option<Feedback> {
    if t.is_multiple_of(3) {
        return None;
    }
    let want = [-s[0], (s[1] - s[2]).clamp(-1.0, 1.0)];
    let a = values(a);
    Some(match kind {
        Kind::DCoach | Kind::DCoachOptions => Feedback::Action(ActionCorrection::Shift {
            h: vec![
                Some((want[0] - a[0]).signum()),
                Some((want[1] - a[1]).signum()),
            ],
        }),
        Kind::TipsSampling | Kind::TipsQp => Feedback::State(vec![
            Some(-s[0].signum()),
            t.is_multiple_of(2).then_some(1.0),
        ]),
        Kind::HgDagger | Kind::Bc => Feedback::Intervention(Action::Continuous(want.to_vec())),
    })
}

/// Everything observable about a run: executed actions, reports and interval updates.
#[derive(Debug, PartialEq)]
struct Trace(Vec<(Action, Action, Option<iil_core::FeedbackReport>, Updates)>);

/// Pre-training (if wanted), then `steps` steps from step `start` with episodes of 10 steps.
fn run(agent: &mut dyn Agent, kind: Kind, start: usize, steps: usize) -> Trace {
    let mut trace = Vec::new();
    if start == 0 {
        let mut s = vec![0.5, -0.5, 0.0];
        for _ in 0..agent.pretraining_steps() {
            let a = agent.act(&s, Mode::Random).unwrap();
            let next = world(&s, &a);
            if let Some(u) = agent
                .pretrain(Transition {
                    obs: &s,
                    action: &a,
                    next_obs: &next,
                })
                .unwrap()
            {
                trace.push((a.clone(), a.clone(), None, u));
            }
            s = next;
        }
    }
    let mut s = start_state(start);
    for t in start..start + steps {
        if t % 10 == 0 {
            agent.set_group((t / 10 % 3) as u16);
        }
        let StepOutcome {
            proposed,
            executed,
            report,
            interval,
        } = step(agent, &s, |a| world(&s, a), |a| teacher(kind, t, &s, a)).unwrap();
        s = world(&s, &executed);
        trace.push((proposed, executed, report, interval));
        if t % 10 == 9 {
            let u = agent.end_episode().unwrap();
            trace.push((Action::Discrete(0), Action::Discrete(0), None, u));
            s = start_state(t + 1);
        }
    }
    for probe in [[0.3f32, -0.2, 0.9], [-0.7, 0.1, 0.0]] {
        let a = agent.act(&probe, Mode::Eval).unwrap();
        trace.push((a.clone(), a, None, Updates::default()));
    }
    Trace(trace)
}

fn start_state(t: usize) -> Vec<f32> {
    let k = (t / 10) as f32;
    vec![(0.37 * k).sin(), (0.71 * k).cos(), 0.2]
}

#[test]
fn save_then_load_continues_bit_for_bit() {
    for kind in KINDS {
        let mut a = make(kind, 11);
        run(a.as_mut(), kind, 0, 35);
        let checkpoint = a.save().unwrap();
        let mut b = make(kind, 99);
        b.load(&checkpoint).unwrap();
        let (ta, tb) = (run(a.as_mut(), kind, 35, 40), run(b.as_mut(), kind, 35, 40));
        assert_eq!(ta, tb, "{kind:?}: continued runs differ");
        let learned =
            |(_, _, r, u): &(Action, Action, Option<iil_core::FeedbackReport>, Updates)| {
                u.policy_updates() > 0 || r.as_ref().is_some_and(|r| r.updates.policy_updates() > 0)
            };
        assert!(
            ta.0.iter().any(learned),
            "{kind:?}: the continued run never learned"
        );
    }
}

/// The moving average with decay 0 is the policy itself: the same run as without one; with
/// decay 0.9 the evaluated actions differ and the taught ones do not.
#[test]
fn a_weight_average_of_decay_zero_is_the_policy() {
    let dcoach = |average_decay| -> Box<dyn Agent> {
        let learner = LearnerConfig {
            average_decay,
            ..learner()
        };
        let config = DCoachConfig {
            error_constant: 0.3,
            learner,
        };
        Box::new(DCoach::new(3, space(), config, 7).unwrap())
    };
    let plain = run(dcoach(None).as_mut(), Kind::DCoach, 0, 30);
    assert_eq!(run(dcoach(Some(0.0)).as_mut(), Kind::DCoach, 0, 30), plain);
    let averaged = run(dcoach(Some(0.9)).as_mut(), Kind::DCoach, 0, 30);
    let n = plain.0.len();
    assert_eq!(
        averaged.0[..n - 2],
        plain.0[..n - 2],
        "taught steps act with π"
    );
    assert_ne!(
        averaged.0[n - 2..],
        plain.0[n - 2..],
        "the probes act with the average"
    );
}

#[test]
fn same_seed_same_run_and_different_seed_different_run() {
    for kind in KINDS {
        let (mut a, mut b, mut c) = (make(kind, 5), make(kind, 5), make(kind, 6));
        let (ta, tb, tc) = (
            run(a.as_mut(), kind, 0, 30),
            run(b.as_mut(), kind, 0, 30),
            run(c.as_mut(), kind, 0, 30),
        );
        assert_eq!(ta, tb, "{kind:?}: same seed, different runs");
        assert_ne!(ta, tc, "{kind:?}: different seeds, same run");
    }
}

#[test]
fn a_checkpoint_refuses_another_algorithm_or_config() {
    let dcoach = make(Kind::DCoach, 1).save().unwrap();
    let err = make(Kind::TipsSampling, 1).load(&dcoach).unwrap_err();
    assert!(err.to_string().contains("d-coach"), "{err}");
    let mut other = DCoach::new(
        3,
        space(),
        DCoachConfig {
            error_constant: 0.4,
            learner: learner(),
        },
        1,
    )
    .unwrap();
    let err = other.load(&dcoach).unwrap_err();
    assert!(err.to_string().contains("identity"), "{err}");
    assert!(make(Kind::Bc, 1).load(b"not a checkpoint").is_err());
}

#[test]
fn hg_dagger_stores_interventions_only_and_fits_on_schedule() {
    let mut agent = HgDagger::new(3, space(), HgDaggerConfig::new(&[16, 16], 4), 3).unwrap();
    let mut s = vec![0.1, 0.2, 0.3];
    for t in 0..24usize {
        let out = step(
            &mut agent,
            &s,
            |a| world(&s, a),
            |a| teacher(Kind::HgDagger, t, &s, a),
        )
        .unwrap();
        if let Some(r) = &out.report {
            assert_eq!(
                r.updates.policy_updates(),
                0,
                "plain HG-DAgger does not update on an intervention"
            );
            assert_eq!(out.executed, r.label.action, "the intervention is executed");
        }
        // b = 10: one minibatch update at t = 10, 20 (1-based), once D holds N = 4 pairs.
        assert_eq!(
            out.interval.batch,
            usize::from((t + 1) % 10 == 0),
            "step {t}"
        );
        s = world(&s, &out.executed);
    }
    assert_eq!(
        agent.learner().demos().len(),
        16,
        "two of three steps were interventions"
    );
    assert_eq!(agent.end_episode().unwrap().batch, 100);
}

#[test]
fn bc_fits_fixed_demonstrations() {
    let mut agent = Bc::new(3, space(), BcConfig::new(&[32, 32], 32), 4).unwrap();
    let expert = |s: &[f32]| {
        vec![
            (-s[0]).clamp(-1.0, 1.0),
            (0.5 * (s[1] - s[2])).clamp(-1.0, 1.0),
        ]
    };
    for i in 0..1000 {
        let s: Vec<f32> = (0..3)
            .map(|k| ((i * (k + 3) * 7919) % 2001) as f32 / 1000.0 - 1.0)
            .collect();
        agent
            .add_demonstration(&s, &Action::Continuous(expert(&s)))
            .unwrap();
    }
    for _ in 0..8 {
        let updates = agent.fit();
        assert_eq!(updates.batch, 10 * 1000usize.div_ceil(32));
    }
    for probe in [[0.3f32, -0.2, 0.5], [-0.6, 0.4, 0.1], [0.0, 0.0, 0.0]] {
        let a = agent.act(&probe, Mode::Eval).unwrap();
        let err = values(&a)
            .iter()
            .zip(expert(&probe))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f32, f32::max);
        assert!(err < 0.1, "BC at {probe:?}: {a:?} vs {:?}", expert(&probe));
    }
}
