//! Feedback on the wire: the `ready` message of a run, and the conversions between the
//! protocol's `feedback` / `intervene` / keys and the core's [`Feedback`], both ways.
//!
//! An action correction's h travels as one component per action dimension: `null` is "not
//! corrected" (the dimension keeps the agent's action), `0` "set this dimension to 0" (a
//! joint-based keyboard mapping, thesis 3.3.3), and all `0` the hold / stop key. A discrete
//! correction is `[k]`; a state correction is h per feature of φ as it is.

use iil_core::{Action, ActionCorrection, Feedback, FeedbackKind};
use iil_envs::{Env, Keys, Space};

use crate::convert::{action_correction, to_core_action, to_env_action};
use crate::keys::KeyInput;
use crate::protocol::{Clock, FeedbackSpace, KeyMeaning, PROTOCOL_VERSION, Ready, TeacherMessage};
use crate::run_config::ResolvedRun;

/// What `feedback` messages must look like for `run`'s algorithm in `env`.
pub fn feedback_space(run: &ResolvedRun, env: &dyn Env) -> FeedbackSpace {
    match run.algorithm.name().feedback() {
        FeedbackKind::Action => match &env.spec().action_space {
            Space::Discrete { n } => FeedbackSpace::DiscreteAction { n: *n },
            space => FeedbackSpace::Action {
                names: (0..space_dim(space)).map(|i| format!("a{i}")).collect(),
            },
        },
        FeedbackKind::State => FeedbackSpace::State {
            features: env
                .feedback()
                .feature_names()
                .iter()
                .map(|s| s.to_string())
                .collect(),
        },
        FeedbackKind::Intervention => FeedbackSpace::Intervention,
    }
}

fn space_dim(space: &Space) -> usize {
    match space {
        Space::Box { low, .. } => low.len(),
        _ => 1,
    }
}

/// The `ready` message of `run` in `env` with `clock`.
pub fn ready(run: &ResolvedRun, env: &dyn Env, clock: Clock) -> Ready {
    let spec = env.spec();
    let keys = env.feedback().keys().iter().map(|&k| KeyInput::Feedback(k));
    let feedback = feedback_space(run, env);
    Ready {
        protocol: PROTOCOL_VERSION,
        env: spec.id.to_string(),
        observation_space: finite(&spec.observation_space),
        action_space: finite(&spec.action_space),
        state_names: spec.state_names.iter().map(|s| s.to_string()).collect(),
        key_meanings: key_meanings(&feedback, env, run.teacher.fine),
        feedback,
        keys: keys.chain(std::iter::once(KeyInput::Restart)).collect(),
        clock,
        late_ticks: run.credit_delay as u64,
    }
}

/// What each of the env's keys does, pressed alone, in the feedback space `space` (the key
/// help a client shows): the correction the key mapping makes of it, in the space's names.
pub fn key_meanings(space: &FeedbackSpace, env: &dyn Env, fine: f32) -> Vec<KeyMeaning> {
    const STOP: &str = "the zero action (stop, stay)";
    let named = |names: &[String], h: &[Option<f32>]| -> String {
        if h.iter().all(|v| *v == Some(0.0)) {
            return STOP.into();
        }
        let parts: Vec<String> = names
            .iter()
            .zip(h)
            .filter_map(|(name, v)| match v {
                Some(0.0) => Some(format!("{name} = 0")),
                Some(v) => Some(format!("{name} {v:+}")),
                None => None,
            })
            .collect();
        parts.join(", ")
    };
    let meaning = |feedback: Option<Feedback>| match (feedback, space) {
        (None, _) => "nothing".to_string(),
        (Some(Feedback::Action(ActionCorrection::Discrete { action })), _) => {
            format!("action {action}")
        }
        (Some(Feedback::Action(ActionCorrection::Stop)), _) => STOP.into(),
        (
            Some(Feedback::Action(ActionCorrection::Shift { h })),
            FeedbackSpace::Action { names },
        ) => named(names, &h),
        (Some(Feedback::State(h)), FeedbackSpace::State { features }) => named(features, &h),
        (Some(Feedback::Intervention(action)), _) => {
            format!("take the action {}", to_env_action(&action))
        }
        // A mapping answers in its space's kind (`from_keys`).
        (Some(other), _) => format!("{other:?}"),
    };
    let keys = env.feedback().keys().iter().map(|&key| KeyMeaning {
        key: KeyInput::Feedback(key),
        meaning: meaning(from_keys(Keys::new(&[key]), space, env, fine)),
    });
    let restart = KeyMeaning {
        key: KeyInput::Restart,
        meaning: "end the episode".into(),
    };
    keys.chain(std::iter::once(restart)).collect()
}

/// `space` with infinite bounds as ±f32::MAX (as Gymnasium writes them): JSON has no infinity.
fn finite(space: &Space) -> Space {
    let clamp = |v: &[f32]| v.iter().map(|x| x.clamp(f32::MIN, f32::MAX)).collect();
    match space {
        Space::Box { low, high } => Space::Box {
            low: clamp(low),
            high: clamp(high),
        },
        other => other.clone(),
    }
}

/// The core feedback a checked `feedback` h means in `space` (`None` for an intervention
/// space, which takes no `feedback`).
pub fn from_h(h: &[Option<f32>], space: &FeedbackSpace) -> Option<Feedback> {
    Some(match space {
        FeedbackSpace::DiscreteAction { .. } => Feedback::Action(ActionCorrection::Discrete {
            action: h.first().copied().flatten().unwrap_or(0.0) as usize,
        }),
        FeedbackSpace::Action { .. } if h.iter().all(|x| *x == Some(0.0)) => {
            Feedback::Action(ActionCorrection::Stop)
        }
        FeedbackSpace::Action { .. } => Feedback::Action(ActionCorrection::Shift { h: h.to_vec() }),
        FeedbackSpace::State { .. } => Feedback::State(h.to_vec()),
        FeedbackSpace::Intervention => return None,
    })
}

/// The message a teacher sends for `feedback` at `step` (the inverse of [`from_h`]).
pub fn to_message(step: u64, feedback: &Feedback, dim: usize) -> TeacherMessage {
    let h = match feedback {
        Feedback::Intervention(action) => {
            return TeacherMessage::Intervene {
                step,
                action: to_env_action(action),
            };
        }
        Feedback::State(h) => h.clone(),
        Feedback::Action(ActionCorrection::Discrete { action }) => vec![Some(*action as f32)],
        Feedback::Action(ActionCorrection::Stop) => vec![Some(0.0); dim],
        Feedback::Action(ActionCorrection::Shift { h }) => h.clone(),
    };
    TeacherMessage::Feedback { step, h }
}

/// What the held `keys` mean in `space` for `env` (`None`: nothing). For an intervention
/// space, the keys drive the env: a discrete key's action, or per dimension the bound the
/// arrow points to (0 for no arrow, the zero action for hold).
pub fn from_keys(keys: Keys, space: &FeedbackSpace, env: &dyn Env, fine: f32) -> Option<Feedback> {
    if keys.is_empty() {
        return None;
    }
    let map = env.feedback();
    match space {
        FeedbackSpace::State { .. } => map.feature_correction(keys, fine).map(Feedback::State),
        FeedbackSpace::Action { .. } | FeedbackSpace::DiscreteAction { .. } => map
            .action_correction(keys, fine)
            .map(|c| Feedback::Action(action_correction(c))),
        FeedbackSpace::Intervention => {
            let correction = action_correction(map.action_correction(keys, fine)?);
            let action = match (correction, &env.spec().action_space) {
                (ActionCorrection::Discrete { action }, _) => Action::Discrete(action),
                (ActionCorrection::Shift { h }, Space::Box { low, high }) => Action::Continuous(
                    h.iter()
                        .zip(low.iter().zip(high))
                        .map(|(h, (&l, &u))| {
                            let h = h.unwrap_or(0.0);
                            (h * if h > 0.0 { u } else { -l }).clamp(l, u)
                        })
                        .collect(),
                ),
                (_, space) => to_core_action(&space_zero(space)),
            };
            Some(Feedback::Intervention(action))
        }
    }
}

/// The zero action of a space (the first action of a discrete one).
fn space_zero(space: &Space) -> iil_envs::Action {
    match space {
        Space::Box { low, high } => iil_envs::Action::Continuous(
            low.iter()
                .zip(high)
                .map(|(&l, &u)| 0.0f32.clamp(l, u))
                .collect(),
        ),
        _ => iil_envs::Action::Discrete(0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corrections_survive_the_wire() {
        let space = FeedbackSpace::Action {
            names: vec!["a0".into(), "a1".into()],
        };
        let cases = [
            ActionCorrection::Shift {
                h: vec![Some(1.0), None],
            },
            ActionCorrection::Shift {
                h: vec![Some(-0.25), Some(0.0)],
            },
            ActionCorrection::Shift {
                h: vec![Some(0.0), None],
            },
            ActionCorrection::Stop,
        ];
        for c in cases {
            let f = Feedback::Action(c);
            let TeacherMessage::Feedback { h, .. } = to_message(3, &f, 2) else {
                panic!()
            };
            assert_eq!(from_h(&h, &space), Some(f));
        }
        let discrete = Feedback::Action(ActionCorrection::Discrete { action: 1 });
        let TeacherMessage::Feedback { h, .. } = to_message(0, &discrete, 1) else {
            panic!()
        };
        let n = FeedbackSpace::DiscreteAction { n: 2 };
        assert_eq!(from_h(&h, &n), Some(discrete));
        let state = Feedback::State(vec![Some(1.0), None]);
        let TeacherMessage::Feedback { h, .. } = to_message(0, &state, 1) else {
            panic!()
        };
        let features = FeedbackSpace::State {
            features: vec!["x".into(), "y".into()],
        };
        assert_eq!(from_h(&h, &features), Some(state));
    }
}
