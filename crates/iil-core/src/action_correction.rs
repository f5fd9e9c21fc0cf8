//! The action-space label mappings of D-COACH (thesis 3.3): how a correction `h` becomes the
//! label `a_target`. The env says what a key means; this turns that meaning into a label.

use serde::{Deserialize, Serialize};

use crate::{Action, ActionSpace, CoreError, action::clip};

/// What a teacher's action-space feedback means (mirrors the env crate's `ActionCorrection`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ActionCorrection {
    /// Per action dimension: `None` keeps the agent's value, `Some(0)` sets it to 0 (a
    /// joint-based keyboard mapping, thesis 3.3.3), `Some(h)` moves it to `a + e·h` (±1 coarse,
    /// ±fine for fine keys); the label is clipped into the box.
    Shift {
        /// The correction per action dimension.
        h: Vec<Option<f32>>,
    },
    /// The label is this discrete action (one-hot, thesis 3.3.2).
    Discrete {
        /// The corrected action.
        action: usize,
    },
    /// The label is the zero action, clipped into the box (the hold / stop key).
    Stop,
}

impl ActionCorrection {
    /// The label for `action` (what the agent executed) under this correction with error
    /// constant `e` (Table 3.1 lines 8–9), in `space`.
    pub fn label(&self, action: &Action, e: f32, space: &ActionSpace) -> Result<Action, CoreError> {
        let refuse = |reason: String| CoreError::Feedback {
            algorithm: "D-COACH",
            feedback: "action-space",
            reason,
        };
        match (self, space, action) {
            (ActionCorrection::Discrete { action: i }, ActionSpace::Discrete { n }, _) => {
                if i < n {
                    Ok(Action::Discrete(*i))
                } else {
                    Err(refuse(format!(
                        "discrete label {i} is not in Discrete({n})"
                    )))
                }
            }
            (
                ActionCorrection::Shift { h },
                ActionSpace::Box { low, high },
                Action::Continuous(a),
            ) => {
                if h.len() != a.len() {
                    return Err(refuse(format!(
                        "h has {} components, the action {}",
                        h.len(),
                        a.len()
                    )));
                }
                let mut target: Vec<f32> = a
                    .iter()
                    .zip(h)
                    .map(|(&a, &h)| match h {
                        None => a,
                        Some(0.0) => 0.0,
                        Some(h) => a + e * h,
                    })
                    .collect();
                clip(&mut target, low, high);
                Ok(Action::Continuous(target))
            }
            (ActionCorrection::Stop, ActionSpace::Box { low, high }, _) => {
                let mut zero = vec![0.0; low.len()];
                clip(&mut zero, low, high);
                Ok(Action::Continuous(zero))
            }
            (correction, space, action) => Err(refuse(format!(
                "{correction:?} does not apply to action {action:?} in {space:?}"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> ActionSpace {
        ActionSpace::uniform_box(2, -1.0, 1.0)
    }

    #[test]
    fn shift_adds_e_h_and_clips() {
        let c = ActionCorrection::Shift {
            h: vec![Some(1.0), Some(-0.25)],
        };
        let a = Action::Continuous(vec![0.8, 0.1]);
        assert_eq!(
            c.label(&a, 0.5, &unit_box()).unwrap(),
            Action::Continuous(vec![1.0, 0.1f32 + 0.5 * -0.25])
        );
    }

    #[test]
    fn reacher_mapping_zeroes_the_other_joint() {
        let c = ActionCorrection::Shift {
            h: vec![Some(1.0), Some(0.0)],
        };
        let a = Action::Continuous(vec![0.2, 0.7]);
        assert_eq!(
            c.label(&a, 0.15, &unit_box()).unwrap(),
            Action::Continuous(vec![0.2f32 + 0.15, 0.0])
        );
        // An uncorrected dimension beside a zeroed one keeps the agent's value.
        let c = ActionCorrection::Shift {
            h: vec![Some(0.0), None],
        };
        assert_eq!(
            c.label(&a, 0.15, &unit_box()).unwrap(),
            Action::Continuous(vec![0.0, 0.7])
        );
    }

    #[test]
    fn stop_is_zero_clipped_into_the_box() {
        let space = ActionSpace::Box {
            low: vec![-1.0, 0.5],
            high: vec![1.0, 2.0],
        };
        let a = Action::Continuous(vec![0.3, 1.0]);
        assert_eq!(
            ActionCorrection::Stop.label(&a, 1.0, &space).unwrap(),
            Action::Continuous(vec![0.0, 0.5])
        );
    }

    #[test]
    fn discrete_label_and_mismatches_are_checked() {
        let space = ActionSpace::Discrete { n: 2 };
        let c = ActionCorrection::Discrete { action: 1 };
        assert_eq!(
            c.label(&Action::Discrete(0), 1.0, &space).unwrap(),
            Action::Discrete(1)
        );
        assert!(
            ActionCorrection::Discrete { action: 2 }
                .label(&Action::Discrete(0), 1.0, &space)
                .is_err()
        );
        assert!(
            ActionCorrection::Stop
                .label(&Action::Discrete(0), 1.0, &space)
                .is_err()
        );
        let shift = ActionCorrection::Shift { h: vec![Some(1.0)] };
        assert!(
            shift
                .label(&Action::Continuous(vec![0.0, 0.0]), 1.0, &unit_box())
                .is_err()
        );
    }
}
