//! The two-level keys and the hold signal of thesis 5.3.3, as a person at Reacher's state-space
//! keyboard uses them: far from the goal the coarse arrows, near it the fine ones, on it HOLD
//! (stay here). The choice is one of 25 key combinations, so the person model treats it as a
//! discrete choice (p, delay, press duration; an error is another combination).

use iil_envs::{Key, Keys};

/// Key combinations: 5 per axis (none, coarse −, coarse +, fine −, fine +); index 0, no key
/// on either axis, is HOLD.
pub(super) const COMBINATIONS: usize = 25;

/// The combination a person chooses for `offset` = goal − fingertip (x, y): per axis no key
/// within `dead_zone`, a fine key within `near`, a coarse key beyond; HOLD when neither axis
/// needs a key.
pub(super) fn choose(offset: &[f32], dead_zone: f32, near: f32) -> usize {
    let axis = |v: f32| match v.abs() {
        a if a <= dead_zone => 0,
        a if a <= near => 3 + usize::from(v > 0.0),
        _ => 1 + usize::from(v > 0.0),
    };
    5 * axis(offset[0]) + axis(offset[1])
}

/// The keys of combination `index` (x: LEFT / RIGHT, y: DOWN / UP, with their fine keys).
pub(super) fn keys(index: usize) -> Keys {
    if index == 0 {
        return Keys::new(&[Key::Hold]);
    }
    let x = [
        None,
        Some(Key::Left),
        Some(Key::Right),
        Some(Key::FineLeft),
        Some(Key::FineRight),
    ];
    let y = [
        None,
        Some(Key::Down),
        Some(Key::Up),
        Some(Key::FineDown),
        Some(Key::FineUp),
    ];
    let pressed: Vec<Key> = [x[index / 5], y[index % 5]].into_iter().flatten().collect();
    Keys::new(&pressed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coarse_far_fine_near_hold_on_the_goal() {
        let (dz, near) = (0.01, 0.05);
        assert_eq!(
            keys(choose(&[0.2, -0.2], dz, near)),
            Keys::new(&[Key::Right, Key::Down])
        );
        assert_eq!(
            keys(choose(&[-0.03, 0.0], dz, near)),
            Keys::new(&[Key::FineLeft])
        );
        assert_eq!(
            keys(choose(&[0.0, 0.04], dz, near)),
            Keys::new(&[Key::FineUp])
        );
        assert_eq!(
            keys(choose(&[0.005, -0.005], dz, near)),
            Keys::new(&[Key::Hold])
        );
        for index in 0..COMBINATIONS {
            assert!(!keys(index).is_empty());
        }
    }
}
