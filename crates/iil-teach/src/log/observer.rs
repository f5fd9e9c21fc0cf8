//! The log as an observer of the session: each event that is part of the record is written
//! at the session's log time.

use std::collections::BTreeMap;
use std::io::Write;

use super::RunLog;
use crate::contract::LogError;
use crate::contract::{Observer, Record, Requests, RunError, SessionEvent};
use crate::records::{ClientInfo, EpisodeSummary, TickStats};

/// The attachment holding the agent's final state (`Agent::save`, a safetensors file).
pub const AGENT_ATTACHMENT: &str = "agent.safetensors";

/// The attachment holding the agent's state at a checkpoint (`Agent::save`).
pub const CHECKPOINT_ATTACHMENT: &str = "checkpoint.safetensors";

/// The attachment holding the session's counters at a checkpoint
/// ([`Progress`](crate::records::Progress) as JSON).
pub const PROGRESS_ATTACHMENT: &str = "checkpoint.progress.json";

/// The metadata record naming the client that teaches the session (the daemon takes one
/// connection per session), written at its first message.
pub const CLIENT_METADATA: &str = "iil.client";

/// The metadata record of an episode's tick jitter (realtime clock only).
pub const CLOCK_METADATA: &str = "iil.clock";

impl<W: Write + Send> Observer for RunLog<W> {
    fn notify(&mut self, now_ns: u64, event: &SessionEvent<'_>) -> Result<Requests, RunError> {
        self.record(now_ns, event)?;
        Ok(Requests::default())
    }
}

impl<W: Write + Send> Record for RunLog<W> {
    type Output = W;

    fn close(self) -> Result<W, RunError> {
        Ok(self.finish()?)
    }
}

impl<W: Write> RunLog<W> {
    fn record(&mut self, now_ns: u64, event: &SessionEvent<'_>) -> Result<(), LogError> {
        match *event {
            SessionEvent::Tick => self.poll(now_ns),
            SessionEvent::Camera(frame) => {
                let sequence = self.camera(now_ns, frame.image)?;
                debug_assert_eq!(sequence, frame.sequence, "the session counts its images");
                Ok(())
            }
            SessionEvent::Feedback(event) => self.feedback(now_ns, event),
            SessionEvent::Transition(record) => self.transition(now_ns, record),
            SessionEvent::EpisodeEnd { summary, clock } => {
                self.episode(now_ns, summary)?;
                match clock {
                    Some(stats) => self.metadata(CLOCK_METADATA, clock_record(summary, stats)),
                    None => Ok(()),
                }
            }
            SessionEvent::Evaluation(evaluation) => self.evaluation(now_ns, evaluation),
            SessionEvent::Client(client) => {
                self.metadata(CLIENT_METADATA, client_record(client, now_ns))
            }
            SessionEvent::Checkpoint {
                progress,
                agent_state,
            } => {
                self.attach(now_ns, CHECKPOINT_ATTACHMENT, agent_state)?;
                let json = serde_json::to_vec(progress).map_err(|source| LogError::Json {
                    topic: PROGRESS_ATTACHMENT,
                    source,
                })?;
                self.attach_json(now_ns, PROGRESS_ATTACHMENT, &json)?;
                self.close_chunk()
            }
            SessionEvent::Finished { agent_state, .. } => {
                self.attach(now_ns, AGENT_ATTACHMENT, agent_state)
            }
            SessionEvent::Step { .. }
            | SessionEvent::Executed { .. }
            | SessionEvent::Late { .. }
            | SessionEvent::Trained(_)
            | SessionEvent::Checkpointed(_)
            | SessionEvent::Resumed(_)
            | SessionEvent::Held => Ok(()),
        }
    }
}

/// The [`CLIENT_METADATA`] record: the client's `hello`, with the log time it came at.
fn client_record(client: &ClientInfo, log_time_ns: u64) -> BTreeMap<String, String> {
    BTreeMap::from([
        ("client".to_string(), client.client.clone()),
        ("protocol".to_string(), client.protocol.to_string()),
        ("log_time_ns".to_string(), log_time_ns.to_string()),
    ])
}

/// The [`CLOCK_METADATA`] record of an episode.
fn clock_record(episode: &EpisodeSummary, s: &TickStats) -> BTreeMap<String, String> {
    [
        ("run", episode.run.clone()),
        ("phase", episode.phase.name().to_string()),
        ("episode", episode.episode.to_string()),
        ("hz", s.hz.to_string()),
        ("ticks", s.ticks.to_string()),
        ("missed", s.missed.to_string()),
        ("jitter_p50_ns", s.p50_ns.to_string()),
        ("jitter_p99_ns", s.p99_ns.to_string()),
        ("jitter_max_ns", s.max_ns.to_string()),
    ]
    .map(|(k, v)| (k.to_string(), v))
    .into_iter()
    .collect()
}
