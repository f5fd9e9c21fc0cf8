//! The engines and the wind: how an action becomes impulses on the lander, with Gymnasium's
//! impulse geometry (its random dispersion and its orientation-dependent side-engine height
//! included), and Gymnasium's wind and turbulence.

use rapier2d::prelude::Vector;

use super::world::SCALE;

/// Impulse scale of the main engine.
pub(super) const MAIN_ENGINE_POWER: f32 = 13.0;
/// Impulse scale of each side engine.
pub(super) const SIDE_ENGINE_POWER: f32 = 0.6;
const SIDE_ENGINE_HEIGHT: f32 = 14.0;
const SIDE_ENGINE_AWAY: f32 = 12.0;
/// The main engine's distance below the lander's origin, in pixels.
const MAIN_ENGINE_Y_LOCATION: f32 = 4.0;
/// The x offset Gymnasium uses for the side engines' height ("presumably meant to be
/// SIDE_ENGINE_HEIGHT"): it makes the side engines' torque depend on the orientation.
const SIDE_ENGINE_X_HEIGHT: f32 = 17.0;

/// What one action asks of the engines.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Throttle {
    /// Main engine power: 0 (off) or 0.5..=1.
    pub main: f32,
    /// Side engine power: 0 (off) or 0.5..=1.
    pub side: f32,
    /// Which side engine: −1 the left one (action 1), +1 the right one (action 3).
    pub direction: f32,
}

impl Throttle {
    /// Discrete(4): 0 nothing, 1 left engine, 2 main engine, 3 right engine (full power).
    pub fn discrete(action: usize) -> Self {
        match action {
            1 | 3 => Throttle {
                main: 0.0,
                side: 1.0,
                direction: action as f32 - 2.0,
            },
            2 => Throttle {
                main: 1.0,
                ..Throttle::default()
            },
            _ => Throttle::default(),
        }
    }

    /// Box [−1, 1]² (clipped): main off for ≤ 0, else 50–100 % power; lateral |a| ≤ 0.5 off,
    /// a < −0.5 the left engine, a > 0.5 the right one, at 50–100 %.
    pub fn continuous(action: [f32; 2]) -> Self {
        let [main, lateral] = action.map(|a| a.clamp(-1.0, 1.0));
        Throttle {
            main: if main > 0.0 { (main + 1.0) * 0.5 } else { 0.0 },
            side: if lateral.abs() > 0.5 {
                lateral.abs()
            } else {
                0.0
            },
            direction: lateral.signum(),
        }
    }
}

/// An impulse (N·s) applied at a world point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Impulse {
    pub impulse: Vector,
    pub point: Vector,
}

/// Gymnasium's `tip` (the body's up axis, mirrored in x) and `side` vectors.
fn tip_and_side(angle: f32) -> (Vector, Vector) {
    let tip = Vector::new(angle.sin(), angle.cos());
    (tip, Vector::new(-tip.y, tip.x))
}

/// The main engine's impulse on a lander with origin `origin` and angle `angle`: along the
/// body's up axis, from a point 4 px below the origin, both jittered by `dispersion`
/// (two numbers in [−1/SCALE, 1/SCALE]).
pub(super) fn main_engine(origin: Vector, angle: f32, power: f32, dispersion: [f32; 2]) -> Impulse {
    let (tip, side) = tip_and_side(angle);
    let along = MAIN_ENGINE_Y_LOCATION / SCALE + 2.0 * dispersion[0];
    let offset = Vector::new(
        tip.x * along + side.x * dispersion[1],
        -tip.y * along - side.y * dispersion[1],
    );
    Impulse {
        impulse: -offset * MAIN_ENGINE_POWER * power,
        point: origin + offset,
    }
}

/// A side engine's impulse: along the body's x axis (`direction` +1: towards +x, from the
/// left side), from a point near the top of the hull, jittered by `dispersion`.
pub(super) fn side_engine(
    origin: Vector,
    angle: f32,
    power: f32,
    direction: f32,
    dispersion: [f32; 2],
) -> Impulse {
    let (tip, side) = tip_and_side(angle);
    let across = 3.0 * dispersion[1] + direction * SIDE_ENGINE_AWAY / SCALE;
    let offset = Vector::new(
        tip.x * dispersion[0] + side.x * across,
        -tip.y * dispersion[0] - side.y * across,
    );
    let height = Vector::new(
        -tip.x * SIDE_ENGINE_X_HEIGHT / SCALE,
        tip.y * SIDE_ENGINE_HEIGHT / SCALE,
    );
    Impulse {
        impulse: -offset * SIDE_ENGINE_POWER * power,
        point: origin + offset + height,
    }
}

/// The body's up axis in the world frame.
#[cfg(test)]
pub(super) fn body_up(angle: f32) -> Vector {
    rapier2d::prelude::Rotation::new(angle).transform_vector(Vector::Y)
}

/// Gymnasium's wind and turbulence: `tanh(sin(2k t) + sin(πk t))`, k = 0.01, from a random
/// phase per episode; a force along x and a torque, applied only while no leg touches.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Wind {
    wind_idx: i64,
    torque_idx: i64,
    wind_power: f64,
    turbulence_power: f64,
}

impl Wind {
    /// A wind starting at phases `wind_idx` and `torque_idx` (Gymnasium draws both in
    /// [−9999, 9999)).
    pub fn new(wind_idx: i64, torque_idx: i64, wind_power: f64, turbulence_power: f64) -> Self {
        Wind {
            wind_idx,
            torque_idx,
            wind_power,
            turbulence_power,
        }
    }

    /// This step's (force along x, torque); advances the phases.
    pub fn blow(&mut self) -> (f32, f32) {
        let gust = |t: i64| {
            let t = t as f64;
            ((0.02 * t).sin() + (std::f64::consts::PI * 0.01 * t).sin()).tanh()
        };
        let force = gust(self.wind_idx) * self.wind_power;
        let torque = gust(self.torque_idx) * self.turbulence_power;
        self.wind_idx += 1;
        self.torque_idx += 1;
        (force as f32, torque as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rapier2d::prelude::Rotation;

    const NO_DISPERSION: [f32; 2] = [0.0, 0.0];

    fn close(a: Vector, b: Vector) -> bool {
        (a - b).length() < 1e-5
    }

    #[test]
    fn main_engine_pushes_along_the_body_up_axis_from_below_the_origin() {
        for angle in [0.0f32, 0.3, -1.2, 2.5] {
            let origin = Vector::new(10.0, 5.0);
            let i = main_engine(origin, angle, 1.0, NO_DISPERSION);
            let up = body_up(angle);
            let expected = MAIN_ENGINE_POWER * MAIN_ENGINE_Y_LOCATION / SCALE;
            assert!(close(i.impulse, up * expected), "{angle}: {:?}", i.impulse);
            assert!(close(i.point, origin - up * 4.0 / SCALE), "{angle}");
            let half = main_engine(origin, angle, 0.5, NO_DISPERSION);
            assert!(close(half.impulse, up * expected * 0.5));
        }
    }

    #[test]
    fn side_engines_push_along_the_body_x_axis_and_turn_the_lander() {
        for angle in [0.0f32, 0.4, -0.7] {
            let origin = Vector::ZERO;
            let body_x = Rotation::new(angle).transform_vector(Vector::X);
            for direction in [-1.0f32, 1.0] {
                let i = side_engine(origin, angle, 1.0, direction, NO_DISPERSION);
                let expected = SIDE_ENGINE_POWER * SIDE_ENGINE_AWAY / SCALE;
                assert!(close(i.impulse, body_x * direction * expected), "{angle}");
                // The point is above the centre of mass (0.1 m up the hull) on the other
                // side, so the torque turns the lander against `direction`.
                let com = body_up(angle) * 0.1013;
                let torque = (i.point - com).perp_dot(i.impulse);
                assert!(torque * direction < 0.0, "{angle} {direction}: {torque}");
            }
        }
    }

    #[test]
    fn dispersion_tilts_the_main_impulse_by_less_than_27_degrees() {
        let up = body_up(0.2);
        for d in [[1.0f32, 1.0], [-1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]] {
            let d = d.map(|x| x / SCALE);
            let i = main_engine(Vector::ZERO, 0.2, 1.0, d);
            let cos = i.impulse.normalize().dot(up);
            assert!(cos > 27f32.to_radians().cos(), "{d:?}: {cos}");
        }
    }

    #[test]
    fn throttle_mapping_follows_gymnasium() {
        assert_eq!(Throttle::discrete(0), Throttle::default());
        assert_eq!(Throttle::discrete(2).main, 1.0);
        assert_eq!(Throttle::discrete(1).direction, -1.0);
        assert_eq!(Throttle::discrete(3).direction, 1.0);
        let t = Throttle::continuous([0.0, 0.5]);
        assert_eq!((t.main, t.side), (0.0, 0.0));
        let t = Throttle::continuous([0.2, -0.8]);
        assert_eq!((t.main, t.side, t.direction), (0.6, 0.8, -1.0));
        let t = Throttle::continuous([3.0, 7.0]);
        assert_eq!((t.main, t.side, t.direction), (1.0, 1.0, 1.0));
    }

    #[test]
    fn wind_is_bounded_by_its_powers_and_varies() {
        let mut wind = Wind::new(-500, 1234, 15.0, 1.5);
        let gusts: Vec<(f32, f32)> = (0..200).map(|_| wind.blow()).collect();
        assert!(
            gusts
                .iter()
                .all(|&(f, t)| f.abs() <= 15.0 && t.abs() <= 1.5)
        );
        assert!(gusts.windows(2).any(|w| w[0] != w[1]));
        let mut again = Wind::new(-500, 1234, 15.0, 1.5);
        assert_eq!(again.blow(), gusts[0]);
    }
}
