//! What a teacher outside the process is shown of the session, and what it may ask of it.
//!
//! The loop tells its teacher every [`SessionEvent`] through [`Teacher::shown`]: in-process
//! scripted teachers ignore them; the daemon's remote teacher streams them to its client and
//! relays the client's control messages back as [`Requests`] (end the episode, checkpoint,
//! stop, hold while paused). A checkpoint is the agent's state ([`CHECKPOINT_ATTACHMENT`]) and
//! the session's counters ([`Progress`], [`PROGRESS_ATTACHMENT`]), from which
//! [`Session::resume`] continues in a new log.
//!
//! [`Teacher::shown`]: crate::teacher::Teacher::shown

use std::io::Write;

use iil_core::Action;
use serde::{Deserialize, Serialize};

use super::{RunError, Session, TrainingRecord};
use crate::protocol::ImageRef;
use crate::records::{
    EpisodeSummary, EvaluationSummary, FeedbackEvent, FeedbackSignal, FeedbackSource, Phase,
};

/// The attachment holding the agent's state at a checkpoint (`Agent::save`).
pub const CHECKPOINT_ATTACHMENT: &str = "checkpoint.safetensors";

/// The attachment holding the session's counters at a checkpoint ([`Progress`] as JSON).
pub const PROGRESS_ATTACHMENT: &str = "checkpoint.progress.json";

/// Which step, where.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct StepIndex {
    /// The phase of the episode.
    pub phase: Phase,
    /// Episode index within its phase.
    pub episode: u64,
    /// Step index within the episode.
    pub step: u64,
}

/// Something that happened in the session, in the order it happened.
#[derive(Clone, Copy, Debug)]
pub enum SessionEvent<'a> {
    /// A step is about to be executed: what a person at the screen sees. Comes before the
    /// step's [`Teacher::feedback`](crate::teacher::Teacher::feedback) (taught steps only).
    Step {
        /// Which step.
        at: StepIndex,
        /// The observation vector (empty for an image observation).
        obs: &'a [f32],
        /// The image observation, by reference to `/iil/camera`.
        image: Option<&'a ImageRef>,
        /// The env's privileged state.
        state: &'a [f32],
        /// The agent's proposed action.
        proposed: &'a Action,
    },
    /// The step was executed and logged.
    Executed {
        /// Which step.
        at: StepIndex,
        /// The action the env was stepped with.
        action: &'a Action,
        /// The step's reward.
        reward: f64,
        /// It ended the episode in a terminal state.
        terminated: bool,
        /// The step limit cut the episode.
        truncated: bool,
    },
    /// One of the `credit_delay` ticks after a training episode's last step; comes before
    /// the tick's [`Teacher::feedback_after_end`](crate::teacher::Teacher::feedback_after_end).
    Late {
        /// The tick as a step past the episode's end (its last step + `tick`).
        at: StepIndex,
        /// Which late tick, from 1.
        tick: u64,
        /// The late ticks after each training episode.
        ticks: u64,
    },
    /// A checkpoint the teacher asked for is in the log, on disk as far as the log's output
    /// goes (its chunk closed and flushed).
    Checkpointed(&'a Progress),
    /// The session continues from a checkpoint (`serve --resume`): its counters go on.
    Resumed(&'a Progress),
    /// The teacher asked to [`hold`](Requests::hold): the session waits and asks again.
    Held,
    /// An episode finished.
    EpisodeEnd(&'a EpisodeSummary),
    /// The evaluation after a training episode finished.
    Evaluation(&'a EvaluationSummary),
}

/// What a teacher asks of the session after an event (the default: nothing).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Requests {
    /// Attach a checkpoint to the log now.
    pub checkpoint: bool,
    /// End the current episode after its current step.
    pub end_episode: bool,
    /// Finish the current step, then stop the run (summary, final attachment, closed log).
    pub stop: bool,
    /// Do not go on yet (paused): the session shows [`SessionEvent::Held`] and asks again.
    pub hold: bool,
    /// The client that introduced itself (`hello`), for the log's [`CLIENT_METADATA`].
    pub client: Option<ClientInfo>,
    /// Raw feedback events received, with their arrival (ns since the session started) and
    /// sender, for `/iil/feedback`.
    pub received: Vec<(u64, FeedbackSource, FeedbackSignal)>,
}

/// The metadata record naming the client that teaches the session (the daemon takes one
/// connection per session), written at its first message.
pub const CLIENT_METADATA: &str = "iil.client";

/// Who teaches through a connection: what its `hello` said.
#[derive(Clone, Debug, PartialEq)]
pub struct ClientInfo {
    /// The client's name (`hello.client`; empty when it gave none).
    pub client: String,
    /// The protocol version it speaks.
    pub protocol: u32,
}

impl ClientInfo {
    /// The [`CLIENT_METADATA`] record's fields, with the log time it was introduced at.
    fn metadata(&self, log_time_ns: u64) -> std::collections::BTreeMap<String, String> {
        std::collections::BTreeMap::from([
            ("client".to_string(), self.client.clone()),
            ("protocol".to_string(), self.protocol.to_string()),
            ("log_time_ns".to_string(), log_time_ns.to_string()),
        ])
    }
}

/// The session's counters at a checkpoint: what [`Session::resume`] restores.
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

/// Requests waiting to be acted on.
#[derive(Debug, Default)]
pub(super) struct Pending {
    pub(super) end_episode: bool,
    pub(super) stop: bool,
}

impl<W: Write> Session<W> {
    /// A stop was asked (`shutdown`, a signal, the teacher gone): the current step finished,
    /// no further episode starts; call [`Session::finish`].
    pub fn stopping(&self) -> bool {
        self.pending.stop
    }

    /// Training episodes started so far (finished or cut).
    pub fn train_episodes_started(&self) -> u64 {
        self.episodes[Phase::Train as usize]
    }

    /// Test episodes started so far.
    pub fn test_episodes_started(&self) -> u64 {
        self.episodes[Phase::Test as usize]
    }

    /// The session's counters now.
    pub fn progress(&self) -> Progress {
        Progress {
            run: self.run.name.clone(),
            episodes: self.episodes,
            global_steps: self.global_steps,
            taught_steps: self.taught_steps,
            feedback_count: self.feedback_count,
            pretrain_steps: self.pretrain_steps,
            log_time_ns: self.now_ns,
            training: self.summary.training.clone(),
            solved_at: self.summary.solved_at,
            solved_after_steps: self.summary.solved_after_steps,
            test_returns: self.summary.test_returns.clone(),
        }
    }

    /// Attaches a checkpoint, the agent's state and the session's counters, and flushes the
    /// log's output (the checkpoint survives the process being killed); returns the counters.
    pub fn checkpoint(&mut self) -> Result<Progress, RunError> {
        let state = self.agent.save()?;
        self.log
            .attach(self.now_ns, CHECKPOINT_ATTACHMENT, &state)?;
        let progress = self.progress();
        let json = serde_json::to_vec(&progress)
            .map_err(|e| crate::run_config::ConfigError::new("(checkpoint)", e.to_string()))?;
        self.log
            .attach_json(self.now_ns, PROGRESS_ATTACHMENT, &json)?;
        self.log.close_chunk()?;
        Ok(progress)
    }

    /// Continues from a checkpoint: loads the agent's state and restores the counters. The
    /// episode the checkpoint was taken in counts as done (its index is not reused), the env
    /// is reseeded with `seed + global_steps` (its stream cannot be restored) and the log
    /// time goes on from the checkpoint's.
    pub fn resume(&mut self, progress: &Progress, agent_state: &[u8]) -> Result<(), RunError> {
        self.agent.load(agent_state)?;
        self.episodes = progress.episodes;
        self.global_steps = progress.global_steps;
        self.taught_steps = progress.taught_steps;
        self.feedback_count = progress.feedback_count;
        self.pretrain_steps = progress.pretrain_steps;
        self.now_ns = progress.log_time_ns;
        self.next_seed = Some(self.run.seed.wrapping_add(progress.global_steps));
        self.summary.training.clone_from(&progress.training);
        self.summary.solved_at = progress.solved_at;
        self.summary.solved_after_steps = progress.solved_after_steps;
        self.summary.test_returns.clone_from(&progress.test_returns);
        self.show(SessionEvent::Resumed(progress))
    }

    /// Tells the teacher `event` and acts on what it asks, holding while it says so.
    pub(super) fn show(&mut self, event: SessionEvent<'_>) -> Result<(), RunError> {
        let mut asked = self.teacher.shown(event)?;
        let mut held = false;
        loop {
            let hold = asked.hold;
            self.act_on(asked)?;
            if !hold || self.pending.stop {
                break;
            }
            held = true;
            asked = self.teacher.shown(SessionEvent::Held)?;
        }
        if held && let Some(ticker) = &mut self.ticker {
            ticker.restart();
        }
        Ok(())
    }

    fn act_on(&mut self, asked: Requests) -> Result<(), RunError> {
        for (arrival_ns, source, signal) in asked.received {
            let event = FeedbackEvent {
                run: self.run.name.clone(),
                arrival_ns,
                global_step: self.global_steps,
                source,
                signal,
            };
            self.log.feedback(self.now_ns, &event)?;
        }
        if let Some(client) = asked.client {
            self.log
                .metadata(CLIENT_METADATA, client.metadata(self.now_ns))?;
        }
        if asked.checkpoint {
            let progress = self.checkpoint()?;
            let reply = self.teacher.shown(SessionEvent::Checkpointed(&progress))?;
            self.act_on(reply)?;
        }
        self.pending.end_episode |= asked.end_episode;
        self.pending.stop |= asked.stop;
        Ok(())
    }
}
