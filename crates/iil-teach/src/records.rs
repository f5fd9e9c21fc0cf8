//! The typed records of a teaching session: what the log stores on its channels and what the
//! daemon streams to its clients. One struct per record; the JSON schemas of the log
//! (`log/schemas/`) describe exactly these serde forms.

use std::collections::BTreeMap;
use std::path::PathBuf;

use iil_envs::Action;
use serde::{Deserialize, Serialize};

use crate::keys::{KeyEvent, KeyInput};

/// The phase of a run a step or an episode belongs to
/// (`docs/experiments.md`, "The protocol of a run").
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// TIPS' pre-training of the forward dynamics model, before the taught episodes.
    Pretrain,
    /// A taught episode.
    Train,
    /// An evaluation episode after a training episode: no teacher, no updates.
    Eval,
    /// The test phase with the frozen policy.
    Test,
}

impl Phase {
    /// Every phase, in run order.
    pub const ALL: [Phase; 4] = [Phase::Pretrain, Phase::Train, Phase::Eval, Phase::Test];

    /// The phase of a protocol / log name; the error names the phases.
    pub fn from_name(name: &str) -> Result<Phase, String> {
        Phase::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| format!("unknown phase {name:?}; one of pretrain, train, eval, test"))
    }

    /// The protocol / log name.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Pretrain => "pretrain",
            Phase::Train => "train",
            Phase::Eval => "eval",
            Phase::Test => "test",
        }
    }
}

/// Who produced a feedback signal.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeedbackSource {
    /// A scripted teacher running in-process.
    Scripted,
    /// A client of the daemon sending `feedback` / `intervene` messages.
    Protocol,
    /// A person's keys (`key` messages).
    Keyboard,
}

/// The feedback applied at one step, as it reached the algorithm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum AppliedFeedback {
    /// A correction in action space: h per action dimension (`null`: not corrected), or for a
    /// discrete action space a one-element h holding the corrected action.
    ActionCorrection {
        /// h per action dimension (`null`: not corrected).
        h: Vec<Option<f32>>,
        /// Who gave it.
        source: FeedbackSource,
    },
    /// A correction in state space: h per feature of φ (`null`: that feature not corrected).
    StateCorrection {
        /// h per feature of φ (`null`: not corrected).
        h: Vec<Option<f32>>,
        /// Who gave it.
        source: FeedbackSource,
    },
    /// The teacher's own action, which replaced the agent's.
    Intervention {
        /// The teacher's action.
        action: Action,
        /// Who gave it.
        source: FeedbackSource,
    },
}

/// One step of any phase (channel `/iil/transition`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Transition {
    /// The run's name (one file per run; a resumed session keeps the name).
    pub run: String,
    /// Episode index within its phase, from 0.
    pub episode: u64,
    /// Step index within the episode, from 0.
    pub step: u64,
    /// The phase of the episode.
    pub phase: Phase,
    /// The observation vector; `None` for image observations (see `/iil/camera`).
    pub obs: Option<Vec<f32>>,
    /// The env's privileged state (`EnvSpec::state_names`).
    pub state: Vec<f32>,
    /// The agent's proposed action.
    pub proposed: Action,
    /// The teacher's feedback at this step, if any.
    pub feedback: Option<AppliedFeedback>,
    /// The action label the feedback produced (action-space algorithms).
    pub label: Option<Vec<f32>>,
    /// The desired features s_des the feedback produced, per feature of φ (state-space
    /// algorithms; `null` for a feature the correction left alone).
    pub desired_state: Option<Vec<Option<f32>>>,
    /// The steps of this episode the feedback's label was learned at, oldest first: this step
    /// without a credit delay, t − d (or the episode's first step) with one, the window's steps
    /// with a credit window (`credit::CreditKernel`); `None` without feedback. Each credited
    /// step is labelled from its own observation and proposed action; `label` is the one
    /// executed now.
    #[serde(default)]
    pub credited_steps: Option<Vec<u64>>,
    /// The env's expert action at this step (training episodes; `None` in the other phases):
    /// the reference of the teacher-delay estimate (`log::delay`).
    #[serde(default)]
    pub expert: Option<Action>,
    /// The action the env was stepped with (the proposed one unless a teacher intervened).
    pub executed: Action,
    /// The reward of the step.
    pub reward: f64,
    /// The step ended the episode in a terminal state.
    pub terminated: bool,
    /// The step limit cut the episode.
    pub truncated: bool,
    /// The env's extra per-step figures (`Step::info`: `final_distance`, `target`, ...).
    pub info: BTreeMap<String, f64>,
}

/// A raw feedback signal as the daemon received it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FeedbackSignal {
    /// A key press or release.
    Key {
        /// Which key.
        key: KeyInput,
        /// Down or up.
        event: KeyEvent,
    },
    /// A correction h for `step` (action or state space).
    Correction {
        /// The step it was for.
        step: u64,
        /// The correction.
        h: Vec<Option<f32>>,
    },
    /// An intervention for `step`.
    Intervention {
        /// The step it was for.
        step: u64,
        /// The teacher's action.
        action: Action,
    },
}

/// Every raw feedback event as received, with its arrival time (channel `/iil/feedback`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeedbackEvent {
    /// The run's name.
    pub run: String,
    /// Nanoseconds since the session started when the event arrived: wall time with the
    /// realtime clock, simulated time in lockstep.
    pub arrival_ns: u64,
    /// The global step count (over all phases) at arrival.
    pub global_step: u64,
    /// Who sent it.
    pub source: FeedbackSource,
    /// What was sent.
    pub signal: FeedbackSignal,
}

/// The summary of one finished episode (channel `/iil/episode`, message `episode_end`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeSummary {
    /// The run's name.
    pub run: String,
    /// The phase of the episode.
    pub phase: Phase,
    /// Episode index within its phase, from 0.
    pub episode: u64,
    #[serde(rename = "return")]
    /// The sum of the episode's rewards.
    pub episode_return: f64,
    /// Steps taken.
    pub length: u64,
    /// Steps that had feedback (the thesis' h_counter).
    pub feedback_count: u64,
    /// `feedback_count / length` (0 for an empty episode).
    pub feedback_rate: f64,
    /// The episode ended in a terminal state.
    pub terminated: bool,
    /// The step limit cut the episode.
    pub truncated: bool,
}

/// The evaluation after one training episode (channel `/iil/evaluation`, message `evaluation`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvaluationSummary {
    /// The run's name.
    pub run: String,
    /// The training episode this evaluation follows.
    pub after_episode: u64,
    /// The returns of the evaluation episodes (9 in the thesis' protocol).
    pub returns: Vec<f64>,
    /// Their mean: the learning curve's point for `after_episode`.
    pub mean: f64,
    /// `mean` reached the env's solved threshold.
    pub solved: bool,
}

/// One training episode and the evaluation after it (a learning-curve point).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainingRecord {
    /// The training episode, counted from 1.
    pub episode: u64,
    /// Its return.
    #[serde(rename = "return")]
    pub episode_return: f64,
    /// Its length in steps.
    pub length: u64,
    /// Steps with feedback / steps.
    pub feedback_rate: f64,
    /// Policy updates made during the episode (and at its end).
    pub policy_updates: usize,
    /// The mean return of the evaluation episodes after it.
    pub eval_mean: f64,
    /// Updates dropped because of a non-finite loss (the last good weights were restored).
    pub numerical_trouble: usize,
}

/// Tick jitter over a stretch of ticks (an episode): logged as the `iil.clock` metadata.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TickStats {
    /// The rate, Hz.
    pub hz: f64,
    /// Ticks measured.
    pub ticks: u64,
    /// Ticks more than a period late (the loop was re-anchored after them).
    pub missed: u64,
    /// Median jitter, ns.
    pub p50_ns: u64,
    /// 99th-percentile jitter, ns.
    pub p99_ns: u64,
    /// Largest jitter, ns.
    pub max_ns: u64,
}

/// Who teaches through a connection: what its `hello` said.
#[derive(Clone, Debug, PartialEq)]
pub struct ClientInfo {
    /// The client's name (`hello.client`; empty when it gave none).
    pub client: String,
    /// The protocol version it speaks.
    pub protocol: u32,
}

/// The session's counters at a checkpoint: what `Session::resume` restores.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Progress {
    /// The run's name.
    pub run: String,
    /// Episodes started per phase (pretrain, train, eval, test).
    pub episodes: [u64; 4],
    /// Steps of every phase.
    pub global_steps: u64,
    /// Steps of taught episodes (the person model's t).
    pub taught_steps: u64,
    /// Taught steps and ticks after an episode's end that had feedback (absent in logs
    /// before it was kept: 0).
    #[serde(default)]
    pub feedback_count: u64,
    /// Pre-training transitions given to the agent.
    pub pretrain_steps: usize,
    /// The log time of the checkpoint, ns.
    pub log_time_ns: u64,
    /// Every finished training episode.
    pub training: Vec<TrainingRecord>,
    /// The first solving training episode.
    pub solved_at: Option<u64>,
    /// Training steps up to the solving episode.
    pub solved_after_steps: Option<u64>,
    /// The returns of the test phase so far.
    pub test_returns: Vec<f64>,
}

/// A finished run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// The run's name.
    pub name: String,
    /// Where its log is.
    pub log_path: PathBuf,
    /// The env's solved threshold.
    pub threshold: f64,
    /// Random-policy transitions of the pre-training stage.
    pub pretraining_steps: usize,
    /// Every training episode.
    pub training: Vec<TrainingRecord>,
    /// The first training episode (from 1) whose evaluation mean reached the threshold.
    pub solved_at: Option<u64>,
    /// Training steps up to and including the solving episode.
    pub solved_after_steps: Option<u64>,
    /// The returns of the test phase.
    pub test_returns: Vec<f64>,
}

impl RunSummary {
    /// The last evaluation mean.
    pub fn final_eval_mean(&self) -> Option<f64> {
        self.training.last().map(|r| r.eval_mean)
    }

    /// The test phase's mean return.
    pub fn test_mean(&self) -> Option<f64> {
        mean(&self.test_returns)
    }

    /// The fraction of test episodes at or above the threshold.
    pub fn test_solved_fraction(&self) -> Option<f64> {
        let n = self.test_returns.len();
        (n > 0).then(|| {
            self.test_returns
                .iter()
                .filter(|&&r| r >= self.threshold)
                .count() as f64
                / n as f64
        })
    }
}

/// The mean of `values` (`None` if empty).
pub fn mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}
