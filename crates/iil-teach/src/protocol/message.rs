//! The messages of the protocol, both directions, as serde types: one JSON object per line,
//! tagged by `"type"`, unknown fields refused.

use iil_envs::scene::Scene;
use iil_envs::{Action, Space};
use serde::{Deserialize, Serialize};

use super::ErrorReply;
use crate::{
    keys::{KeyEvent, KeyInput},
    records::{EpisodeSummary, EvaluationSummary, Phase},
};

/// A message from a teacher (a scripted client, the terminal client) to the daemon.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum TeacherMessage {
    /// Optional, first: the protocol version the client speaks and its name.
    Hello {
        /// The protocol version the client speaks (1).
        protocol: u32,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        /// The client's name, for the log.
        client: Option<String>,
        /// Every `observation` of a paced phase carries the env's scene (the client draws it).
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        scenes: bool,
        /// Before each training episode the daemon pauses and says `waiting`; `resume` starts
        /// the episode (when the person is ready).
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        wait_for_start: bool,
    },
    /// A correction for step `step`, in the space of [`FeedbackSpace`]: h per component, each
    /// in [−1, 1] or `null` (not corrected); for a discrete action space, `[k]`.
    Feedback {
        /// The step corrected.
        step: u64,
        /// The correction.
        h: Vec<Option<f32>>,
    },
    /// The teacher's own action for step `step` (a number for a discrete space, an array for
    /// a box).
    Intervene {
        /// The step taken over.
        step: u64,
        /// The teacher's action.
        action: Action,
    },
    /// No feedback for step `step` (lockstep clock only).
    Step {
        /// The step answered.
        step: u64,
    },
    /// A person's key went down or up.
    Key {
        /// Which key.
        key: KeyInput,
        /// Down or up.
        event: KeyEvent,
    },
    /// End the current episode now and start the next.
    Reset {},
    /// Stop the clock after the current step.
    Pause {},
    /// Restart the clock (and start a training episode the daemon is `waiting` with).
    Resume {},
    /// With the realtime clock: pace these phases besides training at the clock (a person
    /// watches them; `[]`: none, the default), the others run as fast as the machine goes.
    Watch {
        /// The phases watched.
        phases: Vec<Phase>,
    },
    /// Attach the current weights (and buffers, counters) to the log.
    Checkpoint {},
    /// Ask for a [`StatusReply`].
    Status {},
    /// Finish the current step, write the summary, close the log, exit.
    Shutdown {},
}

impl TeacherMessage {
    /// The `"type"` of every teacher message.
    pub const TYPES: [&'static str; 12] = [
        "hello",
        "feedback",
        "intervene",
        "step",
        "key",
        "reset",
        "pause",
        "resume",
        "watch",
        "checkpoint",
        "status",
        "shutdown",
    ];

    /// The step number this message is for, if it carries one.
    pub fn step(&self) -> Option<u64> {
        match self {
            TeacherMessage::Feedback { step, .. }
            | TeacherMessage::Intervene { step, .. }
            | TeacherMessage::Step { step } => Some(*step),
            _ => None,
        }
    }
}

/// A message from the daemon to its teacher.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum DaemonMessage {
    /// First message of a session: what the teacher is teaching and how.
    Ready(Ready),
    /// Every step: what a person at the screen would see.
    Observation(ObservationMessage),
    /// Every step, after it ran: the action the env was stepped with and its result.
    Executed(ExecutedMessage),
    /// One of the `credit_delay` ticks after a training episode's last step: a late teacher
    /// may still correct the episode's last steps.
    Late(LateMessage),
    /// An episode finished.
    EpisodeEnd(EpisodeSummary),
    /// The evaluation after a training episode finished.
    Evaluation(EvaluationSummary),
    /// The checkpoint asked for is in the log file (its chunk closed and flushed).
    Checkpointed(CheckpointedMessage),
    /// A line that could not be used.
    Error(ErrorReply),
    /// The answer to `status`.
    Status(StatusReply),
    /// Paused before training episode `episode` (`hello.wait_for_start`): `resume` starts it.
    Waiting {
        /// The training episode about to start.
        episode: u64,
    },
    /// The run is over (the last message before the daemon closes the connection): what it
    /// reports.
    Finished(FinishedMessage),
}

/// The `finished` message: the run's summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FinishedMessage {
    /// The run's name.
    pub run: String,
    /// The training episodes taught.
    pub episodes: u64,
    /// The env's solved threshold.
    pub threshold: f64,
    /// The first training episode (from 1) whose evaluation mean reached the threshold.
    pub solved_at: Option<u64>,
    /// The last evaluation mean.
    pub final_eval_mean: Option<f64>,
    /// The test phase's returns.
    pub test_returns: Vec<f64>,
    /// Their mean.
    pub test_mean: Option<f64>,
    /// Steps over all phases.
    pub global_step: u64,
    /// Training steps (and late ticks) with feedback.
    pub feedback_count: u64,
}

/// The session's clock (`docs/daemon.md`, "Clocks").
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Clock {
    /// The daemon waits at every step for the teacher's message for that step.
    Lockstep,
    /// The loop ticks at `hz` whatever the teacher does.
    Realtime {
        /// Ticks per second.
        hz: f64,
    },
}

/// What a `feedback` message's h must look like: the algorithm's feedback space.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FeedbackSpace {
    /// A correction per action dimension (D-COACH on a box): h in [−1, 1] per name.
    Action {
        /// The action dimensions.
        names: Vec<String>,
    },
    /// A corrected discrete action (D-COACH on a discrete space): h = `[k]`, 0 ≤ k < n.
    DiscreteAction {
        /// The number of actions.
        n: usize,
    },
    /// A correction per feature of φ (TIPS): h in [−1, 1] per feature.
    State {
        /// The features of φ.
        features: Vec<String>,
    },
    /// The algorithm takes interventions (HG-DAgger): send `intervene`, not `feedback`.
    Intervention,
}

/// The `ready` message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ready {
    /// The protocol version the daemon speaks ([`PROTOCOL_VERSION`](super::PROTOCOL_VERSION)).
    pub protocol: u32,
    /// The env id (`"CartPole-v0"`).
    pub env: String,
    /// The env's observation space.
    pub observation_space: Space,
    /// The env's action space.
    pub action_space: Space,
    /// Names of the components of `state` in observations.
    pub state_names: Vec<String>,
    /// What `feedback` messages must look like.
    pub feedback: FeedbackSpace,
    /// The keys the env gives a meaning to (the key map a client shows).
    pub keys: Vec<KeyInput>,
    /// What each key does, pressed alone, in the feedback space (a client's key help).
    pub key_meanings: Vec<KeyMeaning>,
    /// The session's clock.
    pub clock: Clock,
    /// The `late` ticks after each training episode (the run's credit delay; 0: none).
    pub late_ticks: u64,
}

/// One key of `ready.key_meanings`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyMeaning {
    /// The key.
    pub key: KeyInput,
    /// What it does: the correction it makes, in the feedback space's names.
    pub meaning: String,
}

/// An image observation is not sent inline: this names the logged image instead.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageRef {
    /// The log channel holding the image (`/iil/camera`).
    pub topic: String,
    /// The image message's sequence number on that channel.
    pub sequence: u32,
    /// Image rows.
    pub height: usize,
    /// Image columns.
    pub width: usize,
}

/// The observation part of an `observation` message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ObsPayload {
    /// The observation vector.
    Vector(Vec<f32>),
    /// An image observation, by reference.
    Image(ImageRef),
}

/// The `observation` message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationMessage {
    /// Episode index within its phase, from 0.
    pub episode: u64,
    /// The step a `feedback`, `intervene` or `step` answer must name.
    pub step: u64,
    /// The phase of the episode.
    pub phase: Phase,
    /// What the agent observes.
    pub obs: ObsPayload,
    /// The env's privileged state (`Ready::state_names`).
    pub state: Vec<f32>,
    /// The agent's proposed action.
    pub proposed: Action,
    /// What a person sees of the env (`hello.scenes`; steps of paced phases only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene: Option<Scene>,
}

/// The `executed` message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExecutedMessage {
    /// Episode index within its phase, from 0.
    pub episode: u64,
    /// The step that ran (the latest `observation`'s).
    pub step: u64,
    /// The phase of the episode.
    pub phase: Phase,
    /// The action the env was stepped with: the proposed one, or the label the feedback made.
    pub action: Action,
    /// The step's reward.
    pub reward: f64,
    /// The step ended the episode in a terminal state.
    pub terminated: bool,
    /// The step limit cut the episode.
    pub truncated: bool,
}

/// The `late` message: tick `tick` of `ticks` after a training episode ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LateMessage {
    /// The training episode that ended.
    pub episode: u64,
    /// The step an answer must name: the episode's last step + `tick`.
    pub step: u64,
    /// Which late tick, from 1.
    pub tick: u64,
    /// The late ticks after each training episode (the run's `credit_delay`).
    pub ticks: u64,
}

/// The `checkpointed` reply: the counters `serve --resume` continues from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckpointedMessage {
    /// Steps over all phases at the checkpoint.
    pub global_step: u64,
    /// Steps with feedback at the checkpoint.
    pub feedback_count: u64,
}

/// The `status` reply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatusReply {
    /// The run's name.
    pub run: String,
    /// The current phase.
    pub phase: Phase,
    /// Episode index within the phase.
    pub episode: u64,
    /// Step index within the episode.
    pub step: u64,
    /// Steps over all phases so far.
    pub global_step: u64,
    /// The clock is paused.
    pub paused: bool,
    /// The session's clock.
    pub clock: Clock,
    /// Steps with feedback so far in this run.
    pub feedback_count: u64,
}
