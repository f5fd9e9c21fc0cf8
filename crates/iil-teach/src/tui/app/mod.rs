//! The client's state, without the terminal or the socket: daemon messages and terminal keys
//! in, the teacher messages to send out. Times are durations since the client started.

use std::{collections::VecDeque, time::Duration};

use super::{
    keymap::Input,
    releases::{Keyboard, Releases, TerminalKey},
    scene::Scene,
};
use crate::{
    keys::{KeyEvent, KeyInput},
    protocol::{
        Clock, DaemonMessage, ExecutedMessage, ObservationMessage, Ready, StatusReply,
        TeacherMessage,
    },
    records::{EpisodeSummary, EvaluationSummary, Phase},
};

/// How often the client asks the daemon for its `status` (the run's feedback count, paused).
pub const STATUS_PERIOD: Duration = Duration::from_secs(1);

/// Steps of the current episode, and those during which the person had a key active.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct KeyedSteps {
    /// Observations seen in this episode.
    pub steps: u64,
    /// Of those, the steps during which a key was held or tapped.
    pub with_keys: u64,
}

/// A `step` answer the client owes the daemon (lockstep clock).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
struct Owed {
    step: u64,
    due: Duration,
}

/// The terminal client's state.
#[derive(Clone, Debug)]
pub struct App {
    ready: Ready,
    scene: Scene,
    keyboard: Keyboard,
    lockstep_period: Duration,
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
    owed: Option<Owed>,
    last_due: Option<Duration>,
    next_status: Duration,
    notice: Option<String>,
    quitting: bool,
}

impl App {
    /// A client for the session `ready` describes. With the lockstep clock the client answers
    /// every observation with `step` after `lockstep_period` (the pace a person watches at).
    pub fn new(ready: Ready, releases: Releases, lockstep_period: Duration) -> Self {
        App {
            scene: Scene::for_env(&ready),
            ready,
            keyboard: Keyboard::new(releases),
            lockstep_period,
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
            owed: None,
            last_due: None,
            next_status: Duration::ZERO,
            notice: None,
            quitting: false,
        }
    }

    /// A message from the daemon arrived at `now`.
    pub fn daemon(&mut self, message: DaemonMessage, now: Duration) {
        match message {
            DaemonMessage::Ready(ready) => {
                self.scene = Scene::for_env(&ready);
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
                self.owe(l.step, now);
            }
            DaemonMessage::Executed(e) => {
                let current = self
                    .observation
                    .as_ref()
                    .is_some_and(|o| (o.phase, o.episode, o.step) == (e.phase, e.episode, e.step));
                if current {
                    self.episode_return += e.reward;
                }
                self.executed = Some(e);
            }
            DaemonMessage::EpisodeEnd(e) => self.last_episode = Some(e),
            DaemonMessage::Evaluation(e) => self.last_evaluation = Some(e),
            DaemonMessage::Status(s) => {
                self.paused = s.paused;
                self.status = Some(s);
            }
            DaemonMessage::Checkpointed(c) => {
                self.notice = Some(format!("checkpoint saved at step {}", c.global_step))
            }
            DaemonMessage::Error(e) => self.notice = Some(format!("daemon: {e}")),
            DaemonMessage::Waiting { .. } | DaemonMessage::Finished(_) => {}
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
        self.owe(o.step, now);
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

    /// Lockstep: the daemon waits for an answer for `step`, shown at `now`. One answer every
    /// period: after the previous answer's time, not after arrival, so the daemon's own time
    /// per step does not slow the pace.
    fn owe(&mut self, step: u64, now: Duration) {
        if self.ready.clock != Clock::Lockstep {
            return;
        }
        let due = self.last_due.map_or(now + self.lockstep_period, |last| {
            (last + self.lockstep_period).max(now)
        });
        self.last_due = Some(due);
        self.owed = Some(Owed { step, due });
    }

    /// A terminal key arrived at `now`; returns the messages to send.
    pub fn input(&mut self, input: Input, what: TerminalKey, now: Duration) -> Vec<TeacherMessage> {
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
                    TeacherMessage::Resume {}
                }]
            }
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
    /// and with the lockstep clock the `step` answer of the latest observation.
    pub fn tick(&mut self, now: Duration) -> Vec<TeacherMessage> {
        let mut out = key_messages(self.keyboard.tick(now));
        if now >= self.next_status {
            self.next_status = now + STATUS_PERIOD;
            out.push(TeacherMessage::Status {});
        }
        if let Some(owed) = self.owed.filter(|o| o.due <= now && !self.paused) {
            self.owed = None;
            out.push(TeacherMessage::Step { step: owed.step });
        }
        out
    }

    /// The latest time the loop may sleep until before calling [`tick`](Self::tick).
    pub fn next_deadline(&self) -> Duration {
        let owed = self.owed.map(|o| o.due);
        [Some(self.next_status), self.keyboard.next_deadline(), owed]
            .into_iter()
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

    /// How the env is drawn.
    pub fn scene(&self) -> &Scene {
        &self.scene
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
mod tests;
