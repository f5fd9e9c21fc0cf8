//! The lander's feedback mappings (`docs/envs.md`, "Feedback mappings").
//!
//! Action space: continuous — UP/DOWN shift the main throttle by ±1, LEFT/RIGHT the lateral
//! one by ∓/±1, two keys combine; discrete — DOWN → 0 (nothing), LEFT → 1, UP → 2, RIGHT → 3.
//! State space: φ = (vertical velocity, angular velocity) = observation dims 3 and 5;
//! UP/DOWN ask for vy ±, LEFT/RIGHT for ω ± (counter-clockwise positive, as obs[5] — Box2D's
//! and rapier's angular velocity is counter-clockwise positive). Fine keys scale by `fine`.

use crate::feedback::{ActionCorrection, FeatureCorrection, FeedbackMap, Key, Keys};

/// The keys the lander gives a meaning to.
const KEYS: [Key; 8] = [
    Key::Left,
    Key::Right,
    Key::Up,
    Key::Down,
    Key::FineLeft,
    Key::FineRight,
    Key::FineUp,
    Key::FineDown,
];

/// Discrete actions per arrow.
const DISCRETE: [(Key, usize); 4] = [
    (Key::Down, 0),
    (Key::Left, 1),
    (Key::Up, 2),
    (Key::Right, 3),
];

/// The lander's mappings, for its discrete or continuous action space.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct LanderFeedback {
    pub continuous: bool,
}

impl FeedbackMap for LanderFeedback {
    fn keys(&self) -> &[Key] {
        &KEYS
    }

    /// Continuous: `Shift` with h = (main, lateral). Discrete: the arrow's action; with
    /// several different arrows held there is no single action, so no correction.
    fn action_correction(&self, keys: Keys, fine: f32) -> Option<ActionCorrection> {
        if self.continuous {
            let h = vec![
                keys.axis(Key::Down, Key::Up, fine),
                keys.axis(Key::Left, Key::Right, fine),
            ];
            ActionCorrection::moving(&h)
        } else {
            let mut arrows = keys
                .iter()
                .map(|k| k.coarse().0)
                .filter_map(|k| DISCRETE.iter().find(|(key, _)| *key == k).map(|&(_, a)| a));
            let first = arrows.next()?;
            arrows
                .all(|a| a == first)
                .then_some(ActionCorrection::Discrete { action: first })
        }
    }

    fn feature_names(&self) -> &[&'static str] {
        &["vertical_velocity", "angular_velocity"]
    }

    fn features(&self, obs: &[f32], out: &mut [f32]) {
        out[0] = obs[3];
        out[1] = obs[5];
    }

    fn feature_inputs(&self) -> Option<&[usize]> {
        Some(&[3, 5])
    }

    /// Per feature the desired change in units of the error constant (±1, ±fine); a feature
    /// whose keys are not held is not corrected.
    fn feature_correction(&self, keys: Keys, fine: f32) -> Option<FeatureCorrection> {
        let vy = keys.axis(Key::Down, Key::Up, fine);
        let w = keys.axis(Key::Right, Key::Left, fine);
        let component = |x: f32| (x != 0.0).then_some(x);
        let correction = vec![component(vy), component(w)];
        correction.iter().any(Option::is_some).then_some(correction)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CONTINUOUS: LanderFeedback = LanderFeedback { continuous: true };
    const DISCRETE_MAP: LanderFeedback = LanderFeedback { continuous: false };

    /// The shift `keys` make; an arrow-less axis is `None` (the agent's value stays).
    fn shift(keys: &[Key]) -> Option<Vec<Option<f32>>> {
        match CONTINUOUS.action_correction(Keys::new(keys), 0.25)? {
            ActionCorrection::Shift { h } => Some(h),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn continuous_keys_shift_main_and_lateral_and_combine() {
        assert_eq!(shift(&[Key::Up]), Some(vec![Some(1.0), None]));
        assert_eq!(shift(&[Key::Down]), Some(vec![Some(-1.0), None]));
        assert_eq!(shift(&[Key::Left]), Some(vec![None, Some(-1.0)]));
        assert_eq!(shift(&[Key::Right]), Some(vec![None, Some(1.0)]));
        assert_eq!(
            shift(&[Key::Up, Key::Left]),
            Some(vec![Some(1.0), Some(-1.0)])
        );
        assert_eq!(
            shift(&[Key::FineDown, Key::Right]),
            Some(vec![Some(-0.25), Some(1.0)])
        );
        assert_eq!(shift(&[]), None);
        assert_eq!(shift(&[Key::Hold]), None);
    }

    #[test]
    fn discrete_keys_choose_the_action() {
        let action = |keys: &[Key]| DISCRETE_MAP.action_correction(Keys::new(keys), 0.25);
        for (key, a) in DISCRETE {
            assert_eq!(
                action(&[key]),
                Some(ActionCorrection::Discrete { action: a })
            );
        }
        assert_eq!(
            action(&[Key::FineLeft]),
            Some(ActionCorrection::Discrete { action: 1 })
        );
        assert_eq!(action(&[Key::Left, Key::Up]), None);
        assert_eq!(action(&[]), None);
    }

    #[test]
    fn state_space_corrects_vertical_and_angular_velocity() {
        let mut phi = [0.0; 2];
        CONTINUOUS.features(&[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0], &mut phi);
        assert_eq!(phi, [3.0, 5.0]);
        let c = |keys: &[Key]| CONTINUOUS.feature_correction(Keys::new(keys), 0.25);
        assert_eq!(c(&[Key::Up]), Some(vec![Some(1.0), None]));
        assert_eq!(c(&[Key::Down]), Some(vec![Some(-1.0), None]));
        // LEFT asks for a counter-clockwise turn: ω (obs[5]) increases.
        assert_eq!(c(&[Key::Left]), Some(vec![None, Some(1.0)]));
        assert_eq!(
            c(&[Key::FineRight, Key::Up]),
            Some(vec![Some(1.0), Some(-0.25)])
        );
        assert_eq!(c(&[]), None);
    }
}
