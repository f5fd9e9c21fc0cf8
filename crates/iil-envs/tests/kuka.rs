//! KukaReach through its public interface: actions, episodes, camera, determinism, errors.

use iil_envs::kuka::{
    KukaExpert, KukaObservation, KukaReach, KukaReachOptions, TARGET_POSITIONS, WORKSPACE,
};
use iil_envs::{Action, Env, EnvError, Image, Observation, Options, Space, make};

fn options(json: &str) -> Options {
    serde_json::from_str(json).unwrap()
}

fn vector_env(continuous: bool) -> KukaReach {
    expert_env(continuous, KukaExpert::LargestError)
}

fn expert_env(continuous: bool, expert: KukaExpert) -> KukaReach {
    let options = KukaReachOptions {
        observation: KukaObservation::Vector,
        expert,
        ..KukaReachOptions::default()
    };
    KukaReach::new(continuous, options).unwrap()
}

fn info(step: &iil_envs::Step, key: &str) -> Option<f64> {
    step.info.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
}

#[test]
fn each_action_moves_the_tip_by_the_step() {
    let mut env = vector_env(false);
    let mut worst: f64 = 0.0;
    for seed in 0..8 {
        for action in 0..6 {
            env.reset(Some(seed), None).unwrap();
            // Start from poses along the way too, not only from rest at the start.
            for _ in 0..seed % 3 {
                env.step(&Action::Discrete((seed as usize + 1) % 6))
                    .unwrap();
            }
            let before = env.tip();
            env.step(&Action::Discrete(action)).unwrap();
            let moved = env.tip() - before;
            let mut expected = nalgebra::Vector3::zeros();
            expected[action / 2] = if action % 2 == 0 { -0.02 } else { 0.02 };
            worst = worst.max((moved - expected).norm());
        }
    }
    assert!(
        worst < 2e-3,
        "worst deviation from the commanded move: {worst} m"
    );
}

#[test]
fn continuous_action_is_a_cartesian_velocity() {
    let mut env = vector_env(true);
    env.reset(Some(3), None).unwrap();
    let before = env.tip();
    env.step(&Action::Continuous(vec![0.5, -1.0, 0.25]))
        .unwrap();
    let moved = env.tip() - before;
    let expected = nalgebra::Vector3::new(0.01, -0.02, 0.005);
    assert!((moved - expected).norm() < 2e-3, "{moved:?}");
    // Out-of-range values are clipped to [-1, 1].
    let before = env.tip();
    env.step(&Action::Continuous(vec![0.0, 0.0, -7.0])).unwrap();
    assert!(((env.tip() - before).z + 0.02).abs() < 2e-3);
}

#[test]
fn joint_limits_hold_along_episodes() {
    let mut env = vector_env(true);
    let (lo, hi) = env.joint_limits();
    for seed in 0..2 {
        env.reset(Some(seed), None).unwrap();
        for k in 0..100 {
            let a = [(k % 7) as f32 / 3.0 - 1.0, (k % 5) as f32 / 2.0 - 1.0, -0.2];
            let step = env.step(&Action::Continuous(a.to_vec())).unwrap();
            let q = env.joints();
            assert!(
                (0..7).all(|i| lo[i] - 1e-3 <= q[i] && q[i] <= hi[i] + 1e-3),
                "{q:?}"
            );
            if step.done() {
                break;
            }
        }
    }
}

/// Runs the expert for one episode; returns (success, final distance).
fn expert_episode(env: &mut dyn Env, seed: u64, target: usize) -> (bool, f64) {
    let reset = options(&format!(r#"{{"target": {target}}}"#));
    env.reset(Some(seed), Some(&reset)).unwrap();
    loop {
        let step = env.step(&env.expert()).unwrap();
        assert_eq!(info(&step, "target"), Some(target as f64));
        if step.done() {
            return (
                info(&step, "success") == Some(1.0),
                info(&step, "final_distance").unwrap(),
            );
        }
    }
}

#[test]
#[cfg_attr(debug_assertions, ignore = "400 episodes: run with --release")]
fn expert_succeeds_from_every_start() {
    for expert in [KukaExpert::LargestError, KukaExpert::DescendLast] {
        for continuous in [false, true] {
            let mut env = expert_env(continuous, expert);
            for seed in 0..100 {
                for target in 0..TARGET_POSITIONS.len() {
                    let (success, distance) = expert_episode(&mut env, seed, target);
                    assert!(
                        success,
                        "{expert:?} continuous {continuous} seed {seed} target {target}: \
                         {distance}"
                    );
                }
            }
        }
    }
}

#[test]
fn the_descend_last_expert_is_over_the_target_before_it_descends() {
    let mut env = expert_env(false, KukaExpert::DescendLast);
    for target in 0..TARGET_POSITIONS.len() {
        let reset = options(&format!(r#"{{"target": {target}}}"#));
        env.reset(Some(3), Some(&reset)).unwrap();
        let (mut across, mut down) = (0, 0);
        loop {
            let action = env.expert();
            let horizontal = (env.tip().xy() - env.target().xy()).norm();
            // Down only within half a step (0.01 m) along x and y; never up.
            match action {
                Action::Discrete(4) => {
                    down += 1;
                    assert!(
                        horizontal < 0.015,
                        "target {target}: down {horizontal} m off"
                    );
                }
                Action::Discrete(a) if a < 4 => across += usize::from(down == 0),
                other => panic!("target {target}: {other:?}"),
            }
            if env.step(&action).unwrap().done() {
                break;
            }
        }
        assert!(
            across >= 5 && down >= 10,
            "target {target}: {across} across, {down} down"
        );
    }
}

#[test]
fn expert_succeeds_on_each_target() {
    let mut env = vector_env(false);
    for target in 0..TARGET_POSITIONS.len() {
        let (success, distance) = expert_episode(&mut env, 11, target);
        assert!(success && distance < 0.03, "target {target}: {distance}");
    }
}

#[test]
fn leaving_the_box_terminates_with_a_penalty() {
    let mut env = vector_env(false);
    env.reset(Some(0), None).unwrap();
    for k in 0..30 {
        let step = env.step(&Action::Discrete(5)).unwrap();
        if step.terminated {
            assert!(env.tip().z > WORKSPACE[2][1]);
            assert!(step.reward < -10.0, "{}", step.reward);
            assert_eq!(info(&step, "success"), Some(0.0));
            return;
        }
        assert!(step.reward > -2.0 && !step.truncated, "step {k}");
    }
    panic!("never left the box going up");
}

#[test]
fn episode_truncates_after_100_steps_and_then_needs_reset() {
    let mut env = vector_env(false);
    env.reset(Some(0), None).unwrap();
    for k in 1..=100 {
        let step = env.step(&Action::Discrete(k % 2)).unwrap();
        assert!(!step.terminated);
        assert_eq!(step.truncated, k == 100);
        let distance = info(&step, "distance").unwrap();
        assert!((step.reward + distance).abs() < 1e-12);
    }
    let e = env.step(&Action::Discrete(0)).unwrap_err();
    assert!(matches!(e, EnvError::NeedsReset { .. }), "{e}");
}

fn green_centroid(image: &Image) -> Option<[f64; 2]> {
    let (mut n, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for (i, px) in image.rgb.chunks(3).enumerate() {
        let [r, g, b] = [px[0] as i32, px[1] as i32, px[2] as i32];
        if g > r + 60 && g > b + 60 {
            n += 1.0;
            sx += (i % image.width) as f64;
            sy += (i / image.width) as f64;
        }
    }
    (n > 0.0).then(|| [sx / n, sy / n])
}

fn image_of(obs: Observation) -> Image {
    match obs {
        Observation::Image(image) => image,
        Observation::Vector(_) => panic!("expected an image"),
    }
}

#[test]
fn target_blob_moves_with_the_target() {
    let mut env = make("KukaReach-v0", &Options::new()).unwrap();
    let mut blobs = Vec::new();
    for target in 0..TARGET_POSITIONS.len() {
        let obs = env.reset(
            Some(0),
            Some(&options(&format!(
                r#"{{"target": {target}, "start_noise": 0}}"#
            ))),
        );
        blobs.push(green_centroid(&image_of(obs.unwrap())).expect("target visible"));
    }
    for i in 0..4 {
        for j in 0..i {
            let d =
                ((blobs[i][0] - blobs[j][0]).powi(2) + (blobs[i][1] - blobs[j][1]).powi(2)).sqrt();
            assert!(d > 4.0, "targets {i} and {j} look alike: {blobs:?}");
        }
    }
    // The camera looks back at the arm from beyond the table's far (+x) edge: +y goes right in
    // the image, +x (towards the camera) goes down.
    assert!(
        blobs[1][0] > blobs[0][0] + 4.0 && blobs[3][0] > blobs[2][0] + 4.0,
        "{blobs:?}"
    );
    assert!(
        blobs[2][1] > blobs[0][1] + 2.0 && blobs[3][1] > blobs[1][1] + 2.0,
        "{blobs:?}"
    );
}

#[test]
fn camera_image_is_deterministic_with_the_declared_shape() {
    let options = KukaReachOptions {
        width: 48,
        height: 32,
        ..KukaReachOptions::default()
    };
    let mut env = KukaReach::new(false, options).unwrap();
    assert_eq!(
        env.spec().observation_space,
        Space::Image {
            height: 32,
            width: 48
        }
    );
    let first = image_of(env.reset(Some(5), None).unwrap());
    assert_eq!(
        (first.height, first.width, first.rgb.len()),
        (32, 48, 32 * 48 * 3)
    );
    assert_eq!(env.render(), first, "two renders of one state differ");
    assert_eq!(image_of(env.reset(Some(5), None).unwrap()), first);
    let step = env.step(&Action::Discrete(4)).unwrap();
    assert_ne!(
        image_of(step.obs),
        first,
        "the arm moved but the image did not change"
    );
}

fn trajectory(env: &mut dyn Env, seed: u64) -> Vec<(Vec<f32>, f64)> {
    env.reset(Some(seed), None).unwrap();
    (0..12)
        .map(|k| {
            let step = env
                .step(&Action::Continuous(vec![0.3, -0.5 + 0.1 * k as f32, -0.8]))
                .unwrap();
            (env.state(), step.reward)
        })
        .collect()
}

#[test]
fn same_seed_same_actions_same_trajectory() {
    let mut a = make(
        "KukaReachContinuous-v0",
        &options(r#"{"observation": "vector"}"#),
    )
    .unwrap();
    let mut b = make(
        "KukaReachContinuous-v0",
        &options(r#"{"observation": "vector"}"#),
    )
    .unwrap();
    assert_eq!(trajectory(a.as_mut(), 9), trajectory(b.as_mut(), 9));
    assert_ne!(trajectory(a.as_mut(), 9), trajectory(b.as_mut(), 10));
}

#[test]
fn a_clone_is_a_snapshot() {
    let mut env = make("KukaReach-v0", &Options::new()).unwrap();
    env.reset(Some(2), None).unwrap();
    for a in [0, 2, 4] {
        env.step(&Action::Discrete(a)).unwrap();
    }
    let mut clone = env.clone();
    for a in [5, 1, 3, 4] {
        let ours = env.step(&Action::Discrete(a)).unwrap();
        let theirs = clone.step(&Action::Discrete(a)).unwrap();
        assert_eq!(ours, theirs);
        assert_eq!(env.state(), clone.state());
    }
    // Stepping the clone does not move the original.
    let before = env.state();
    clone.step(&Action::Discrete(0)).unwrap();
    assert_eq!(env.state(), before);
    // Resets from the same seed agree after any history.
    assert_eq!(
        env.reset(Some(4), None).unwrap(),
        clone.reset(Some(4), None).unwrap()
    );
}

#[test]
fn bad_actions_are_errors_naming_env_space_and_value() {
    let mut discrete = make("KukaReach-v0", &Options::new()).unwrap();
    let e = discrete.step(&Action::Discrete(0)).unwrap_err();
    assert!(matches!(e, EnvError::NeedsReset { .. }), "{e}");
    discrete.reset(Some(0), None).unwrap();
    let e = discrete.step(&Action::Discrete(6)).unwrap_err().to_string();
    assert!(
        e.contains("KukaReach-v0") && e.contains("Discrete(6)") && e.contains('6'),
        "{e}"
    );
    let mut continuous = make("KukaReachContinuous-v0", &Options::new()).unwrap();
    continuous.reset(Some(0), None).unwrap();
    for (action, reason) in [
        (vec![0.1, 0.2], "wrong length"),
        (vec![0.1, f32::NAN, 0.0], "not finite"),
        (vec![f32::INFINITY, 0.0, 0.0], "not finite"),
    ] {
        let e = continuous
            .step(&Action::Continuous(action.clone()))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("KukaReachContinuous-v0") && e.contains("shape=(3,)") && e.contains(reason),
            "{e}"
        );
    }
    let e = continuous
        .step(&Action::Discrete(1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("expected a continuous action"), "{e}");
}

#[test]
fn bad_options_are_errors_naming_env_and_value() {
    for (json, needle) in [
        (r#"{"stepp": 0.02}"#, "stepp"),
        (r#"{"step": 0.0}"#, "step"),
        (r#"{"target": 4}"#, "target"),
        (r#"{"width": 3}"#, "width"),
        (r#"{"observation": "depth"}"#, "depth"),
        (r#"{"camera_eye": [0.38, 0.0, 0.28]}"#, "camera_eye"),
        (r#"{"camera_eye": [0.38, 0.0, 2.0]}"#, "camera_eye"),
    ] {
        let e = make("KukaReach-v0", &options(json))
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("KukaReach-v0") && e.contains(needle),
            "{json}: {e}"
        );
    }
    let mut env = make("KukaReach-v0", &Options::new()).unwrap();
    let e = env
        .reset(Some(0), Some(&options(r#"{"width": 32}"#)))
        .unwrap_err()
        .to_string();
    assert!(e.contains("KukaReach-v0") && e.contains("width"), "{e}");
    let e = env
        .reset(Some(0), Some(&options(r#"{"start_noise": -1}"#)))
        .unwrap_err()
        .to_string();
    assert!(e.contains("start_noise") && e.contains("-1"), "{e}");
    let e = env
        .reset(
            Some(0),
            Some(&options(r#"{"camera_eye": [1.6, -0.6, 1.05]}"#)),
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("camera_eye"), "{e}");
}

#[test]
fn camera_eye_moves_the_camera() {
    // The scene is symmetric in y; the camera mirrored in y sees target 1 where the default
    // camera sees target 0, mirrored left to right.
    let first_frame = |eye: &str, target: usize| {
        let mut env = make(
            "KukaReach-v0",
            &options(&format!(r#"{{"camera_eye": {eye}}}"#)),
        )
        .unwrap();
        let reset = format!(r#"{{"target": {target}, "start_noise": 0}}"#);
        let obs = env.reset(Some(0), Some(&options(&reset))).unwrap();
        green_centroid(&image_of(obs)).expect("target visible")
    };
    for (target, mirror) in [(0, 1), (2, 3)] {
        let ours = first_frame("[1.6, 0.6, 1.05]", target);
        let mirrored = first_frame("[1.6, -0.6, 1.05]", mirror);
        assert!(
            (ours[0] - (63.0 - mirrored[0])).abs() < 1.0 && (ours[1] - mirrored[1]).abs() < 1.0,
            "target {target}: {ours:?}, mirrored target {mirror}: {mirrored:?}"
        );
    }
}

#[test]
fn unreadable_or_broken_urdf_is_an_error_naming_the_file() {
    let e = make(
        "KukaReach-v0",
        &options(r#"{"urdf": "/nonexistent/arm.urdf"}"#),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("/nonexistent/arm.urdf"), "{e}");
    let path = std::env::temp_dir().join(format!("iil_broken_{}.urdf", std::process::id()));
    std::fs::write(
        &path,
        "<robot name=\"arm\"><link name=\"iiwa_link_0\"/></robot>",
    )
    .unwrap();
    let json = serde_json::json!({ "urdf": path }).to_string();
    let e = make("KukaReach-v0", &options(&json))
        .err()
        .unwrap()
        .to_string();
    std::fs::remove_file(&path).unwrap();
    assert!(
        e.contains(path.to_str().unwrap()) && e.contains("iiwa_tool_tip"),
        "{e}"
    );
}

#[test]
fn spec_and_state_are_consistent() {
    let mut env = vector_env(false);
    let obs = env.reset(Some(1), None).unwrap();
    let Space::Box { low, .. } = &env.spec().observation_space else {
        panic!("vector mode has a Box observation space");
    };
    assert_eq!(obs.as_vector().unwrap().len(), low.len());
    assert_eq!(env.state().len(), env.spec().state_names.len());
    assert!((env.spec().control_dt - 0.05).abs() < 1e-12);
    assert_eq!(env.spec().max_episode_steps, Some(100));
    let names = env.feedback().feature_names().len();
    let mut phi = vec![0.0; names];
    env.feedback().features(obs.as_vector().unwrap(), &mut phi);
    let tip = env.tip();
    assert!((0..3).all(|i| (phi[i] as f64 - tip[i]).abs() < 1e-6));
}
