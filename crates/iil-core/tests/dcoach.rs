//! D-COACH as thesis Table 3.1: labels, update counts, the b-interval schedule, convergence.

mod common;

use common::{step, values};
use iil_core::config::LearnerConfig;
use iil_core::{
    Action, ActionCorrection, ActionSpace, Agent, DCoach, DCoachConfig, Feedback, Mode,
};

fn shift(h: f32) -> Feedback {
    Feedback::Action(ActionCorrection::Shift { h: vec![Some(h)] })
}

fn config(n_imm: usize, n_batch: usize, n_interval: usize, batch: usize, b: usize) -> DCoachConfig {
    let mut learner = LearnerConfig::new(&[16, 16], batch);
    (
        learner.immediate_updates,
        learner.batch_updates,
        learner.interval_updates,
        learner.update_interval,
    ) = (n_imm, n_batch, n_interval, b);
    DCoachConfig {
        error_constant: 0.5,
        learner,
    }
}

#[test]
fn one_feedback_gives_the_table_label_and_update_counts() {
    let space = ActionSpace::uniform_box(1, -1.0, 1.0);
    let mut agent = DCoach::new(2, space, config(3, 2, 1, 4, 1000), 1).unwrap();
    let obs = [0.3, -0.2];
    for k in 0..6 {
        let out = step(&mut agent, &obs, |_| obs.to_vec(), |_| Some(shift(1.0))).unwrap();
        let report = out.report.unwrap();
        // Lines 8–9: a_target = a_t + e·h (clipped to the box); it is executed.
        let want = (values(&out.proposed)[0] + 0.5).min(1.0);
        assert_eq!(values(&report.label.action), &[want]);
        assert_eq!(out.executed, report.label.action);
        // Line 10: n_immediate updates; line 11: n_batch minibatch updates once B holds N = 4
        // pairs (B is appended after the updates, line 12).
        assert_eq!(report.updates.immediate, 3);
        assert_eq!(
            report.updates.batch,
            if k >= 4 { 2 } else { 0 },
            "feedback {k}"
        );
        assert!(report.updates.policy_loss.is_some());
        assert_eq!(agent.learner().demos().len(), k + 1);
    }
    // The stored label is the network target of a_target (tanh units = action units here).
    let (s, l) = agent.learner().demos().get(0);
    assert_eq!(s, &obs);
    assert!(l[0] > 0.0 && l[0] <= 1.0);
}

#[test]
fn feedback_batch_updates_halve_every_half_life_pairs_in_the_buffer() {
    let space = ActionSpace::uniform_box(1, -1.0, 1.0);
    let mut c = config(1, 16, 1, 1, 1000);
    c.learner.batch_updates_half_life = Some(2);
    let mut agent = DCoach::new(2, space, c, 1).unwrap();
    let obs = [0.3, -0.2];
    let mut batch = Vec::new();
    for _ in 0..12 {
        let out = step(&mut agent, &obs, |_| obs.to_vec(), |_| Some(shift(1.0))).unwrap();
        batch.push(out.report.unwrap().updates.batch);
    }
    // |D| before the k-th feedback is k (N = 1): round(16 · 0.5^(k/2)), at least 1; none
    // while D is empty.
    assert_eq!(batch, [0, 11, 8, 6, 4, 3, 2, 1, 1, 1, 1, 1]);
    let mut zero = config(1, 16, 1, 1, 1000);
    zero.learner.batch_updates_half_life = Some(0);
    let err = DCoach::new(2, ActionSpace::uniform_box(1, -1.0, 1.0), zero, 1).unwrap_err();
    assert!(err.to_string().contains("batch_updates_half_life"), "{err}");
}

#[test]
fn an_update_moves_the_policy_towards_the_label() {
    let space = ActionSpace::uniform_box(1, -1.0, 1.0);
    let mut agent = DCoach::new(2, space, config(1, 1, 1, 4, 10), 2).unwrap();
    let obs = [0.5, 0.5];
    let before = values(&agent.act(&obs, Mode::Eval).unwrap())[0];
    let out = step(&mut agent, &obs, |_| obs.to_vec(), |_| Some(shift(-1.0))).unwrap();
    let after = values(&agent.act(&obs, Mode::Eval).unwrap())[0];
    let target = values(&out.report.unwrap().label.action)[0];
    assert!(
        (after - target).abs() < (before - target).abs(),
        "{before} → {after}, target {target}"
    );
}

#[test]
fn batch_updates_run_every_b_steps_once_the_buffer_holds_n() {
    let space = ActionSpace::uniform_box(1, -1.0, 1.0);
    let mut agent = DCoach::new(1, space, config(1, 1, 2, 3, 5), 3).unwrap();
    let mut seen = Vec::new();
    for t in 1..=23u64 {
        let obs = [t as f32 / 23.0];
        // Feedback on the first three steps fills B to N = 3.
        let out = step(
            &mut agent,
            &obs,
            |_| obs.to_vec(),
            |_| (t <= 3).then(|| shift(1.0)),
        )
        .unwrap();
        if out.interval.batch > 0 {
            assert_eq!(out.interval.batch, 2);
            seen.push(t);
        }
    }
    assert_eq!(seen, vec![5, 10, 15, 20]);
    assert_eq!(agent.steps(), 23);
}

#[test]
fn no_interval_update_before_the_buffer_holds_n() {
    let space = ActionSpace::uniform_box(1, -1.0, 1.0);
    let mut agent = DCoach::new(1, space, config(1, 1, 1, 8, 2), 3).unwrap();
    for t in 1..=10 {
        let out = step(
            &mut agent,
            &[0.0],
            |_| vec![0.0],
            |_| (t % 3 == 0).then(|| shift(1.0)),
        )
        .unwrap();
        assert_eq!(out.interval.batch, 0);
    }
}

#[test]
fn discrete_variant_learns_one_hot_labels() {
    let space = ActionSpace::Discrete { n: 3 };
    let mut cfg = config(1, 1, 1, 4, 10);
    cfg.learner.optimizer.lr = 1e-2;
    let mut agent = DCoach::new(2, space, cfg, 4).unwrap();
    let obs = [1.0, -1.0];
    let label = Feedback::Action(ActionCorrection::Discrete { action: 2 });
    let out = step(&mut agent, &obs, |_| obs.to_vec(), |_| Some(label.clone())).unwrap();
    assert_eq!(out.executed, Action::Discrete(2));
    assert_eq!(agent.learner().demos().get(0).1, &[0.0, 0.0, 1.0]);
    for _ in 0..50 {
        step(&mut agent, &obs, |_| obs.to_vec(), |_| Some(label.clone())).unwrap();
    }
    assert_eq!(agent.act(&obs, Mode::Eval).unwrap(), Action::Discrete(2));
}

#[test]
fn wrong_feedback_kind_is_an_error() {
    let space = ActionSpace::uniform_box(1, -1.0, 1.0);
    let mut agent = DCoach::new(1, space, config(1, 1, 1, 4, 10), 5).unwrap();
    let err = step(
        &mut agent,
        &[0.0],
        |_| vec![0.0],
        |_| Some(Feedback::State(vec![Some(1.0)])),
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("state-space"), "{err}");
}

/// A synthetic teacher on a 1-D task: the teacher wants a*(x) = −0.6·x and presses the key
/// towards it whenever the executed action is off by more than 0.05 (thesis-style binary
/// corrections with e = 0.2). The policy ends within 0.1 of the teacher everywhere.
#[test]
fn synthetic_teacher_on_a_toy_task_is_imitated() {
    let space = ActionSpace::uniform_box(1, -1.0, 1.0);
    let mut cfg = config(1, 1, 1, 16, 10);
    cfg.error_constant = 0.2;
    let mut agent = DCoach::new(1, space, cfg, 6).unwrap();
    let teacher = |x: f32| -0.6 * x;
    let mut x = 0.9f32;
    for t in 0..3000 {
        let next = ((t * 7919) % 2001) as f32 / 1000.0 - 1.0;
        step(
            &mut agent,
            &[x],
            |_| vec![next],
            |a| {
                let err = teacher(x) - values(a)[0];
                (err.abs() > 0.05).then(|| shift(err.signum()))
            },
        )
        .unwrap();
        x = next;
    }
    let worst = (-10..=10)
        .map(|i| i as f32 / 10.0)
        .map(|x| (values(&agent.act(&[x], Mode::Eval).unwrap())[0] - teacher(x)).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 0.1, "largest deviation from the teacher {worst}");
}

#[test]
fn gaussian_exploration_samples_in_training_and_not_in_evaluation() {
    let space = ActionSpace::uniform_box(1, -1.0, 1.0);
    let mut cfg = config(1, 1, 1, 4, 10);
    cfg.learner.exploration = iil_core::Exploration::Gaussian { sigma: 0.2 };
    let mut agent = DCoach::new(1, space, cfg, 7).unwrap();
    let eval: Vec<_> = (0..5)
        .map(|_| agent.act(&[0.1], Mode::Eval).unwrap())
        .collect();
    assert!(eval.windows(2).all(|w| w[0] == w[1]));
    let train: Vec<_> = (0..5)
        .map(|_| agent.act(&[0.1], Mode::Train).unwrap())
        .collect();
    assert!(train.windows(2).all(|w| w[0] != w[1]));
}

/// Image observations (HWC, flattened) through a CNN policy: it refuses observations of another
/// size, and a small CNN learns one-hot labels that depend on where a bright square is.
#[test]
fn cnn_policy_learns_from_image_feedback() {
    let mut cfg = config(1, 1, 1, 8, 10);
    cfg.learner.optimizer.lr = 3e-3;
    cfg.learner.policy.hidden = vec![16];
    cfg.learner.policy.image = Some(iil_core::config::ImageEncoder::new(
        8,
        8,
        3,
        vec![iil_core::nn::ConvSpec {
            out_channels: 4,
            kernel: 3,
            stride: 2,
            padding: 1,
        }],
    ));
    let err = DCoach::new(10, ActionSpace::Discrete { n: 2 }, cfg.clone(), 0).unwrap_err();
    assert!(err.to_string().contains("policy.image"), "{err}");
    let mut agent = DCoach::new(8 * 8 * 3, ActionSpace::Discrete { n: 2 }, cfg, 8).unwrap();
    // A bright 3×3 square on the left (label 0) or on the right (label 1).
    let image = |right: bool| {
        let mut px = vec![0.0f32; 8 * 8 * 3];
        for y in 2..5 {
            for x in 0..3 {
                let x = if right { 7 - x } else { x };
                px[(y * 8 + x) * 3..(y * 8 + x) * 3 + 3].fill(1.0);
            }
        }
        px
    };
    for t in 0..120 {
        let obs = image(t % 2 == 1);
        let label = Feedback::Action(ActionCorrection::Discrete { action: t % 2 });
        step(&mut agent, &obs, |_| obs.clone(), |_| Some(label)).unwrap();
    }
    assert_eq!(
        agent.act(&image(false), Mode::Eval).unwrap(),
        Action::Discrete(0)
    );
    assert_eq!(
        agent.act(&image(true), Mode::Eval).unwrap(),
        Action::Discrete(1)
    );
}
