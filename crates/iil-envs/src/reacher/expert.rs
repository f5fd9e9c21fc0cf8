//! Reacher's expert: inverse kinematics to the goal, then a PD controller in joint space.

use std::f64::consts::PI;

use super::arm::{JOINT1_LIMIT, LINK0_LENGTH, LINK1_LENGTH};

/// Closed-loop natural frequency (rad/s) and damping ratio of each joint under the PD law.
/// The joints behave as unit inertias (armature 1 dominates the links' ~1e-4 kg·m²) with
/// damping 1 and torque 200·a, so `q̈ ≈ 200·a − q̇`; the gains below place both poles.
/// Tuned on the return (distance + ‖a‖²) over seeds 0..100: a slow, slightly underdamped
/// approach spends less on torque than it loses in distance (ω 7.5, ζ 0.8: −3.52 on
/// `Reacher-v5`; ω 11, ζ 1: −4.39; ω 18, ζ 1: −7.03).
const OMEGA: f64 = 7.5;
const ZETA: f64 = 0.8;
const GEAR: f64 = 200.0;
const KP: f64 = OMEGA * OMEGA / GEAR;
const KD: f64 = (2.0 * ZETA * OMEGA - 1.0) / GEAR;
/// The elbow target stays this far inside joint1's limit.
const ELBOW_MARGIN: f64 = 0.05;

/// The expert's action for joint angles `q`, velocities `qd` and target `goal`.
pub fn action(q: [f64; 2], qd: [f64; 2], goal: [f64; 2]) -> [f64; 2] {
    let target = inverse_kinematics(goal, q);
    [0, 1].map(|i| (KP * (target[i] - q[i]) - KD * qd[i]).clamp(-1.0, 1.0))
}

/// Joint angles that put the fingertip on `goal` (or as near as the arm reaches), choosing the
/// elbow side and the turn of the unlimited joint0 nearest to `q`.
pub fn inverse_kinematics(goal: [f64; 2], q: [f64; 2]) -> [f64; 2] {
    let (l0, l1) = (LINK0_LENGTH, LINK1_LENGTH);
    let r2 = goal[0] * goal[0] + goal[1] * goal[1];
    let max_elbow = JOINT1_LIMIT - ELBOW_MARGIN;
    let cos_elbow = ((r2 - l0 * l0 - l1 * l1) / (2.0 * l0 * l1)).clamp(max_elbow.cos(), 1.0);
    let elbow = cos_elbow.acos();
    let bearing = goal[1].atan2(goal[0]);
    let solution = |q1: f64| {
        let q0 = bearing - (l1 * q1.sin()).atan2(l0 + l1 * q1.cos());
        [q[0] + wrap(q0 - q[0]), q1]
    };
    let cost = |t: [f64; 2]| (t[0] - q[0]).powi(2) + (t[1] - q[1]).powi(2);
    let (up, down) = (solution(elbow), solution(-elbow));
    if cost(up) <= cost(down) { up } else { down }
}

/// `x` wrapped into `[-π, π)`.
fn wrap(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reacher::arm::fingertip;

    #[test]
    fn inverse_kinematics_reaches_the_goal() {
        for goal in [[0.1, 0.1], [-0.15, 0.02], [0.0, -0.19], [0.05, 0.0]] {
            for q in [[0.0, 0.0], [3.0, -1.0], [-7.0, 2.0]] {
                let t = inverse_kinematics(goal, q);
                let tip = fingertip(t);
                let err = (tip[0] - goal[0]).hypot(tip[1] - goal[1]);
                assert!(
                    err < 1e-9,
                    "goal {goal:?} from {q:?}: {t:?} reaches {tip:?}"
                );
                assert!(t[1].abs() <= JOINT1_LIMIT && (t[0] - q[0]).abs() <= PI);
            }
        }
    }

    #[test]
    fn unreachable_goal_gives_the_nearest_pose() {
        // Nearer the base than the arm can fold (|l0 − l1| = 0.01 needs |q1| > 3).
        let t = inverse_kinematics([0.005, 0.0], [0.0, 0.0]);
        assert!(
            (t[1].abs() - (JOINT1_LIMIT - ELBOW_MARGIN)).abs() < 1e-12,
            "{t:?}"
        );
    }
}
