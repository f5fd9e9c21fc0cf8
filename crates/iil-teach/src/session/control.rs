//! What the session does for its observers: it tells them every event, acts on what they
//! ask ([`Requests`]: end the episode, checkpoint, stop, hold while paused) and keeps and
//! restores checkpoints. A checkpoint is the agent's state and the session's counters
//! ([`Progress`]), from which [`Session::resume`] continues in a new log.

use crate::contract::{Record, Requests, RunError, SessionEvent};
use crate::records::{FeedbackEvent, Phase, Progress};

use super::Session;

/// Requests waiting to be acted on.
#[derive(Debug, Default)]
pub(super) struct Pending {
    pub(super) end_episode: bool,
    pub(super) stop: bool,
}

impl<R: Record> Session<R> {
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

    /// Keeps a checkpoint, the agent's state and the session's counters (the log attaches
    /// and flushes them: the checkpoint survives the process being killed); returns the
    /// counters.
    pub fn checkpoint(&mut self) -> Result<Progress, RunError> {
        let agent_state = self.agent.save()?;
        let progress = self.progress();
        let checkpoint = SessionEvent::Checkpoint {
            progress: &progress,
            agent_state: &agent_state,
        };
        let asked = self.tell(&checkpoint)?;
        self.act_on(asked)?;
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
        self.test_ahead.clear();
        self.summary.training.clone_from(&progress.training);
        self.summary.solved_at = progress.solved_at;
        self.summary.solved_after_steps = progress.solved_after_steps;
        self.summary.test_returns.clone_from(&progress.test_returns);
        self.notify(SessionEvent::Resumed(progress))
    }

    /// Tells every observer `event` and acts on what they ask, holding while one says so.
    pub(super) fn notify(&mut self, event: SessionEvent<'_>) -> Result<(), RunError> {
        let mut asked = self.tell(&event)?;
        let mut held = false;
        loop {
            let hold = asked.hold;
            self.act_on(asked)?;
            if !hold || self.pending.stop {
                break;
            }
            held = true;
            asked = self.tell(&SessionEvent::Held)?;
        }
        if held && let Some(ticker) = &mut self.ticker {
            ticker.restart();
        }
        Ok(())
    }

    /// Whether anyone draws the env in `phase` ([`Observer::wants_scene`]).
    pub(super) fn wants_scene(&self, phase: Phase) -> bool {
        self.record.wants_scene(phase)
            || self.observers.iter().any(|o| o.wants_scene(phase))
            || self.teacher.wants_scene(phase)
    }

    /// Tells `event` to the record, the other observers and the teacher, in that order;
    /// returns what they ask.
    fn tell(&mut self, event: &SessionEvent<'_>) -> Result<Requests, RunError> {
        let now = self.now_ns;
        let mut asked = self.record.notify(now, event)?;
        for observer in &mut self.observers {
            asked = asked.merge(observer.notify(now, event)?);
        }
        Ok(asked.merge(self.teacher.notify(now, event)?))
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
            let reply = self.tell(&SessionEvent::Feedback(&event))?;
            self.act_on(reply)?;
        }
        if let Some(client) = asked.client {
            let reply = self.tell(&SessionEvent::Client(&client))?;
            self.act_on(reply)?;
        }
        if asked.checkpoint {
            let progress = self.checkpoint()?;
            let reply = self.tell(&SessionEvent::Checkpointed(&progress))?;
            self.act_on(reply)?;
        }
        if let Some(phases) = asked.watch {
            self.watch(&phases);
        }
        self.pending.end_episode |= asked.end_episode;
        self.pending.stop |= asked.stop;
        Ok(())
    }
}
