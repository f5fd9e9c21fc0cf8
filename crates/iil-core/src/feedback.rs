//! What a teacher can say about one step, and what an agent made of it.

use serde::{Deserialize, Serialize};

use crate::action_correction::ActionCorrection;
use crate::tips::StateFeatures;
use crate::{Action, ActionSpace, Agent, CoreError};

/// Per feature of φ, the desired change in units of the error constant e (`None`: the feature
/// is not corrected and stays out of TIPS' internal cost; `Some(0.0)`: "stay here").
pub type FeatureCorrection = Vec<Option<f32>>;

/// The teacher's feedback for one step (no feedback: the loop does not call the agent).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", content = "value", rename_all = "snake_case")]
pub enum Feedback {
    /// A correction in action space (D-COACH), through the env's key mapping.
    Action(ActionCorrection),
    /// A correction in state space (TIPS): `h_k` per feature of φ.
    State(FeatureCorrection),
    /// The teacher takes over: this action is executed and becomes the label (HG-DAgger, BC).
    Intervention(Action),
}

impl Feedback {
    /// Its feedback kind.
    pub fn feedback_kind(&self) -> FeedbackKind {
        match self {
            Feedback::Action(_) => FeedbackKind::Action,
            Feedback::State(_) => FeedbackKind::State,
            Feedback::Intervention(_) => FeedbackKind::Intervention,
        }
    }

    /// The kind, for error messages and logs.
    pub fn kind(&self) -> &'static str {
        match self {
            Feedback::Action(_) => "action-space",
            Feedback::State(_) => "state-space",
            Feedback::Intervention(_) => "intervention",
        }
    }
}

/// Which feedback an algorithm learns from: declared once per algorithm
/// ([`Algorithm::FEEDBACK`]) and read by everything that builds feedback for it.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeedbackKind {
    /// Corrections in action space ([`Feedback::Action`]).
    Action,
    /// Corrections in state space ([`Feedback::State`]).
    State,
    /// The teacher's own action ([`Feedback::Intervention`]).
    Intervention,
}

/// An algorithm of this crate, by its configuration type: the feedback it learns from and the
/// agent it builds. What a front end needs of an algorithm beyond its name comes from here.
pub trait Algorithm: Clone + Serialize + serde::de::DeserializeOwned {
    /// The feedback it learns from.
    const FEEDBACK: FeedbackKind;

    /// A fresh agent of this config for `obs_dim` observations in `space`; `features` gives
    /// the env's state features φ to an algorithm that corrects in state space (the others
    /// never call it); `seed` seeds the agent's PRNG.
    fn agent(
        self,
        obs_dim: usize,
        space: ActionSpace,
        features: impl FnOnce() -> Box<dyn StateFeatures>,
        seed: u64,
    ) -> Result<Box<dyn Agent>, CoreError>;
}

/// The label an agent built from one feedback: the action it executes and learns.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Label {
    /// The action label (`a_target` of Table 3.1, `a_des` of Table 4.1, the teacher's action).
    pub action: Action,
    /// TIPS: the desired features `s_des` (`None` for uncorrected features).
    pub desired_state: Option<Vec<Option<f32>>>,
    /// TIPS: the internal cost of the encoded action.
    pub cost: Option<f32>,
}

impl Label {
    /// A label that is just an action.
    pub fn action(action: Action) -> Self {
        Label {
            action,
            desired_state: None,
            cost: None,
        }
    }
}

/// The policy updates one call made, for the log.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Updates {
    /// Updates on the single new pair (Table 3.1 line 10).
    pub immediate: usize,
    /// Minibatch updates from the demo buffer.
    pub batch: usize,
    /// Updates of the forward dynamics model (TIPS, episode end).
    pub dynamics: usize,
    /// Mean loss of the policy updates made (`None` if none).
    pub policy_loss: Option<f32>,
    /// Mean loss of the dynamics updates made (`None` if none).
    pub dynamics_loss: Option<f32>,
}

impl Updates {
    /// Policy updates made in total.
    pub fn policy_updates(&self) -> usize {
        self.immediate + self.batch
    }
}

/// What an agent did with one feedback.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FeedbackReport {
    /// The label built (executed and learned).
    pub label: Label,
    /// The updates made on it.
    pub updates: Updates,
}
