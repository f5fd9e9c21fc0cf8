//! A teacher's configuration: its kind, the person model (a preset and overrides of its knobs)
//! and the knobs of the kinds that have them.

use std::fmt;

use iil_core::FeedbackKind;
use iil_envs::Env;
use serde::{Deserialize, Serialize};

use super::{ActionCorrector, DirectController, Intervener, NaiveKeyboard, StateCorrector};
use crate::contract::{Teacher, TeacherError};
use crate::person::{Person, PersonModel, Preset};

/// The five scripted teachers of `docs/teachers.md`, "Scripted teachers".
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TeacherKind {
    /// Corrections in action space from the expert's action (D-COACH).
    ActionCorrector,
    /// A non-expert's keys from the goal's Cartesian direction (D-COACH on Reacher).
    NaiveKeyboard,
    /// Corrections in state space from the expert's next state (TIPS).
    StateCorrector,
    /// Takes over with the expert's action (HG-DAgger).
    Intervener,
    /// Drives the env itself with its keys (the direct-control comparison).
    DirectController,
}

impl TeacherKind {
    /// Every kind.
    pub const ALL: [TeacherKind; 5] = [
        TeacherKind::ActionCorrector,
        TeacherKind::NaiveKeyboard,
        TeacherKind::StateCorrector,
        TeacherKind::Intervener,
        TeacherKind::DirectController,
    ];

    /// The feedback this teacher gives.
    pub fn feedback(self) -> FeedbackKind {
        match self {
            TeacherKind::ActionCorrector | TeacherKind::NaiveKeyboard => FeedbackKind::Action,
            TeacherKind::StateCorrector => FeedbackKind::State,
            TeacherKind::Intervener | TeacherKind::DirectController => FeedbackKind::Intervention,
        }
    }

    /// The config / CLI name (`action_corrector`, ...).
    pub fn name(self) -> &'static str {
        match self {
            TeacherKind::ActionCorrector => "action_corrector",
            TeacherKind::NaiveKeyboard => "naive_keyboard",
            TeacherKind::StateCorrector => "state_corrector",
            TeacherKind::Intervener => "intervener",
            TeacherKind::DirectController => "direct_controller",
        }
    }
}

impl fmt::Display for TeacherKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Overrides of a preset's person-model knobs (each absent: the preset's value).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PersonOverrides {
    /// p0 of p(t) = p0 · exp(−decay · t).
    pub p0: Option<f64>,
    /// The decay k of p(t).
    pub decay: Option<f64>,
    /// The dead zone θ.
    pub dead_zone: Option<f32>,
    /// The error rate ε.
    pub error_rate: Option<f64>,
    /// The reaction delay in steps.
    pub delay: Option<usize>,
    /// The press duration in steps.
    pub press_steps: Option<usize>,
}

impl PersonOverrides {
    /// `model` with these overrides applied.
    pub fn apply(&self, mut model: PersonModel) -> PersonModel {
        let o = self.clone();
        model.p0 = o.p0.unwrap_or(model.p0);
        model.decay = o.decay.unwrap_or(model.decay);
        model.dead_zone = o.dead_zone.unwrap_or(model.dead_zone);
        model.error_rate = o.error_rate.unwrap_or(model.error_rate);
        model.delay = o.delay.unwrap_or(model.delay);
        model.press_steps = o.press_steps.unwrap_or(model.press_steps);
        model
    }
}

/// A scripted teacher.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeacherConfig {
    /// The kind (absent: the one the algorithm learns from; see `RunConfig`).
    #[serde(default)]
    pub kind: Option<TeacherKind>,
    /// The person model's preset.
    #[serde(default = "default_preset")]
    pub preset: Preset,
    /// Overrides of the preset's knobs.
    #[serde(default)]
    pub person: PersonOverrides,
    /// The fine keys' strength relative to the coarse ones (keyboard teachers; default 1/4).
    #[serde(default = "default_fine")]
    pub fine: f32,
    /// State corrector on Reacher: the thesis' two-level keys and HOLD (5.3.3) — fine keys
    /// within this distance (m) of the goal, HOLD within the dead zone (absent: coarse signs).
    #[serde(default)]
    pub two_level: Option<f32>,
    /// Intervener: σ of the Gaussian noise added to the expert's action (continuous spaces).
    #[serde(default)]
    pub noise_sigma: f32,
    /// Intervener: once it takes over, it keeps control for at least this many steps.
    #[serde(default = "default_min_steps")]
    pub min_steps: usize,
}

fn default_preset() -> Preset {
    Preset::Oracle
}

fn default_fine() -> f32 {
    0.25
}

fn default_min_steps() -> usize {
    1
}

impl Default for TeacherConfig {
    fn default() -> Self {
        TeacherConfig {
            kind: None,
            preset: default_preset(),
            person: PersonOverrides::default(),
            fine: default_fine(),
            two_level: None,
            noise_sigma: 0.0,
            min_steps: default_min_steps(),
        }
    }
}

impl TeacherConfig {
    /// The person model: the preset with the overrides.
    pub fn person_model(&self) -> PersonModel {
        self.person.apply(self.preset.model())
    }

    /// Builds the teacher of kind `kind` for `env`; `seed` seeds the person's PRNG.
    pub fn build(
        &self,
        kind: TeacherKind,
        env: &dyn Env,
        seed: u64,
    ) -> Result<Box<dyn Teacher>, TeacherError> {
        let refuse = |reason: String| TeacherError::Unsupported {
            kind: kind.name(),
            reason,
        };
        if !(self.fine > 0.0 && self.fine <= 1.0) {
            return Err(refuse(format!("fine = {} must lie in (0, 1]", self.fine)));
        }
        if !(self.noise_sigma >= 0.0 && self.noise_sigma.is_finite()) {
            return Err(refuse(format!(
                "noise_sigma = {} must be finite and >= 0",
                self.noise_sigma
            )));
        }
        if self.min_steps == 0 {
            return Err(refuse(
                "min_steps = 0: control lasts at least 1 step".into(),
            ));
        }
        let person = Person::new(self.person_model(), seed)?;
        Ok(match kind {
            TeacherKind::ActionCorrector => Box::new(ActionCorrector::new(person)),
            TeacherKind::NaiveKeyboard => Box::new(NaiveKeyboard::new(person, env, self.fine)?),
            TeacherKind::StateCorrector => {
                let corrector = StateCorrector::new(person, env)?;
                match self.two_level {
                    Some(near) => Box::new(corrector.two_level(near, self.fine)?),
                    None => Box::new(corrector),
                }
            }
            TeacherKind::Intervener => Box::new(Intervener::new(
                person,
                self.noise_sigma,
                self.min_steps,
                seed,
            )),
            TeacherKind::DirectController => Box::new(DirectController::new(person, env)?),
        })
    }
}
