//! The client's state, without the terminal or the socket: daemon messages and terminal keys
//! in, the teacher messages to send out. Times are durations since the client started.

mod pace;

use std::{collections::VecDeque, time::Duration};

use iil_envs::Action;

use super::{
    keymap::Input,
    releases::{Keyboard, Releases, TerminalKey},
};
use crate::{
    keys::{KeyEvent, KeyInput},
    protocol::{
        Clock, DaemonMessage, ExecutedMessage, FinishedMessage, ObservationMessage, Ready,
        StatusReply, TeacherMessage,
    },
    records::{EpisodeSummary, EvaluationSummary, Phase},
};

use pace::Pace;
pub use pace::{Pacing, Waiting};

/// How often the client asks the daemon for its `status` (the run's feedback count, paused).
pub const STATUS_PERIOD: Duration = Duration::from_secs(1);
/// How long a correction just executed stays drawn (as the page does).
pub const CORRECTION_SHOWN: Duration = Duration::from_millis(300);
/// Steps of the current episode, and those during which the person had a key active.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct KeyedSteps {
    /// Observations seen in this episode.
    pub steps: u64,
    /// Of those, the steps during which a key was held or tapped.
    pub with_keys: u64,
}

/// The terminal client's state.
#[derive(Clone, Debug)]
pub struct App {
    ready: Ready,
    keyboard: Keyboard,
    pace: Pace,
    observation: Option<ObservationMessage>,
    last_episode: Option<EpisodeSummary>,
    last_evaluation: Option<EvaluationSummary>,
    status: Option<StatusReply>,
    paused: bool,
    keyed: KeyedSteps,
    episode_return: f64,
    executed: Option<ExecutedMessage>,
    key_since_observation: bool,
    arrivals: VecDeque<Duration>,
    next_status: Duration,
    notice: Option<String>,
    quitting: bool,
    correction: Option<(Action, Duration)>,
    finished: Option<FinishedMessage>,
    now: Duration,
}

impl App {
    /// A client for the session `ready` describes. With the lockstep clock the client answers
    /// every taught or watched observation with `step` after `pacing.lockstep_period` (the
    /// pace a person watches at), the others at once.
    pub fn new(ready: Ready, releases: Releases, pacing: Pacing) -> Self {
        App {
            ready,
            keyboard: Keyboard::new(releases),
            pace: Pace::new(pacing),
            observation: None,
            last_episode: None,
            last_evaluation: None,
            status: None,
            paused: false,
            keyed: KeyedSteps::default(),
            episode_return: 0.0,
            executed: None,
            key_since_observation: false,
            arrivals: VecDeque::new(),
            next_status: Duration::ZERO,
            notice: None,
            quitting: false,
            correction: None,
            finished: None,
            now: Duration::ZERO,
        }
    }

    /// A message from the daemon arrived at `now`.
    pub fn daemon(&mut self, message: DaemonMessage, now: Duration) {
        self.now = now;
        match message {
            DaemonMessage::Ready(ready) => {
                self.ready = ready;
                self.observation = None;
                self.keyed = KeyedSteps::default();
            }
            DaemonMessage::Observation(o) => self.observe(o, now),
            DaemonMessage::Late(l) => {
                self.notice = Some(format!(
                    "episode over: late keys still count ({}/{})",
                    l.tick, l.ticks
                ));
                self.owe(l.step, true, now);
            }
            DaemonMessage::Executed(e) => {
                let shown = self
                    .observation
                    .as_ref()
                    .filter(|o| (o.phase, o.episode, o.step) == (e.phase, e.episode, e.step));
                if let Some(o) = shown {
                    self.episode_return += e.reward;
                    if e.action != o.proposed {
                        self.correction = Some((e.action.clone(), now + CORRECTION_SHOWN));
                    }
                }
                self.executed = Some(e);
            }
            DaemonMessage::EpisodeEnd(e) => self.last_episode = Some(e),
            DaemonMessage::Evaluation(e) => self.last_evaluation = Some(e),
            DaemonMessage::Status(s) => {
                // Waiting for a start is the daemon's pause, not the person's.
                self.paused = s.paused && self.pace.waiting().is_none();
                self.status = Some(s);
            }
            DaemonMessage::Checkpointed(c) => {
                self.notice = Some(format!("checkpoint saved at step {}", c.global_step))
            }
            DaemonMessage::Error(e) => self.notice = Some(format!("daemon: {e}")),
            DaemonMessage::Waiting { episode } => self.pace.wait(episode, now),
            DaemonMessage::Finished(f) => {
                self.pace.finish();
                self.finished = Some(f);
            }
        }
    }

    fn observe(&mut self, o: ObservationMessage, now: Duration) {
        let same_episode = self
            .observation
            .as_ref()
            .is_some_and(|p| (p.phase, p.episode) == (o.phase, o.episode) && p.step < o.step);
        if !same_episode {
            self.keyed = KeyedSteps::default();
            self.episode_return = 0.0;
        }
        self.keyed.steps += 1;
        if self.key_since_observation {
            self.keyed.with_keys += 1;
        }
        self.key_since_observation = !self.keyboard.held().is_empty();
        self.owe(o.step, self.pace.watched(o.phase), now);
        self.arrivals.push_back(now);
        while self
            .arrivals
            .front()
            .is_some_and(|&t| now.saturating_sub(t) > Duration::from_secs(1))
        {
            self.arrivals.pop_front();
        }
        self.observation = Some(o);
    }

    /// Lockstep: the daemon waits for an answer for `step` ([`Pace::owe`]).
    fn owe(&mut self, step: u64, watched: bool, now: Duration) {
        if self.ready.clock == Clock::Lockstep {
            self.pace.owe(step, watched, now);
        }
    }

    /// A terminal key arrived at `now`; returns the messages to send.
    pub fn input(&mut self, input: Input, what: TerminalKey, now: Duration) -> Vec<TeacherMessage> {
        self.now = now;
        if let Input::Key(key) = input {
            return self.key(key, what, now);
        }
        if what != TerminalKey::Down {
            return vec![];
        }
        match input {
            Input::Key(_) => vec![],
            Input::TogglePause => {
                self.paused = !self.paused;
                vec![if self.paused {
                    TeacherMessage::Pause {}
                } else {
                    self.pace.resume(now)
                }]
            }
            Input::Start if self.pace.waiting().is_some() => vec![self.pace.resume(now)],
            Input::Start => vec![],
            Input::ToggleWatch => vec![self.pace.toggle_watch()],
            Input::Reset => vec![TeacherMessage::Reset {}],
            Input::Checkpoint => {
                self.notice = Some("checkpoint asked for".into());
                vec![TeacherMessage::Checkpoint {}]
            }
            Input::Quit => {
                self.quitting = true;
                let mut out = key_messages(self.keyboard.release_all());
                out.push(TeacherMessage::Shutdown {});
                out
            }
        }
    }

    fn key(&mut self, key: KeyInput, what: TerminalKey, now: Duration) -> Vec<TeacherMessage> {
        if !self.ready.keys.contains(&key) {
            if what == TerminalKey::Down {
                self.notice = Some(format!("`{key}` has no meaning in {}", self.ready.env));
            }
            return vec![];
        }
        let events = self.keyboard.terminal(key, what, now);
        if events.iter().any(|&(_, e)| e == KeyEvent::Press) {
            self.key_since_observation = true;
        }
        key_messages(events)
    }

    /// The messages due at `now`: releases of keys whose repeat stopped, the periodic `status`,
    /// the `resume` of a countdown that ran out, and with the lockstep clock the `step` answer
    /// of the latest observation.
    pub fn tick(&mut self, now: Duration) -> Vec<TeacherMessage> {
        self.now = now;
        let mut out = key_messages(self.keyboard.tick(now));
        if now >= self.next_status {
            self.next_status = now + STATUS_PERIOD;
            out.push(TeacherMessage::Status {});
        }
        out.extend(self.pace.due(now, self.paused));
        out
    }

    /// The latest time the loop may sleep until before calling [`tick`](Self::tick).
    pub fn next_deadline(&self) -> Duration {
        [Some(self.next_status), self.keyboard.next_deadline()]
            .into_iter()
            .chain(self.pace.deadlines())
            .flatten()
            .min()
            .unwrap_or(self.next_status)
    }

    /// The person quit (`q`): the client has asked the daemon to shut the session down.
    pub fn quitting(&self) -> bool {
        self.quitting
    }

    /// The session's `ready`.
    pub fn ready(&self) -> &Ready {
        &self.ready
    }

    /// The latest observation.
    pub fn observation(&self) -> Option<&ObservationMessage> {
        self.observation.as_ref()
    }

    /// The phase of the latest observation.
    pub fn phase(&self) -> Option<Phase> {
        self.observation.as_ref().map(|o| o.phase)
    }

    /// The sum of the rewards of the current episode's executed steps.
    pub fn episode_return(&self) -> f64 {
        self.episode_return
    }

    /// The latest executed step (the action the env was stepped with, its reward).
    pub fn executed(&self) -> Option<&ExecutedMessage> {
        self.executed.as_ref()
    }

    /// The latest finished episode.
    pub fn last_episode(&self) -> Option<&EpisodeSummary> {
        self.last_episode.as_ref()
    }

    /// The latest evaluation.
    pub fn last_evaluation(&self) -> Option<&EvaluationSummary> {
        self.last_evaluation.as_ref()
    }

    /// The latest `status` reply.
    pub fn status(&self) -> Option<&StatusReply> {
        self.status.as_ref()
    }

    /// The session is paused (as the client asked, until a `status` reply says otherwise).
    pub fn paused(&self) -> bool {
        self.paused
    }

    /// This episode's steps with and without keys.
    pub fn keyed(&self) -> KeyedSteps {
        self.keyed
    }

    /// Observations that arrived in the second before the latest one.
    pub fn observation_rate(&self) -> usize {
        self.arrivals.len()
    }

    /// The keys held now.
    pub fn held(&self) -> Vec<KeyInput> {
        self.keyboard.held()
    }

    /// How the client learns of key releases.
    pub fn releases(&self) -> Releases {
        self.keyboard.releases()
    }

    /// The training episode the daemon waits to start, if it does.
    pub fn waiting(&self) -> Option<Waiting> {
        self.pace.waiting()
    }

    /// With a countdown: the time until the waiting episode starts by itself.
    pub fn countdown_left(&self) -> Option<Duration> {
        let starts_at = self.pace.waiting()?.starts_at?;
        Some(starts_at.saturating_sub(self.now))
    }

    /// The evaluation and test episodes are watched (`v`; off at the start, as the daemon's
    /// default).
    pub fn watching(&self) -> bool {
        self.pace.watching()
    }

    /// The correction executed at the latest step, while it is drawn (`CORRECTION_SHOWN`):
    /// the executed action, which differs from the proposed one.
    pub fn correction(&self) -> Option<&Action> {
        self.correction
            .as_ref()
            .filter(|(_, until)| self.now < *until)
            .map(|(action, _)| action)
    }

    /// The run's summary, once the daemon sent `finished`.
    pub fn finished(&self) -> Option<&FinishedMessage> {
        self.finished.as_ref()
    }

    /// Shows `text` to the person as the latest notice.
    pub fn notify(&mut self, text: String) {
        self.notice = Some(text);
    }

    /// The latest notice for the person (a refused line, a key without meaning).
    pub fn notice(&self) -> Option<&str> {
        self.notice.as_deref()
    }
}

fn key_messages(events: Vec<(KeyInput, KeyEvent)>) -> Vec<TeacherMessage> {
    events
        .into_iter()
        .map(|(key, event)| TeacherMessage::Key { key, event })
        .collect()
}

#[cfg(test)]
pub(super) mod tests;
