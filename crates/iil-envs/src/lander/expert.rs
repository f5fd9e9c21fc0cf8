//! The expert: Gymnasium's `heuristic` lander controller (a PD controller on the observation
//! towards the pad), ported unchanged.

/// What the heuristic wants to change: positive `angle` turns counter-clockwise, positive
/// `hover` climbs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Todo {
    pub angle: f32,
    pub hover: f32,
}

/// Gymnasium's `heuristic`: aim the angle at the centre (at most 0.4 rad), hover at a height
/// proportional to the horizontal offset; once a leg touches, only brake the fall.
pub(super) fn heuristic(s: &[f32; 8]) -> Todo {
    let angle_targ = (s[0] * 0.5 + s[2] * 1.0).clamp(-0.4, 0.4);
    let hover_targ = 0.55 * s[0].abs();
    let touching = s[6] != 0.0 || s[7] != 0.0;
    if touching {
        Todo {
            angle: 0.0,
            hover: -s[3] * 0.5,
        }
    } else {
        Todo {
            angle: (angle_targ - s[4]) * 0.5 - s[5] * 1.0,
            hover: (hover_targ - s[1]) * 0.5 - s[3] * 0.5,
        }
    }
}

/// The heuristic's discrete action: main engine if climbing matters most, else a side engine.
pub(super) fn discrete_action(todo: Todo) -> usize {
    if todo.hover > todo.angle.abs() && todo.hover > 0.05 {
        2
    } else if todo.angle < -0.05 {
        3
    } else if todo.angle > 0.05 {
        1
    } else {
        0
    }
}

/// The heuristic's continuous action `[main, lateral]`.
pub(super) fn continuous_action(todo: Todo) -> [f32; 2] {
    [todo.hover * 20.0 - 1.0, -todo.angle * 20.0].map(|a| a.clamp(-1.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn falling_fast_fires_the_main_engine() {
        let s = [0.0, 0.2, 0.0, -0.5, 0.0, 0.0, 0.0, 0.0];
        let todo = heuristic(&s);
        assert_eq!(discrete_action(todo), 2);
        assert_eq!(continuous_action(todo)[0], 1.0);
    }

    #[test]
    fn tilted_left_fires_the_right_engine() {
        // Angle +0.3 (counter-clockwise): turn back clockwise with the right engine (3).
        let s = [0.0, 1.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0];
        let todo = heuristic(&s);
        assert!(todo.angle < 0.0);
        assert_eq!(discrete_action(todo), 3);
        assert_eq!(continuous_action(todo)[1], 1.0);
        let mirrored = heuristic(&[0.0, 1.0, 0.0, 0.0, -0.3, 0.0, 0.0, 0.0]);
        assert_eq!(discrete_action(mirrored), 1);
    }

    #[test]
    fn after_touchdown_only_the_fall_is_braked() {
        let s = [0.3, 0.0, 0.2, -0.2, 0.2, 0.1, 1.0, 0.0];
        let todo = heuristic(&s);
        assert_eq!(todo.angle, 0.0);
        assert!((todo.hover - 0.1).abs() < 1e-6);
    }
}
