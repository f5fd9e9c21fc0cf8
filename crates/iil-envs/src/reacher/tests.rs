use super::*;
use crate::{EnvError, make};

fn options(json: &str) -> Options {
    serde_json::from_str(json).unwrap()
}

fn vector(obs: &Observation) -> Vec<f32> {
    obs.as_vector().unwrap().to_vec()
}

fn act(a: [f32; 2]) -> Action {
    Action::Continuous(a.to_vec())
}

/// Runs `actions` from `reset(seed)` and returns every observation and reward.
fn rollout(env: &mut dyn Env, seed: u64, actions: &[[f32; 2]]) -> Vec<(Vec<f32>, f64)> {
    let mut out = vec![(vector(&env.reset(Some(seed), None).unwrap()), 0.0)];
    for &a in actions {
        let step = env.step(&act(a)).unwrap();
        out.push((vector(&step.obs), step.reward));
    }
    out
}

fn wavy_actions(n: usize) -> Vec<[f32; 2]> {
    (0..n)
        .map(|i| [(i as f32 * 0.7).sin(), (i as f32 * 0.3).cos() * 0.5])
        .collect()
}

#[test]
fn observation_is_laid_out_as_reacher_v5() {
    let mut env = make(REACHER_ID, &Options::new()).unwrap();
    env.reset(Some(3), None).unwrap();
    let obs = vector(&env.step(&act([0.3, -0.2])).unwrap().obs);
    let s = env.state();
    let (q, qd, goal, tip) = ([s[0], s[1]], [s[2], s[3]], [s[4], s[5]], [s[6], s[7]]);
    let expected = [
        q[0].cos(),
        q[1].cos(),
        q[0].sin(),
        q[1].sin(),
        goal[0],
        goal[1],
        qd[0],
        qd[1],
        tip[0] - goal[0],
        tip[1] - goal[1],
    ];
    for (o, e) in obs.iter().zip(expected) {
        assert!((o - e).abs() < 1e-6, "{obs:?} vs {expected:?}");
    }
    let ft = fingertip([s[0] as f64, s[1] as f64]);
    assert!((ft[0] as f32 - tip[0]).abs() < 1e-6 && (ft[1] as f32 - tip[1]).abs() < 1e-6);
}

#[test]
fn fixed_goal_variant_hides_a_fixed_goal() {
    let mut env = make(REACHER_FIXED_GOAL_ID, &Options::new()).unwrap();
    for seed in 0..5 {
        let obs = vector(&env.reset(Some(seed), None).unwrap());
        assert_eq!(&env.state()[4..6], &[0.1, 0.1]);
        for i in GOAL_DIMS {
            assert_eq!(obs[i], 0.0, "dim {i} of {obs:?}");
        }
        assert_ne!(obs[0], 0.0);
    }
    // The goal can be shown and moved, for one episode or for good.
    let shown = options(r#"{"hide_goal": false, "goal": [-0.05, 0.12]}"#);
    let obs = vector(&env.reset(Some(0), Some(&shown)).unwrap());
    assert_eq!(&obs[4..6], &[-0.05, 0.12]);
    let obs = vector(&env.reset(Some(0), None).unwrap());
    assert_eq!(&obs[4..6], &[0.0, 0.0]);
    let mut env = make(REACHER_FIXED_GOAL_ID, &options(r#"{"goal": null}"#)).unwrap();
    env.reset(Some(0), None).unwrap();
    assert_ne!(&env.state()[4..6], &[0.1, 0.1]);
}

#[test]
fn reset_draws_gymnasium_distributions() {
    let mut env = make(REACHER_ID, &Options::new()).unwrap();
    let mut goals_far = 0;
    for seed in 0..300 {
        env.reset(Some(seed), None).unwrap();
        let s = env.state();
        assert!(s[0].abs() <= 0.1 && s[1].abs() <= 0.1, "{s:?}");
        assert!(s[2].abs() <= 0.005 && s[3].abs() <= 0.005, "{s:?}");
        let r = s[4].hypot(s[5]);
        assert!(r < 0.2, "{s:?}");
        goals_far += (r > 0.15) as usize;
    }
    // Uniform in the disc: P(r > 0.15) = 1 − 0.75² ≈ 0.44.
    assert!(
        (100..165).contains(&goals_far),
        "{goals_far} of 300 beyond 0.15"
    );
}

#[test]
fn initial_state_options_fix_the_start() {
    let o = options(r#"{"initial_qpos": [0.5, -1.0], "initial_qvel": [2.0, 0.0]}"#);
    let mut env = make(REACHER_ID, &o).unwrap();
    env.reset(Some(9), None).unwrap();
    assert_eq!(&env.state()[..4], &[0.5, -1.0, 2.0, 0.0]);
}

#[test]
fn same_seed_same_trajectory_other_seed_differs() {
    let actions = wavy_actions(50);
    let mut env = make(REACHER_ID, &Options::new()).unwrap();
    let a = rollout(env.as_mut(), 7, &actions);
    let b = rollout(
        make(REACHER_ID, &Options::new()).unwrap().as_mut(),
        7,
        &actions,
    );
    assert_eq!(a, b);
    assert_ne!(a, rollout(env.as_mut(), 8, &actions));
}

#[test]
fn clone_is_a_snapshot() {
    let actions = wavy_actions(20);
    let mut env = make(REACHER_ID, &Options::new()).unwrap();
    env.reset(Some(1), None).unwrap();
    for &a in &actions[..10] {
        env.step(&act(a)).unwrap();
    }
    let mut copy = env.clone();
    copy.step(&act([1.0, 1.0])).unwrap();
    let mut fresh = env.clone();
    for &a in &actions[10..] {
        let x = env.step(&act(a)).unwrap();
        let y = fresh.step(&act(a)).unwrap();
        assert_eq!(x, y);
    }
}

#[test]
fn out_of_range_actions_are_clamped_for_physics_not_for_reward() {
    let mut env = make(REACHER_ID, &Options::new()).unwrap();
    env.reset(Some(2), None).unwrap();
    let mut big = env.clone();
    let a = env.step(&act([1.0, -1.0])).unwrap();
    let b = big.step(&act([3.0, -2.0])).unwrap();
    assert_eq!(a.obs, b.obs);
    assert!((a.reward - b.reward - (13.0 - 2.0)).abs() < 1e-9);
}

#[test]
fn reward_is_distance_plus_squared_action() {
    let mut env = make(REACHER_ID, &Options::new()).unwrap();
    env.reset(Some(4), None).unwrap();
    let step = env.step(&act([0.5, -0.25])).unwrap();
    let s = env.state();
    let dist = ((s[6] - s[4]) as f64).hypot((s[7] - s[5]) as f64);
    assert!((step.reward - (-dist - 0.3125)).abs() < 1e-6, "{step:?}");
    assert_eq!(step.info[1], ("reward_ctrl", -0.3125));
}

#[test]
fn episode_truncates_after_50_steps() {
    let mut env = make(REACHER_ID, &Options::new()).unwrap();
    assert!(matches!(
        env.step(&act([0.0; 2])),
        Err(EnvError::NeedsReset { .. })
    ));
    env.reset(Some(0), None).unwrap();
    for i in 1..=50 {
        let step = env.step(&act([0.1, 0.1])).unwrap();
        assert!(!step.terminated);
        assert_eq!(step.truncated, i == 50);
    }
    assert!(matches!(
        env.step(&act([0.0; 2])),
        Err(EnvError::NeedsReset { .. })
    ));
}

#[test]
fn bad_actions_and_options_are_errors_naming_them() {
    let mut env = make(REACHER_ID, &Options::new()).unwrap();
    env.reset(Some(0), None).unwrap();
    for (action, what) in [
        (Action::Continuous(vec![0.1]), "wrong length"),
        (Action::Continuous(vec![f32::NAN, 0.0]), "NaN"),
        (Action::Continuous(vec![0.0, f32::INFINITY]), "inf"),
        (Action::Discrete(1), "1"),
    ] {
        let e = env.step(&action).unwrap_err().to_string();
        assert!(
            e.contains("Reacher-v5") && e.contains("Box") && e.contains(what),
            "{e}"
        );
    }
    let e = |id, json| make(id, &options(json)).err().unwrap().to_string();
    let msg = e(REACHER_ID, r#"{"gaol": [0.1, 0.1]}"#);
    assert!(msg.contains("Reacher-v5") && msg.contains("gaol"), "{msg}");
    let msg = e(REACHER_FIXED_GOAL_ID, r#"{"goal": [0.3, 0.0]}"#);
    assert!(
        msg.contains("ReacherFixedGoal-v5") && msg.contains("0.3"),
        "{msg}"
    );
    let msg = e(REACHER_ID, r#"{"initial_qpos": [0.0, 3.5]}"#);
    assert!(msg.contains("initial_qpos") && msg.contains("3.5"), "{msg}");
    let bad = options(r#"{"hide_goal": 1}"#);
    assert!(env.reset(None, Some(&bad)).is_err());
}

fn expert_mean_return(id: &str, seeds: u64) -> f64 {
    let mut env = make(id, &Options::new()).unwrap();
    let mut total = 0.0;
    for seed in 0..seeds {
        env.reset(Some(seed), None).unwrap();
        loop {
            let step = env.step(&env.expert()).unwrap();
            total += step.reward;
            if step.done() {
                break;
            }
        }
    }
    total / seeds as f64
}

#[test]
fn expert_solves_both_variants() {
    for id in [REACHER_ID, REACHER_FIXED_GOAL_ID] {
        let mean = expert_mean_return(id, 100);
        println!("{id}: expert mean return over 100 seeds {mean:.3}");
        assert!(mean >= SOLVED_THRESHOLD, "{id}: {mean}");
    }
}

#[test]
fn expert_gets_the_fingertip_onto_the_goal() {
    let mut env = make(REACHER_ID, &Options::new()).unwrap();
    for seed in 0..20 {
        env.reset(Some(seed), None).unwrap();
        for _ in 0..50 {
            env.step(&env.expert()).unwrap();
        }
        let s = env.state();
        let r = s[4].hypot(s[5]);
        let miss = (s[6] - s[4]).hypot(s[7] - s[5]);
        // Goals nearer the base than 0.015 m are out of reach (|q1| would exceed 3).
        assert!(miss < 0.005 || r < 0.015, "seed {seed}: {s:?}");
    }
}

mod bad_input {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn random_actions_never_panic(a in proptest::collection::vec(any::<f32>(), 0..4)) {
            let mut env = make(REACHER_ID, &Options::new()).unwrap();
            env.reset(Some(0), None).unwrap();
            let ok = a.len() == 2 && a.iter().all(|x| x.is_finite());
            prop_assert_eq!(env.step(&Action::Continuous(a)).is_ok(), ok);
        }
    }
}
