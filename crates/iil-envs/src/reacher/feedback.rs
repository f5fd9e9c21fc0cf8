//! Reacher's feedback mappings (`docs/envs.md`, "Feedback mappings"): the thesis' joint-based
//! keyboard mapping in action space, and the fingertip position in state space.

use super::arm::fingertip_from_trig;
use crate::{ActionCorrection, FeatureCorrection, FeedbackMap, Key, Keys};

/// Reacher's keys.
///
/// Action space (D-COACH), deliberately joint-based as in the thesis: LEFT / RIGHT move a0
/// (the shoulder) by ±e and zero a1; UP / DOWN move a1 (the elbow) by ±e and zero a0; HOLD is
/// the stop label a = 0. Keys on both axes combine, and then neither is zeroed.
///
/// State space (TIPS): φ = fingertip (x, y), by forward kinematics from obs dims 0–3 (so it
/// works with the goal hidden); LEFT / RIGHT: x ∓ e, UP / DOWN: y ± e, and the axis without a
/// key stays where it is (as the thesis code, 4.4.2: after LEFT, `state_corrected[1] =
/// state_y`), so a correction of one axis does not leave the encoder free to move the other;
/// HOLD: φ stays. Fine keys scale by `fine` in both spaces.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct ReacherFeedback;

const KEYS: [Key; 9] = [
    Key::Left,
    Key::Right,
    Key::Up,
    Key::Down,
    Key::FineLeft,
    Key::FineRight,
    Key::FineUp,
    Key::FineDown,
    Key::Hold,
];

impl FeedbackMap for ReacherFeedback {
    fn keys(&self) -> &[Key] {
        &KEYS
    }

    fn action_correction(&self, keys: Keys, fine: f32) -> Option<ActionCorrection> {
        if keys.contains(Key::Hold) {
            return Some(ActionCorrection::Stop);
        }
        let h = vec![
            keys.axis(Key::Right, Key::Left, fine),
            keys.axis(Key::Down, Key::Up, fine),
        ];
        ActionCorrection::joints(&h)
    }

    fn feature_names(&self) -> &[&'static str] {
        &["fingertip_x", "fingertip_y"]
    }

    fn features(&self, obs: &[f32], out: &mut [f32]) {
        let o = |i: usize| obs[i] as f64;
        let tip = fingertip_from_trig([o(0), o(1)], [o(2), o(3)]);
        out[0] = tip[0] as f32;
        out[1] = tip[1] as f32;
    }

    fn feature_inputs(&self) -> Option<&[usize]> {
        Some(&[0, 1, 2, 3])
    }

    fn feature_correction(&self, keys: Keys, fine: f32) -> Option<FeatureCorrection> {
        if keys.contains(Key::Hold) {
            return Some(vec![Some(0.0), Some(0.0)]);
        }
        let h = [
            keys.axis(Key::Left, Key::Right, fine),
            keys.axis(Key::Down, Key::Up, fine),
        ];
        h.iter()
            .any(|&x| x != 0.0)
            .then(|| h.iter().map(|&x| Some(x)).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shift(h: [f32; 2]) -> Option<ActionCorrection> {
        Some(ActionCorrection::Shift {
            h: h.iter().map(|&x| Some(x)).collect(),
        })
    }

    #[test]
    fn action_keys_are_joint_based() {
        let f = ReacherFeedback;
        let c = |keys: &[Key]| f.action_correction(Keys::new(keys), 0.25);
        assert_eq!(c(&[Key::Left]), shift([1.0, 0.0]));
        assert_eq!(c(&[Key::Right]), shift([-1.0, 0.0]));
        assert_eq!(c(&[Key::Up]), shift([0.0, 1.0]));
        assert_eq!(c(&[Key::Down]), shift([0.0, -1.0]));
        assert_eq!(c(&[Key::FineLeft]), shift([0.25, 0.0]));
        assert_eq!(c(&[Key::FineDown]), shift([0.0, -0.25]));
        assert_eq!(c(&[Key::Left, Key::Up]), shift([1.0, 1.0]));
        assert_eq!(c(&[Key::Hold]), Some(ActionCorrection::Stop));
        assert_eq!(c(&[Key::Hold, Key::Left]), Some(ActionCorrection::Stop));
        assert_eq!(c(&[]), None);
        assert_eq!(c(&[Key::Left, Key::Right]), None);
        assert_eq!(c(&[Key::Nothing]), None);
    }

    #[test]
    fn state_keys_move_the_fingertip() {
        let f = ReacherFeedback;
        let c = |keys: &[Key]| f.feature_correction(Keys::new(keys), 0.25);
        // The axis without a key is held where it is (h = 0), not left free.
        assert_eq!(c(&[Key::Left]), Some(vec![Some(-1.0), Some(0.0)]));
        assert_eq!(c(&[Key::Right]), Some(vec![Some(1.0), Some(0.0)]));
        assert_eq!(c(&[Key::Up]), Some(vec![Some(0.0), Some(1.0)]));
        assert_eq!(c(&[Key::Down]), Some(vec![Some(0.0), Some(-1.0)]));
        assert_eq!(
            c(&[Key::Left, Key::Right, Key::Up]),
            Some(vec![Some(0.0), Some(1.0)])
        );
        assert_eq!(
            c(&[Key::FineRight, Key::Up]),
            Some(vec![Some(0.25), Some(1.0)])
        );
        assert_eq!(c(&[Key::Hold]), Some(vec![Some(0.0), Some(0.0)]));
        assert_eq!(c(&[]), None);
    }

    #[test]
    fn features_are_the_fingertip_from_cos_sin() {
        let f = ReacherFeedback;
        let mut out = [0.0f32; 2];
        // Stretched along +x: fingertip at (0.21, 0); the goal dims (hidden or not) are ignored.
        f.features(
            &[1.0, 1.0, 0.0, 0.0, 9.0, 9.0, 0.0, 0.0, 9.0, 9.0],
            &mut out,
        );
        assert!(
            (out[0] - 0.21).abs() < 1e-7 && out[1].abs() < 1e-7,
            "{out:?}"
        );
        // q0 = 90°, q1 = −90°: link0 up the y axis, link1 along +x.
        f.features(
            &[0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            &mut out,
        );
        assert!(
            (out[0] - 0.11).abs() < 1e-7 && (out[1] - 0.1).abs() < 1e-7,
            "{out:?}"
        );
    }
}
