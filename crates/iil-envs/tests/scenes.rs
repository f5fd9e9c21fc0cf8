//! Every env draws itself: each registered id renders a picture of its frame size, and what
//! is drawn follows the state — the pole's pixels move with θ, the fingertip with the joints,
//! the flame with the engine — while the hidden goal stays out of the agent's observation.

use iil_envs::{Action, Env, Image, Observation, Options, ids, make};
use serde_json::json;

fn env(id: &str, options: serde_json::Value) -> Box<dyn Env> {
    let options: Options = serde_json::from_value(options).unwrap();
    make(id, &options).unwrap()
}

/// The mean column and row of the pixels of `color` (within 40 per channel), and their count.
fn centroid(image: &Image, color: [u8; 3]) -> (f64, f64, usize) {
    let (mut x, mut y, mut n) = (0.0, 0.0, 0);
    for (i, p) in image.rgb.chunks_exact(3).enumerate() {
        if p.iter().zip(color).all(|(&a, b)| a.abs_diff(b) < 40) {
            x += (i % image.width) as f64;
            y += (i / image.width) as f64;
            n += 1;
        }
    }
    (x / n.max(1) as f64, y / n.max(1) as f64, n)
}

fn distinct_colors(image: &Image) -> usize {
    let mut seen: Vec<&[u8]> = image.rgb.chunks_exact(3).collect();
    seen.sort_unstable();
    seen.dedup();
    seen.len()
}

#[test]
fn every_env_renders_a_picture_of_its_frame_size() {
    for id in ids() {
        let mut env = make(id, &Options::new()).unwrap();
        env.reset(Some(0), None).unwrap();
        let image = env.render().unwrap_or_else(|| panic!("{id} draws nothing"));
        assert_eq!((image.width, image.height), env.frame_size(), "{id}");
        assert_eq!(image.rgb.len(), image.width * image.height * 3, "{id}");
        // Anti-aliased shapes on a background: many shades, not a blank frame.
        assert!(
            distinct_colors(&image) > 20,
            "{id}: {}",
            distinct_colors(&image)
        );
    }
}

#[test]
fn the_pole_leans_in_the_picture_as_theta_says() {
    const POLE: [u8; 3] = [202, 152, 101];
    let lean = |theta: f32| {
        let mut env = env(
            "CartPole-v0",
            json!({"initial_state": [0.5, 0.0, theta, 0.0]}),
        );
        env.reset(Some(0), None).unwrap();
        let frame = env.render().unwrap();
        assert_eq!((frame.width, frame.height), (600, 400));
        centroid(&frame, POLE)
    };
    let (upright, left, right) = (lean(0.0), lean(-0.2), lean(0.2));
    assert!(upright.2 > 500, "{upright:?}");
    // The cart at x = 0.5 m is 62.5 px right of the centre; the pole's middle above it.
    assert!((upright.0 - 362.5).abs() < 2.0, "{upright:?}");
    // sin(0.2) · 0.5 m · 125 px/m ≈ 12.4 px to each side, the middle lower by ≈ 1.2 px.
    assert!(
        (right.0 - upright.0 - 12.4).abs() < 1.5,
        "{right:?} {upright:?}"
    );
    assert!(
        (upright.0 - left.0 - 12.4).abs() < 1.5,
        "{left:?} {upright:?}"
    );
    assert!(right.1 > upright.1, "{right:?} {upright:?}");
}

#[test]
fn the_hidden_goal_is_drawn_but_not_observed() {
    const TARGET: [u8; 3] = [230, 51, 51];
    const FINGERTIP: [u8; 3] = [0, 204, 153];
    let mut env = env("ReacherFixedGoal-v5", json!({"goal": [0.1, 0.15]}));
    let Observation::Vector(obs) = env.reset(Some(0), None).unwrap() else {
        panic!("a vector observation")
    };
    assert_eq!([obs[4], obs[5], obs[8], obs[9]], [0.0; 4]);
    let frame = env.render().unwrap();
    assert_eq!((frame.width, frame.height), (480, 480));
    // 480 px over 0.66 m: the target at (0.1, 0.15) m is at column 240 + 72.7, row 240 − 109.
    let (x, y, n) = centroid(&frame, TARGET);
    assert!(n > 20, "{n}");
    assert!(
        (x - 312.7).abs() < 1.5 && (y - 130.9).abs() < 1.5,
        "{x} {y}"
    );
    // The fingertip moves with the joints.
    let before = centroid(&frame, FINGERTIP);
    for _ in 0..20 {
        env.step(&Action::Continuous(vec![1.0, 0.0])).unwrap();
    }
    let after = centroid(&env.render().unwrap(), FINGERTIP);
    let moved = (after.0 - before.0).hypot(after.1 - before.1);
    assert!(moved > 20.0, "{before:?} {after:?}");
}

#[test]
fn the_main_engine_burns_in_the_picture() {
    const FLAME: [u8; 3] = [255, 153, 26];
    let mut env = env("LunarLander-v3", json!({}));
    env.reset(Some(0), None).unwrap();
    assert_eq!(centroid(&env.render().unwrap(), FLAME).2, 0);
    env.step(&Action::Discrete(2)).unwrap();
    let (_, _, n) = centroid(&env.render().unwrap(), FLAME);
    assert!(n > 30, "{n}");
    env.step(&Action::Discrete(0)).unwrap();
    assert_eq!(centroid(&env.render().unwrap(), FLAME).2, 0);
}
