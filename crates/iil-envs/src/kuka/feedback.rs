//! KukaReach's feedback mapping: one key per direction of the end effector.
//!
//! | key             | direction | discrete label | continuous correction |
//! |-----------------|-----------|----------------|-----------------------|
//! | Left / Right    | −x / +x   | 0 / 1          | a_x ∓ e               |
//! | Back / Forward  | −y / +y   | 2 / 3          | a_y ∓ e               |
//! | Down / Up       | −z / +z   | 4 / 5          | a_z ∓ e               |
//! | Hold            | stay      | none           | a = 0 (stop)          |
//!
//! Fine keys (`FineLeft` ...) give e times the fine ratio in the continuous variant and the
//! same label as the coarse key in the discrete one. In the discrete variant keys on two axes
//! at once name no single action and give no label. In state space (vector observations only)
//! φ is the end-effector position and a key asks to move its coordinate by ±e.

use crate::{ActionCorrection, FeatureCorrection, FeedbackMap, Key, Keys};

/// Offset of the end-effector position in the vector observation.
pub const EE_OFFSET: usize = 7;

const KEYS: [Key; 11] = [
    Key::Left,
    Key::Right,
    Key::Back,
    Key::Forward,
    Key::Down,
    Key::Up,
    Key::FineLeft,
    Key::FineRight,
    Key::FineDown,
    Key::FineUp,
    Key::Hold,
];

/// The mapping for one variant.
#[derive(Clone, Debug)]
pub struct KukaFeedback {
    /// Continuous (Cartesian velocity) or discrete actions.
    pub continuous: bool,
    /// φ is defined (vector observations).
    pub has_features: bool,
}

/// The signed direction of the held keys per axis (x, y, z).
fn directions(keys: Keys, fine: f32) -> [f32; 3] {
    [
        keys.axis(Key::Left, Key::Right, fine),
        keys.axis(Key::Back, Key::Forward, fine),
        keys.axis(Key::Down, Key::Up, fine),
    ]
}

impl FeedbackMap for KukaFeedback {
    fn keys(&self) -> &[Key] {
        &KEYS
    }

    fn action_correction(&self, keys: Keys, fine: f32) -> Option<ActionCorrection> {
        if keys.contains(Key::Hold) {
            return self.continuous.then_some(ActionCorrection::Stop);
        }
        let h = directions(keys, fine);
        if self.continuous {
            return ActionCorrection::moving(&h);
        }
        let mut moved = h.iter().enumerate().filter(|(_, v)| **v != 0.0);
        match (moved.next(), moved.next()) {
            (Some((axis, v)), None) => Some(ActionCorrection::Discrete {
                action: 2 * axis + usize::from(*v > 0.0),
            }),
            _ => None,
        }
    }

    fn feature_names(&self) -> &[&'static str] {
        if self.has_features {
            &["ee_x", "ee_y", "ee_z"]
        } else {
            &[]
        }
    }

    fn features(&self, obs: &[f32], out: &mut [f32]) {
        if self.has_features {
            out.copy_from_slice(&obs[EE_OFFSET..EE_OFFSET + 3]);
        }
    }

    fn feature_inputs(&self) -> Option<&[usize]> {
        const EE: [usize; 3] = [EE_OFFSET, EE_OFFSET + 1, EE_OFFSET + 2];
        Some(if self.has_features { &EE } else { &[] })
    }

    fn feature_correction(&self, keys: Keys, fine: f32) -> Option<FeatureCorrection> {
        if !self.has_features {
            return None;
        }
        if keys.contains(Key::Hold) {
            return Some(vec![Some(0.0); 3]);
        }
        let h = directions(keys, fine);
        h.iter()
            .any(|&v| v != 0.0)
            .then(|| h.iter().map(|&v| (v != 0.0).then_some(v)).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_key_labels_its_discrete_action() {
        let map = KukaFeedback {
            continuous: false,
            has_features: false,
        };
        let cases = [
            (Key::Left, 0),
            (Key::Right, 1),
            (Key::Back, 2),
            (Key::Forward, 3),
            (Key::Down, 4),
            (Key::Up, 5),
            (Key::FineUp, 5),
        ];
        for (key, action) in cases {
            assert_eq!(
                map.action_correction(Keys::new(&[key]), 0.25),
                Some(ActionCorrection::Discrete { action }),
                "{key:?}"
            );
        }
        assert_eq!(
            map.action_correction(Keys::new(&[Key::Left, Key::Up]), 0.25),
            None
        );
        assert_eq!(map.action_correction(Keys::new(&[Key::Hold]), 0.25), None);
        assert_eq!(map.feature_correction(Keys::new(&[Key::Left]), 0.25), None);
    }

    #[test]
    fn continuous_keys_shift_their_axis() {
        let map = KukaFeedback {
            continuous: true,
            has_features: true,
        };
        assert_eq!(
            map.action_correction(Keys::new(&[Key::Forward, Key::FineDown]), 0.25),
            Some(ActionCorrection::Shift {
                h: vec![None, Some(1.0), Some(-0.25)],
            })
        );
        assert_eq!(
            map.action_correction(Keys::new(&[Key::Hold]), 0.25),
            Some(ActionCorrection::Stop)
        );
        assert_eq!(
            map.feature_correction(Keys::new(&[Key::Right]), 0.25),
            Some(vec![Some(1.0), None, None])
        );
        let mut phi = [0.0; 3];
        let obs: Vec<f32> = (0..13).map(|i| i as f32).collect();
        map.features(&obs, &mut phi);
        assert_eq!(phi, [7.0, 8.0, 9.0]);
    }
}
