//! The knobs of a simulated person (`docs/teachers.md`, "The person model"), and the two presets
//! every scenario uses (`docs/experiments.md`, "The two teachers").

use serde::{Deserialize, Serialize};

/// A bad person-model setting; the message names the key and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("person model: {key} = {value} is invalid: {reason}")]
pub struct PersonError {
    /// The knob (`p0`, `decay`, ...).
    pub key: &'static str,
    /// Its bad value.
    pub value: String,
    /// Why it is bad.
    pub reason: &'static str,
}

/// How an imperfect person gives feedback. Every knob is neutral by default: a person who
/// always answers, with no dead zone, no errors, no delay, and taps (one step per press).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PersonModel {
    /// Feedback probability at step 0: p(t) = p0 · exp(−decay · t), t the global step.
    pub p0: f64,
    /// The decay k of the feedback probability (0: constant p0). The D-COACH code uses 3e-4.
    pub decay: f64,
    /// No feedback on a component whose difference is at most this (continuous signals).
    pub dead_zone: f32,
    /// Probability that a feedback component is flipped (discrete: a wrong action is given).
    pub error_rate: f64,
    /// Reaction delay in steps: the decision at step t is made on what was shown at t − delay.
    pub delay: usize,
    /// Once given, a signal is held for this many steps (1: a tap).
    pub press_steps: usize,
}

impl Default for PersonModel {
    fn default() -> Self {
        PersonModel {
            p0: 1.0,
            decay: 0.0,
            dead_zone: 0.0,
            error_rate: 0.0,
            delay: 0,
            press_steps: 1,
        }
    }
}

/// The named person models of `docs/experiments.md` ("The two teachers").
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// The expert as a perfect corrector: p = 0.6, dead zone 0.1, no error, no delay.
    Oracle,
    /// A person: the oracle with a 10% error rate and 10 steps (0.2 s at 50 Hz) of delay.
    Person,
}

impl Preset {
    /// The config / CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Oracle => "oracle",
            Preset::Person => "person",
        }
    }

    /// The preset's person model.
    pub fn model(self) -> PersonModel {
        match self {
            Preset::Oracle => PersonModel::oracle(),
            Preset::Person => PersonModel::person(),
        }
    }
}

impl PersonModel {
    /// The `oracle` preset.
    pub fn oracle() -> Self {
        PersonModel {
            p0: 0.6,
            dead_zone: 0.1,
            ..PersonModel::default()
        }
    }

    /// The `person` preset.
    pub fn person() -> Self {
        PersonModel {
            error_rate: 0.1,
            delay: 10,
            ..PersonModel::oracle()
        }
    }

    /// The feedback probability p(t) at global step `t`.
    pub fn feedback_probability(&self, t: u64) -> f64 {
        self.p0 * (-self.decay * t as f64).exp()
    }

    /// Checks every knob's range.
    pub fn validate(&self) -> Result<(), PersonError> {
        let bad = |key, value: String, reason| Err(PersonError { key, value, reason });
        if !(0.0..=1.0).contains(&self.p0) {
            return bad(
                "p0",
                self.p0.to_string(),
                "a probability must lie in [0, 1]",
            );
        }
        if !(self.decay.is_finite() && self.decay >= 0.0) {
            return bad("decay", self.decay.to_string(), "must be finite and >= 0");
        }
        if !(self.dead_zone.is_finite() && self.dead_zone >= 0.0) {
            return bad(
                "dead_zone",
                self.dead_zone.to_string(),
                "must be finite and >= 0",
            );
        }
        if !(0.0..=1.0).contains(&self.error_rate) {
            return bad(
                "error_rate",
                self.error_rate.to_string(),
                "a probability must lie in [0, 1]",
            );
        }
        if self.press_steps == 0 {
            return bad("press_steps", "0".into(), "a press lasts at least 1 step");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_as_experiments_md() {
        let o = Preset::Oracle.model();
        assert_eq!(
            (o.p0, o.decay, o.dead_zone, o.error_rate, o.delay),
            (0.6, 0.0, 0.1, 0.0, 0)
        );
        let p = Preset::Person.model();
        assert_eq!(
            (p.p0, p.dead_zone, p.error_rate, p.delay),
            (0.6, 0.1, 0.1, 10)
        );
        assert!(o.validate().is_ok() && p.validate().is_ok());
        assert_eq!(
            serde_json::to_string(&Preset::Person).unwrap(),
            "\"person\""
        );
    }

    #[test]
    fn probability_decays_exponentially() {
        let m = PersonModel {
            p0: 0.6,
            decay: 3e-4,
            ..PersonModel::default()
        };
        assert_eq!(m.feedback_probability(0), 0.6);
        assert!((m.feedback_probability(1000) - 0.6 * (-0.3f64).exp()).abs() < 1e-12);
    }

    #[test]
    fn bad_values_name_their_key() {
        let cases = [
            (
                PersonModel {
                    p0: 1.5,
                    ..Default::default()
                },
                "p0",
            ),
            (
                PersonModel {
                    decay: -1.0,
                    ..Default::default()
                },
                "decay",
            ),
            (
                PersonModel {
                    dead_zone: f32::NAN,
                    ..Default::default()
                },
                "dead_zone",
            ),
            (
                PersonModel {
                    error_rate: -0.1,
                    ..Default::default()
                },
                "error_rate",
            ),
            (
                PersonModel {
                    press_steps: 0,
                    ..Default::default()
                },
                "press_steps",
            ),
        ];
        for (model, key) in cases {
            let e = model.validate().unwrap_err();
            assert_eq!(e.key, key);
            assert!(e.to_string().contains(key), "{e}");
        }
        let e = serde_json::from_str::<PersonModel>(r#"{"p0": 0.5, "delai": 3}"#).unwrap_err();
        assert!(e.to_string().contains("delai"), "{e}");
    }
}
