//! Episode-level tests: determinism, errors, options, registry, the expert.

use super::*;

#[test]
fn same_seed_same_trajectory_and_clones_continue_identically() {
    let run = |seed: u64| {
        let mut env = lander(true);
        let mut out = vector(&env.reset(Some(seed), None).unwrap());
        for i in 0..100 {
            let a =
                Action::Continuous(vec![(i % 7) as f32 / 3.0 - 1.0, 0.8 - (i % 5) as f32 * 0.4]);
            let s = env.step(&a).unwrap();
            out.extend(vector(&s.obs));
            if s.done() {
                break;
            }
        }
        out
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
    let mut env = lander(false);
    env.reset(Some(8), None).unwrap();
    for _ in 0..50 {
        env.step(&env.expert()).unwrap();
    }
    let mut copy = env.boxed_clone();
    for _ in 0..50 {
        let a = env.expert();
        assert_eq!(env.step(&a).unwrap(), copy.step(&a).unwrap());
    }
}

#[test]
fn bad_actions_and_options_are_errors_naming_the_value() {
    let mut env = lander(true);
    assert!(
        env.step(&Action::Continuous(vec![0.0, 0.0])).is_err(),
        "before reset"
    );
    env.reset(Some(0), None).unwrap();
    for bad in [
        Action::Continuous(vec![0.0]),
        Action::Continuous(vec![f32::NAN, 0.0]),
        Action::Discrete(1),
    ] {
        let e = env.step(&bad).unwrap_err().to_string();
        assert!(
            e.contains("LunarLanderContinuous-v3") && e.contains("Box"),
            "{e}"
        );
    }
    let mut env = lander(false);
    env.reset(Some(0), None).unwrap();
    let e = env.step(&Action::Discrete(4)).unwrap_err().to_string();
    assert!(e.contains("Discrete(4)") && e.contains('4'), "{e}");
    let options = |json: &str| serde_json::from_str::<Options>(json).unwrap();
    for (json, word) in [
        (r#"{"gravity": -13.0}"#, "gravity"),
        (r#"{"gravity": 1.0}"#, "gravity"),
        (r#"{"wind": true}"#, "wind"),
    ] {
        let e = crate::make("LunarLander-v3", &options(json))
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains(word) && e.contains("LunarLander-v3"), "{e}");
        assert!(env.reset(None, Some(&options(json))).is_err());
    }
}

#[test]
fn wind_pushes_the_lander_sideways() {
    let mut calm = lander(false);
    let wind = LanderOptions {
        enable_wind: true,
        wind_power: 20.0,
        ..LanderOptions::default()
    };
    let mut windy = LunarLander::new(false, wind).unwrap();
    calm.reset(Some(2), None).unwrap();
    windy.reset(Some(2), None).unwrap();
    let mut differs = false;
    for _ in 0..30 {
        let a = calm.step(&Action::Discrete(0)).unwrap();
        let b = windy.step(&Action::Discrete(0)).unwrap();
        differs |= a.obs != b.obs;
    }
    assert!(differs);
}

#[test]
fn registry_makes_both_ids() {
    for (id, space) in [
        ("LunarLander-v3", Space::Discrete { n: 4 }),
        ("LunarLanderContinuous-v3", Space::uniform_box(2, -1.0, 1.0)),
    ] {
        let env = crate::make(id, &Options::new()).unwrap();
        assert_eq!(env.spec().action_space, space);
        assert_eq!(env.spec().max_episode_steps, Some(1000));
        assert_eq!(env.spec().solved_threshold, 200.0);
        assert_eq!(env.state().len(), env.spec().state_names.len());
    }
}

/// Runs the expert for one episode from `seed`: (return, steps, last reward).
fn expert_episode(env: &mut LunarLander, seed: u64) -> (f64, usize, f64) {
    env.reset(Some(seed), None).unwrap();
    let (mut total, mut n) = (0.0, 0);
    loop {
        let s = env.step(&env.expert()).unwrap();
        total += s.reward;
        n += 1;
        if s.done() {
            return (total, n, s.reward);
        }
    }
}

/// Gymnasium's heuristic solves both ids here as on Box2D (seeds 0–99; Gymnasium: 252.8 and
/// 280.3, see the module docs), landing at rest rather than running out the clock.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "200 episodes of physics: run with --release"
)]
fn expert_solves_both_ids() {
    for continuous in [false, true] {
        let mut env = lander(continuous);
        let (mut sum, mut len, mut crashed, mut landed) = (0.0, 0, 0, 0);
        for seed in 0..100 {
            let (r, n, last) = expert_episode(&mut env, seed);
            sum += r;
            len += n;
            crashed += usize::from(last == -100.0);
            landed += usize::from(last == 100.0);
        }
        let mean = sum / 100.0;
        println!(
            "expert continuous={continuous}: mean return {mean:.1}, mean length {:.1}, \
             crashes {crashed}, at rest {landed}",
            len as f64 / 100.0
        );
        assert!(mean >= SOLVED_THRESHOLD, "mean return {mean}");
        assert!(landed >= 90, "{landed} at rest");
        assert!(crashed <= 10, "{crashed} crashes");
    }
}
