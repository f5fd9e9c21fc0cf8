//! Cart-pole behaviour: fidelity to the exact ODE, the expert, episode semantics, options.

use super::*;

/// The fidelity bar of `docs/envs.md` ("CartPole"): 0.01 rad and 0.01 m over 50 steps.
const TOLERANCE: f64 = 0.01;

/// The frictionless cart-pole ODE of `docs/envs.md` (Gymnasium's model) in f64.
fn derivative(s: [f64; 4], force: f64) -> [f64; 4] {
    let (g, m_cart, m_pole, l) = (9.8, 1.0, 0.1, 0.5);
    let total = m_cart + m_pole;
    let [_, x_dot, theta, theta_dot] = s;
    let (sin, cos) = theta.sin_cos();
    let temp = (force + m_pole * l * theta_dot * theta_dot * sin) / total;
    let theta_acc = (g * sin - cos * temp) / (l * (4.0 / 3.0 - m_pole * cos * cos / total));
    let x_acc = (force + m_pole * l * (theta_dot * theta_dot * sin - theta_acc * cos)) / total;
    [x_dot, x_acc, theta_dot, theta_acc]
}

fn axpy(s: [f64; 4], h: f64, d: [f64; 4]) -> [f64; 4] {
    std::array::from_fn(|i| s[i] + h * d[i])
}

/// One env step of the exact ODE: RK4 at dt/10.
fn exact_step(mut s: [f64; 4], force: f64) -> [f64; 4] {
    let h = f64::from(TAU) / 10.0;
    for _ in 0..10 {
        let k1 = derivative(s, force);
        let k2 = derivative(axpy(s, h / 2.0, k1), force);
        let k3 = derivative(axpy(s, h / 2.0, k2), force);
        let k4 = derivative(axpy(s, h, k3), force);
        s = std::array::from_fn(|i| s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    s
}

/// One env step as Gymnasium takes it: a single explicit Euler step of dt.
fn gymnasium_step(s: [f64; 4], force: f64) -> [f64; 4] {
    axpy(s, f64::from(TAU), derivative(s, force))
}

fn to_f64(s: CartPoleState) -> [f64; 4] {
    s.map(f64::from)
}

/// A policy of the fidelity cases: the push (±1) it picks in the exact state.
type Policy = Box<dyn FnMut(usize, &[f64; 4]) -> f32>;

/// The expert's push in `s`, flipped with probability `flip` (a seeded, noisy balancer).
fn noisy_expert(flip: f64, seed: u64) -> Policy {
    let mut rng = Pcg64::seed_from_u64(seed);
    Box::new(move |_, s| {
        let right = expert::pushes_right(&s.map(|v| v as f32)) != (rng.random::<f64>() < flip);
        if right { 1.0 } else { -1.0 }
    })
}

/// Starts and policies whose 50 steps stay inside an episode (|θ| ≤ 12°, |x| ≤ 2.4).
fn in_episode_cases() -> Vec<(CartPoleState, Policy)> {
    let starts = [
        [0.0, 0.0, 0.0, 0.0],
        [0.03, -0.02, 0.04, -0.01],
        [-0.5, 0.3, -0.1, 0.2],
        [1.0, -0.5, 0.15, -0.4],
    ];
    let mut cases: Vec<(CartPoleState, Policy)> = Vec::new();
    for (i, start) in starts.into_iter().enumerate() {
        let seed = i as u64;
        for flip in [0.0, 0.1, 0.2] {
            cases.push((start, noisy_expert(flip, seed)));
        }
    }
    cases
}

/// Starts and policies that let the pole fall right over within the 50 steps.
fn falling_cases() -> Vec<(CartPoleState, Policy)> {
    vec![
        ([0.0, 0.0, 0.0, 0.0], Box::new(|_, _| 1.0)),
        ([0.0, 0.0, 0.05, 0.0], Box::new(|_, _| -1.0)),
        ([0.0, 0.2, -0.1, 0.3], noisy_expert(0.5, 9)),
    ]
}

/// `a − b` wrapped into [−π, π) (a pole that fell over reports its angle modulo 2π).
fn angle_difference(a: f64, b: f64) -> f64 {
    use std::f64::consts::PI;
    (a - b + PI).rem_euclid(2.0 * PI) - PI
}

/// The largest deviations from the exact ODE over some runs.
#[derive(Clone, Copy, Debug, Default)]
struct Deviation {
    /// Largest |Δθ| (rad), wrapped into [−π, π).
    theta: f64,
    /// Largest |Δx| (m).
    x: f64,
    /// Largest |Δθ̇| (rad/s).
    theta_dot: f64,
    /// Largest |Δẋ| (m/s).
    x_dot: f64,
    /// Largest |θ| of the exact trajectories (rad).
    max_theta: f64,
}

/// The largest deviations of `step` from the exact ODE over `cases`.
fn max_deviation(
    cases: Vec<(CartPoleState, Policy)>,
    mut step: impl FnMut(usize, &mut [f64; 4], f64),
) -> Deviation {
    let mut d = Deviation::default();
    for (start, mut policy) in cases {
        let mut exact = to_f64(start);
        let mut ours = to_f64(start);
        for k in 0..50 {
            let force = f64::from(policy(k, &exact) * FORCE_MAG);
            exact = exact_step(exact, force);
            step(k, &mut ours, force);
            d.x = d.x.max((ours[0] - exact[0]).abs());
            d.x_dot = d.x_dot.max((ours[1] - exact[1]).abs());
            d.theta = d.theta.max(angle_difference(ours[2], exact[2]).abs());
            d.theta_dot = d.theta_dot.max((ours[3] - exact[3]).abs());
            d.max_theta = d.max_theta.max(exact[2].abs());
        }
    }
    d
}

/// [`max_deviation`] of the rapier port, a fresh world per case.
fn rapier_deviation(cases: Vec<(CartPoleState, Policy)>) -> Deviation {
    let mut world = CartPolePhysics::build([0.0; 4]);
    max_deviation(cases, |k, s, force| {
        if k == 0 {
            world = CartPolePhysics::build(s.map(|v| v as f32));
        }
        world.step(force as f32);
        *s = to_f64(world.state());
    })
}

/// [`max_deviation`] of Gymnasium's explicit Euler step.
fn euler_deviation(cases: Vec<(CartPoleState, Policy)>) -> Deviation {
    max_deviation(cases, |_, s, force| *s = gymnasium_step(*s, force))
}

/// A line of the deviations, velocities in parentheses.
fn report(d: &Deviation) -> String {
    format!(
        "{:.2e} rad, {:.2e} m ({:.2e} m/s, {:.2e} rad/s)",
        d.theta, d.x, d.x_dot, d.theta_dot
    )
}

#[test]
fn fidelity_to_the_exact_ode_over_50_steps() {
    let ours = rapier_deviation(in_episode_cases());
    let euler = euler_deviation(in_episode_cases());
    eprintln!(
        "within episodes (|theta| up to {:.3}): rapier {}; Gymnasium's Euler {}",
        ours.max_theta,
        report(&ours),
        report(&euler)
    );
    assert!(
        ours.max_theta <= f64::from(THETA_THRESHOLD),
        "a case left the episode"
    );
    assert!(
        ours.theta < TOLERANCE && ours.x < TOLERANCE,
        "{} rad, {} m",
        ours.theta,
        ours.x
    );
    // The reference is discriminating: Euler's error shows in it.
    assert!(
        euler.theta > ours.theta,
        "{} vs {}",
        euler.theta,
        ours.theta
    );
    assert_velocities_closer_than_euler(&ours, &euler);
}

/// The observed velocities are closer to the exact ones than Gymnasium's too.
fn assert_velocities_closer_than_euler(ours: &Deviation, euler: &Deviation) {
    assert!(
        ours.x_dot < euler.x_dot && ours.theta_dot < euler.theta_dot,
        "ours {ours:?}, Euler {euler:?}"
    );
}

#[test]
fn fidelity_through_a_full_fall() {
    let ours = rapier_deviation(falling_cases());
    let euler = euler_deviation(falling_cases());
    eprintln!(
        "falling over (|theta| up to {:.3}): rapier {}; Gymnasium's Euler {}",
        ours.max_theta,
        report(&ours),
        report(&euler)
    );
    assert!(
        ours.max_theta > 1.5,
        "the pole did not fall: {}",
        ours.max_theta
    );
    assert!(
        ours.theta < TOLERANCE && ours.x < TOLERANCE,
        "{} rad, {} m",
        ours.theta,
        ours.x
    );
    assert_velocities_closer_than_euler(&ours, &euler);
}

#[test]
fn state_round_trips_through_the_world() {
    let s = [0.7, -0.3, 0.12, -0.9];
    assert_eq!(CartPolePhysics::build(s).state(), s);
}

#[test]
fn pushes_move_the_cart_and_tilt_the_pole_the_other_way() {
    let mut world = CartPolePhysics::build([0.0; 4]);
    world.step(FORCE_MAG);
    let [x, x_dot, theta, theta_dot] = world.state();
    assert!(x > 0.0 && x_dot > 0.0, "{x} {x_dot}");
    assert!(theta < 0.0 && theta_dot < 0.0, "{theta} {theta_dot}");
}

fn v1(options: serde_json::Value) -> Box<dyn Env> {
    crate::make("CartPole-v1", options.as_object().unwrap()).unwrap()
}

#[test]
fn expert_holds_500_steps_from_every_default_start() {
    let mut env = v1(serde_json::json!({}));
    for seed in 0..200 {
        env.reset(Some(seed), None).unwrap();
        let mut steps = 0;
        loop {
            let step = env.step(&env.expert()).unwrap();
            steps += 1;
            if step.done() {
                assert!(!step.terminated, "seed {seed}: fell after {steps} steps");
                break;
            }
        }
        assert_eq!(steps, 500, "seed {seed}");
    }
}

#[test]
fn terminating_step_pays_one_and_the_next_step_is_an_error() {
    let mut env = v1(serde_json::json!({}));
    env.reset(Some(3), None).unwrap();
    let mut total = 0.0;
    let last = loop {
        let step = env.step(&Action::Discrete(1)).unwrap();
        total += step.reward;
        if step.done() {
            break step;
        }
    };
    assert!(last.terminated && !last.truncated);
    assert_eq!(last.reward, 1.0);
    let theta = last.obs.as_vector().unwrap()[2];
    assert!(theta.abs() > THETA_THRESHOLD, "{theta}");
    assert!(total > 5.0 && total < 100.0, "{total}");
    let e = env.step(&Action::Discrete(1)).unwrap_err().to_string();
    assert!(e.contains("CartPole-v1") && e.contains("reset"), "{e}");
}

#[test]
fn cart_leaving_the_rail_terminates() {
    let mut env = v1(serde_json::json!({"initial_state": [2.39, 1.0, 0.0, 0.0]}));
    env.reset(None, None).unwrap();
    let step = env.step(&Action::Discrete(1)).unwrap();
    assert!(step.terminated, "{:?}", step.obs);
}

#[test]
fn v0_truncates_at_200() {
    let mut env = crate::make("CartPole-v0", &Options::new()).unwrap();
    env.reset(Some(1), None).unwrap();
    let mut steps = 0;
    while !env.step(&env.expert()).unwrap().done() {
        steps += 1;
    }
    assert_eq!(steps + 1, 200);
    assert_eq!(env.spec().max_episode_steps, Some(200));
    assert_eq!(env.spec().solved_threshold, 195.0);
}

#[test]
fn init_range_bounds_every_component() {
    let mut env = v1(serde_json::json!({"init_range": 1e-4}));
    for seed in 0..20 {
        let obs = env.reset(Some(seed), None).unwrap();
        let v = obs.as_vector().unwrap();
        assert!(v.iter().all(|c| c.abs() <= 1e-4), "{v:?}");
        assert!(v.iter().any(|c| *c != 0.0), "{v:?}");
    }
    let wide = serde_json::json!({"init_range": 0.5});
    let obs = env.reset(Some(0), wide.as_object()).unwrap();
    let v = obs.as_vector().unwrap().to_vec();
    assert!(v.iter().any(|c| c.abs() > 1e-4), "{v:?}");
    // The per-episode option does not stick.
    let obs = env.reset(Some(0), None).unwrap();
    assert!(obs.as_vector().unwrap().iter().all(|c| c.abs() <= 1e-4));
}

#[test]
fn initial_state_is_the_start() {
    let start = [0.1, -0.2, 0.03, 0.04];
    let options = serde_json::json!({ "initial_state": start });
    let mut env = v1(serde_json::json!({}));
    let obs = env.reset(Some(5), options.as_object()).unwrap();
    assert_eq!(obs.as_vector().unwrap(), &start);
    assert_eq!(env.state(), start.to_vec());
}

#[test]
fn bad_options_name_the_env_and_the_value() {
    for (options, needle) in [
        (serde_json::json!({"init_range": -0.1}), "-0.1"),
        (serde_json::json!({"init_rang": 0.1}), "init_rang"),
        (
            serde_json::json!({"initial_state": [0.0, 1.0]}),
            "initial_state",
        ),
    ] {
        let e = crate::make("CartPole-v0", options.as_object().unwrap())
            .err()
            .expect("an error")
            .to_string();
        assert!(e.contains("CartPole-v0") && e.contains(needle), "{e}");
    }
}
