//! Physics and episode-end tests of the lander, with a helper that puts it in a chosen state.

mod episodes;

use rapier2d::prelude::Vector;

use super::*;
use crate::Options;
use reward::shaping;
use world::BodyState;

pub(super) fn lander(continuous: bool) -> LunarLander {
    LunarLander::new(continuous, LanderOptions::default()).unwrap()
}

pub(super) fn vector(o: &Observation) -> Vec<f32> {
    o.as_vector().unwrap().to_vec()
}

/// An episode on a flat moon (surface at 3.3 m) with the lander in `state` (world units),
/// legs retracted and moving with it.
fn placed(continuous: bool, state: BodyState) -> LunarLander {
    let mut env = lander(continuous);
    env.reset(Some(0), None).unwrap();
    env.episode = Episode::start(Terrain::flat(), &env.options, &mut env.rng);
    env.episode.world.place(state);
    env
}

fn at(x: f32, y: f32) -> BodyState {
    BodyState {
        position: Vector::new(x, y),
        ..BodyState::default()
    }
}

/// Lander origin height at which the retracted legs touch the flat moon.
const STANDING_Y: f32 = 3.3 + 0.61;

#[test]
fn free_fall_accelerates_at_gravity() {
    let mut env = placed(false, at(10.0, 12.0));
    let world = &env.episode.world;
    let mass = world.total_mass();
    for _ in 0..20 {
        let before = env.episode.world.momentum();
        env.step(&Action::Discrete(0)).unwrap();
        let dp = (env.episode.world.momentum() - before) / (mass * 0.02);
        assert!((dp - Vector::new(0.0, -10.0)).length() < 1e-3, "{dp:?}");
    }
    // The gravity option.
    let options = LanderOptions {
        gravity: -5.0,
        ..LanderOptions::default()
    };
    let mut env = LunarLander::new(false, options).unwrap();
    env.reset(Some(1), None).unwrap();
    let world = &env.episode.world;
    let (before, mass) = (world.momentum(), world.total_mass());
    env.step(&Action::Discrete(0)).unwrap();
    let dp = (env.episode.world.momentum() - before) / (mass * 0.02);
    // The legs swing in to their limits in this step: the multibody's integration keeps the
    // momentum to 0.05 %.
    assert!((dp - Vector::new(0.0, -5.0)).length() < 5e-3, "{dp:?}");
}

/// The momentum an action adds in one step, relative to doing nothing (same dispersion draws).
fn engine_effect(state: BodyState, action: usize) -> (Vector, f32) {
    let mut env = placed(false, state);
    // Let the legs settle against their limits first.
    for _ in 0..5 {
        env.step(&Action::Discrete(0)).unwrap();
    }
    let mut idle = env.clone();
    let mut firing = env;
    idle.step(&Action::Discrete(0)).unwrap();
    firing.step(&Action::Discrete(action)).unwrap();
    let dp = firing.episode.world.momentum() - idle.episode.world.momentum();
    let dw = firing.state()[5] - idle.state()[5];
    (dp, dw)
}

#[test]
fn main_engine_pushes_along_the_rotated_body_axis() {
    for angle in [0.0f32, 0.5, -0.9] {
        let state = BodyState {
            angle,
            ..at(10.0, 11.0)
        };
        let (dp, _) = engine_effect(state, 2);
        let up = engines::body_up(angle);
        let cos = dp.normalize().dot(up);
        assert!(cos > 27f32.to_radians().cos(), "{angle}: {dp:?}");
        // 13 · (4 ± 2)/30 N·s along the axis.
        let along = dp.dot(up);
        assert!(
            (13.0 * 2.0 / 30.0..=13.0 * 6.0 / 30.0).contains(&along),
            "{along}"
        );
    }
}

#[test]
fn side_engines_push_sideways_and_turn_the_rotated_body() {
    for angle in [0.0f32, 0.6, -0.4] {
        let state = BodyState {
            angle,
            ..at(10.0, 11.0)
        };
        let body_x = rapier2d::prelude::Rotation::new(angle).transform_vector(Vector::X);
        for (action, direction) in [(1usize, -1.0f32), (3, 1.0)] {
            let (dp, dw) = engine_effect(state, action);
            let cos = dp.normalize().dot(body_x * direction);
            assert!(cos > 7f32.to_radians().cos(), "{angle} {action}: {dp:?}");
            assert!((0.6 * 0.3..=0.6 * 0.5).contains(&dp.length()), "{dp:?}");
            // The right engine (3) turns the lander clockwise, the left one anticlockwise.
            println!("side engine {action} at angle {angle}: dw {dw:.4} rad/s");
            assert!(dw * direction < 0.0, "{angle} {action}: {dw}");
        }
    }
}

#[test]
fn leg_contact_flags_rise_on_touchdown_and_fall_on_lift_off() {
    let mut env = placed(
        false,
        BodyState {
            linvel: Vector::new(0.0, -1.0),
            ..at(10.0, STANDING_Y + 0.3)
        },
    );
    let first = vector(&env.step(&Action::Discrete(0)).unwrap().obs);
    assert_eq!(&first[6..], &[0.0, 0.0]);
    let mut touched = None;
    for t in 0..40 {
        let s = env.step(&Action::Discrete(0)).unwrap();
        assert!(!s.terminated, "a gentle touchdown is no crash");
        if vector(&s.obs)[6..] == [1.0, 1.0] {
            touched = Some(t);
            break;
        }
    }
    assert!(touched.is_some_and(|t| t < 20), "{touched:?}");
    assert!(!env.episode.world.body_touches_ground());
    // Full main engine lifts the lander off; the flags fall again.
    let lifted = (0..40).any(|_| {
        let s = env.step(&Action::Discrete(2)).unwrap();
        vector(&s.obs)[6..] == [0.0, 0.0]
    });
    assert!(lifted);
}

#[test]
fn crash_when_the_body_touches_ground_after_a_free_fall() {
    let mut env = placed(false, at(10.0, 13.3355));
    let mut first_leg_contact = None;
    for t in 1..=200 {
        let s = env.step(&Action::Discrete(0)).unwrap();
        let o = vector(&s.obs);
        if first_leg_contact.is_none() && (o[6] != 0.0 || o[7] != 0.0) {
            first_leg_contact = Some(t);
        }
        if s.terminated {
            assert_eq!(s.reward, -100.0);
            assert!(env.episode.world.body_touches_ground());
            // Gymnasium: first leg contact after 68–69 steps, crash one step later.
            let contact = first_leg_contact.expect("legs touched first");
            println!("free fall: first leg contact after {contact} steps, crash at {t}");
            assert!((66..=72).contains(&contact), "{contact}");
            assert!(t - contact <= 2, "{t} {contact}");
            assert!(env.step(&Action::Discrete(0)).is_err(), "needs reset");
            return;
        }
    }
    panic!("no crash");
}

#[test]
fn leaving_the_viewport_terminates_with_minus_100() {
    for (x, vx) in [(19.95f32, 5.0f32), (0.05, -5.0)] {
        let mut env = placed(
            true,
            BodyState {
                linvel: Vector::new(vx, 0.0),
                ..at(x, 10.0)
            },
        );
        let s = env.step(&Action::Continuous(vec![0.0, 0.0])).unwrap();
        assert!(s.terminated && s.reward == -100.0, "{x}: {s:?}");
        assert!(vector(&s.obs)[0].abs() >= 1.0);
    }
}

#[test]
fn truncated_after_1000_steps() {
    let mut env = lander(false);
    env.reset(Some(5), None).unwrap();
    env.episode.steps = MAX_EPISODE_STEPS - 1;
    let s = env.step(&Action::Discrete(0)).unwrap();
    assert!(s.truncated && !s.terminated);
    let e = env.step(&Action::Discrete(0)).unwrap_err().to_string();
    assert!(e.contains("LunarLander-v3") && e.contains("reset"), "{e}");
    // One step earlier it is not truncated.
    env.reset(Some(5), None).unwrap();
    env.episode.steps = MAX_EPISODE_STEPS - 2;
    assert!(!env.step(&Action::Discrete(0)).unwrap().truncated);
}

#[test]
fn rest_clock_runs_only_while_every_body_is_slow() {
    // Flying: never at rest.
    let mut env = placed(false, at(10.0, 10.0));
    for _ in 0..30 {
        env.step(&Action::Discrete(0)).unwrap();
        assert_eq!(env.state()[13], 0.0);
    }
}

#[test]
fn reward_is_the_change_of_the_shaping_minus_fuel() {
    for continuous in [false, true] {
        let mut env = lander(continuous);
        let mut prev = vector(&env.reset(Some(11), None).unwrap());
        for _ in 0..300 {
            let action = env.expert();
            let s = env.step(&action).unwrap();
            let o = vector(&s.obs);
            if s.terminated {
                assert!(s.reward.abs() == 100.0);
                break;
            }
            let potential = |o: &[f32]| {
                let o: Vec<f64> = o.iter().map(|&x| f64::from(x)).collect();
                -100.0 * (o[0] * o[0] + o[1] * o[1]).sqrt()
                    - 100.0 * (o[2] * o[2] + o[3] * o[3]).sqrt()
                    - 100.0 * o[4].abs()
                    + 10.0 * o[6]
                    + 10.0 * o[7]
            };
            let t = env.throttle(&action);
            let fuel = 0.3 * f64::from(t.main) + 0.03 * f64::from(t.side);
            let expected = potential(&o) - potential(&prev) - fuel;
            assert!(
                (s.reward - expected).abs() < 1e-4,
                "{} vs {expected}",
                s.reward
            );
            let array: [f32; 8] = o.clone().try_into().unwrap();
            assert!((shaping(&array) - potential(&o)).abs() < 1e-9);
            prev = o;
            if s.truncated {
                break;
            }
        }
    }
}

#[test]
fn reset_gives_box2d_initial_spin_and_assembled_legs() {
    let mut env = lander(false);
    let mut ratios = Vec::new();
    for seed in 0..20 {
        env.reset(Some(seed), None).unwrap();
        let s = env.state();
        // Box2D solves the reset step with the legs hanging: ω ≈ −0.113·vx (measured).
        if s[2].abs() > 0.5 {
            let ratio = s[5] / s[2];
            println!("seed {seed}: w/vx {ratio:.4}");
            ratios.push(ratio);
        }
        assert!(
            (s[8] - 0.542).abs() < 1e-3 && (s[9] + 0.542).abs() < 1e-3,
            "{s:?}"
        );
        assert!((s[1] - 13.333).abs() < 0.2, "top of the viewport");
    }
    let mean = ratios.iter().sum::<f32>() / ratios.len() as f32;
    println!("w/vx mean {mean:.4} over {} seeds", ratios.len());
    assert!((-0.13..=-0.08).contains(&mean), "{ratios:?}");
    assert!(
        ratios.iter().all(|r| (-0.14..=-0.04).contains(r)),
        "{ratios:?}"
    );
}

#[test]
fn a_landed_lander_comes_to_rest_and_gets_100() {
    for continuous in [false, true] {
        let mut env = placed(
            continuous,
            BodyState {
                linvel: Vector::new(0.0, -0.5),
                ..at(10.0, STANDING_Y + 0.1)
            },
        );
        let idle = if continuous {
            Action::Continuous(vec![-1.0, 0.0])
        } else {
            Action::Discrete(0)
        };
        let mut last = None;
        for t in 1..=150 {
            let s = env.step(&idle).unwrap();
            if s.done() {
                last = Some((t, s));
                break;
            }
        }
        let (t, s) = last.expect("the episode ended");
        println!("continuous={continuous}: at rest after {t} steps");
        assert!(s.terminated && !s.truncated, "{s:?}");
        assert_eq!(s.reward, 100.0);
        assert_eq!(&vector(&s.obs)[6..], &[1.0, 1.0], "standing on both legs");
        assert!(env.state()[13] >= 0.5, "0.5 s at rest");
        assert!(
            env.episode
                .world
                .speeds()
                .iter()
                .all(|&(v, w)| v < 0.01 && w < 0.035)
        );
        // Legs against their retracted limits, as in Box2D (0.4 rad; Box2D: 0.394–0.397).
        for a in env.episode.world.leg_angles() {
            assert!((a.abs() - 0.4).abs() < 0.01, "{a}");
        }
        assert!(t < 100, "{t}");
    }
}
