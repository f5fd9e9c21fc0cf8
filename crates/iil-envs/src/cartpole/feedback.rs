//! The cart-pole's feedback mappings (`docs/envs.md`, "Feedback mappings"): LEFT/RIGHT are the
//! two actions in action space and a push of the pole tip's horizontal velocity in state space.

use crate::feedback::{ActionCorrection, FeatureCorrection, FeedbackMap, Key, Keys};

use super::physics::POLE_HALF_LENGTH;

/// LEFT → action 0, RIGHT → action 1; φ = ẋ + 2l·θ̇·cos θ with LEFT/RIGHT → h = ∓1 (fine ∓fine).
#[derive(Clone, Copy, Debug, Default)]
pub struct CartPoleFeedback;

const KEYS: [Key; 4] = [Key::Left, Key::Right, Key::FineLeft, Key::FineRight];
const FEATURES: [&str; 1] = ["pole_tip_x_velocity"];

/// The signed LEFT/RIGHT axis of the held keys (0 when neither or both).
fn left_right(keys: Keys, fine: f32) -> f32 {
    keys.axis(Key::Left, Key::Right, fine)
}

impl FeedbackMap for CartPoleFeedback {
    fn keys(&self) -> &[Key] {
        &KEYS
    }

    fn action_correction(&self, keys: Keys, fine: f32) -> Option<ActionCorrection> {
        let h = left_right(keys, fine);
        (h != 0.0).then(|| ActionCorrection::Discrete {
            action: usize::from(h > 0.0),
        })
    }

    fn feature_names(&self) -> &[&'static str] {
        &FEATURES
    }

    fn features(&self, obs: &[f32], out: &mut [f32]) {
        let (x_dot, theta, theta_dot) = (obs[1], obs[2], obs[3]);
        out[0] = x_dot + 2.0 * POLE_HALF_LENGTH * theta_dot * theta.cos();
    }

    fn feature_inputs(&self) -> Option<&[usize]> {
        Some(&[1, 2, 3])
    }

    fn feature_correction(&self, keys: Keys, fine: f32) -> Option<FeatureCorrection> {
        let h = left_right(keys, fine);
        (h != 0.0).then(|| vec![Some(h)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FINE: f32 = 0.25;

    fn action(keys: &[Key]) -> Option<ActionCorrection> {
        CartPoleFeedback.action_correction(Keys::new(keys), FINE)
    }

    fn feature(keys: &[Key]) -> Option<FeatureCorrection> {
        CartPoleFeedback.feature_correction(Keys::new(keys), FINE)
    }

    #[test]
    fn left_and_right_are_the_two_actions() {
        assert_eq!(
            action(&[Key::Left]),
            Some(ActionCorrection::Discrete { action: 0 })
        );
        assert_eq!(
            action(&[Key::Right]),
            Some(ActionCorrection::Discrete { action: 1 })
        );
        assert_eq!(
            action(&[Key::FineLeft]),
            Some(ActionCorrection::Discrete { action: 0 })
        );
        assert_eq!(
            action(&[Key::FineRight]),
            Some(ActionCorrection::Discrete { action: 1 })
        );
    }

    #[test]
    fn no_key_opposite_keys_and_foreign_keys_mean_nothing() {
        assert_eq!(action(&[]), None);
        assert_eq!(action(&[Key::Left, Key::Right]), None);
        assert_eq!(action(&[Key::Up, Key::Hold]), None);
        assert_eq!(feature(&[]), None);
        assert_eq!(feature(&[Key::Left, Key::Right]), None);
        assert_eq!(feature(&[Key::Down, Key::Nothing]), None);
    }

    #[test]
    fn state_space_keys_move_the_tip_velocity() {
        assert_eq!(feature(&[Key::Left]), Some(vec![Some(-1.0)]));
        assert_eq!(feature(&[Key::Right]), Some(vec![Some(1.0)]));
        assert_eq!(feature(&[Key::FineLeft]), Some(vec![Some(-FINE)]));
        assert_eq!(feature(&[Key::FineRight]), Some(vec![Some(FINE)]));
    }

    #[test]
    fn tip_velocity_is_cart_velocity_plus_pole_swing() {
        let mut phi = [0.0];
        CartPoleFeedback.features(&[0.3, 0.7, 0.0, 0.0], &mut phi);
        assert_eq!(phi[0], 0.7);
        CartPoleFeedback.features(&[0.0, 0.0, 0.0, 2.0], &mut phi);
        assert!((phi[0] - 2.0).abs() < 1e-6, "{}", phi[0]);
        let theta: f32 = 0.2;
        CartPoleFeedback.features(&[-1.0, 0.5, theta, -1.5], &mut phi);
        let expected = 0.5 + 2.0 * 0.5 * -1.5 * theta.cos();
        assert!((phi[0] - expected).abs() < 1e-6, "{} vs {expected}", phi[0]);
        assert_eq!(CartPoleFeedback.feature_names().len(), 1);
    }
}
