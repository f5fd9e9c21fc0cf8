//! What the lander sees and earns: the normalised observation, the reward shaping, and how an
//! episode ends (crash, out of the viewport, at rest).

use super::engines::Throttle;
use super::world::{BodyState, FPS, H, LEG_DOWN, SCALE, W};

/// Box2D's sleep rule, which Gymnasium's "not awake" relies on: a body is at rest while its
/// linear speed stays below 0.01 m/s and its angular speed below 2°/s.
const REST_LINEAR_SPEED: f32 = 0.01;
const REST_ANGULAR_SPEED: f32 = 2.0 * std::f32::consts::PI / 180.0;
/// ... for 0.5 s: Box2D's `b2_timeToSleep`, 25 steps of 0.02 s (its f32 sum reaches 0.5 at 25).
const REST_STEPS: u32 = 25;

/// The 8-dim observation: x, y relative to the helipad (viewport half-sizes), velocities in
/// those units per frame, angle, angular velocity × 20/FPS, leg contacts (0 or 1).
pub(super) fn observe(lander: &BodyState, helipad_y: f32, legs: [bool; 2]) -> [f32; 8] {
    let (half_w, half_h) = (f64::from(W) / 2.0, f64::from(H) / 2.0);
    let fps = f64::from(FPS);
    let p = lander.position.as_dvec2();
    let v = lander.linvel.as_dvec2();
    let leg_height = f64::from(helipad_y) + f64::from(LEG_DOWN / SCALE);
    let contact = |c: bool| if c { 1.0 } else { 0.0 };
    [
        (p.x - half_w) / half_w,
        (p.y - leg_height) / half_h,
        v.x * half_w / fps,
        v.y * half_h / fps,
        f64::from(lander.angle),
        20.0 * f64::from(lander.angvel) / fps,
        contact(legs[0]),
        contact(legs[1]),
    ]
    .map(|x| x as f32)
}

/// Gymnasium's potential: −100·distance − 100·speed − 100·|angle| + 10 per leg touching.
pub(super) fn shaping(obs: &[f32; 8]) -> f64 {
    let s = obs.map(f64::from);
    -100.0 * (s[0] * s[0] + s[1] * s[1]).sqrt()
        - 100.0 * (s[2] * s[2] + s[3] * s[3]).sqrt()
        - 100.0 * s[4].abs()
        + 10.0 * s[6]
        + 10.0 * s[7]
}

/// The fuel cost of one step: 0.30 per unit of main power, 0.03 per unit of side power.
pub(super) fn fuel_cost(throttle: &Throttle) -> f64 {
    0.30 * f64::from(throttle.main) + 0.03 * f64::from(throttle.side)
}

/// How the episode stands after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Outcome {
    Flying,
    /// The body touched the ground, or |x| ≥ 1: reward −100.
    Crashed,
    /// Every body at rest for 0.5 s: reward +100.
    Landed,
}

impl Outcome {
    /// Gymnasium's order: a crash or leaving the viewport is −100, then "not awake" overrides
    /// with +100.
    pub fn judge(game_over: bool, obs: &[f32; 8], at_rest: bool) -> Self {
        if at_rest {
            Outcome::Landed
        } else if game_over || obs[0].abs() >= 1.0 {
            Outcome::Crashed
        } else {
            Outcome::Flying
        }
    }

    /// The reward that replaces the step's shaping reward, if any.
    pub fn terminal_reward(self) -> Option<f64> {
        match self {
            Outcome::Flying => None,
            Outcome::Crashed => Some(-100.0),
            Outcome::Landed => Some(100.0),
        }
    }
}

/// Counts how long every body has been slow (Box2D's island sleep timer).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct RestClock {
    steps: u32,
}

impl RestClock {
    /// Advances the clock by one step given each body's (linear, angular) speed; true once
    /// every body has been slow for 0.5 s without interruption.
    pub fn tick(&mut self, speeds: &[(f32, f32)]) -> bool {
        let slow = speeds
            .iter()
            .all(|&(v, w)| v < REST_LINEAR_SPEED && w < REST_ANGULAR_SPEED);
        self.steps = if slow { self.steps + 1 } else { 0 };
        self.steps >= REST_STEPS
    }

    /// Seconds every body has been slow.
    pub fn seconds(&self) -> f32 {
        self.steps as f32 / FPS
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rapier2d::prelude::Vector;

    #[test]
    fn observation_scales_as_gymnasium() {
        let lander = BodyState {
            position: Vector::new(15.0, 7.0),
            angle: -0.3,
            linvel: Vector::new(1.0, -2.0),
            angvel: 0.5,
        };
        let obs = observe(&lander, H / 4.0, [true, false]);
        let expect = [
            0.5,
            (7.0 - (H / 4.0 + 0.6)) / (H / 2.0),
            0.2,
            -2.0 * (H / 2.0) / 50.0,
            -0.3,
            0.2,
            1.0,
            0.0,
        ];
        for (o, e) in obs.iter().zip(expect) {
            assert!((o - e).abs() < 1e-6, "{obs:?}");
        }
    }

    #[test]
    fn shaping_terms() {
        let mut obs = [0.0f32; 8];
        assert_eq!(shaping(&obs), 0.0);
        obs[0] = 0.3;
        obs[1] = 0.4;
        assert!((shaping(&obs) + 50.0).abs() < 1e-5);
        obs = [0.0, 0.0, -0.6, 0.8, 0.0, 0.0, 1.0, 1.0];
        assert!((shaping(&obs) - (-100.0 + 20.0)).abs() < 1e-5);
        obs = [0.0, 0.0, 0.0, 0.0, -0.25, 3.0, 0.0, 0.0];
        assert!(
            (shaping(&obs) + 25.0).abs() < 1e-5,
            "angular velocity is not shaped"
        );
    }

    #[test]
    fn rest_clock_needs_every_body_slow_for_25_steps_in_a_row() {
        let slow = [(0.005, 0.01); 3];
        let mut fast_leg = slow;
        fast_leg[2] = (0.02, 0.0);
        let mut spinning = slow;
        spinning[0] = (0.0, 0.05);
        let mut clock = RestClock::default();
        for _ in 0..24 {
            assert!(!clock.tick(&slow));
        }
        assert!(!clock.tick(&fast_leg));
        assert!(!clock.tick(&spinning));
        for _ in 0..24 {
            assert!(!clock.tick(&slow));
        }
        assert!(clock.tick(&slow));
        assert!((clock.seconds() - 0.5).abs() < 1e-6);
    }

    #[test]
    fn outcome_order() {
        let mut obs = [0.0f32; 8];
        assert_eq!(Outcome::judge(false, &obs, false), Outcome::Flying);
        assert_eq!(Outcome::judge(true, &obs, false), Outcome::Crashed);
        obs[0] = -1.0;
        assert_eq!(Outcome::judge(false, &obs, false), Outcome::Crashed);
        assert_eq!(Outcome::judge(true, &obs, true), Outcome::Landed);
        assert_eq!(Outcome::Crashed.terminal_reward(), Some(-100.0));
        assert_eq!(Outcome::Flying.terminal_reward(), None);
    }
}
