//! When the client answers and starts: with the lockstep clock, the `step` answer it owes for
//! the latest observation (a taught or watched step a period after the previous answer, any
//! other at once); the training episode the daemon waits to start (Enter, or a countdown);
//! which phases besides training the person watches.

use std::time::Duration;

use crate::{protocol::TeacherMessage, records::Phase};

/// The phases besides training that `v` watches.
const WATCHABLE: [Phase; 2] = [Phase::Eval, Phase::Test];

/// How the client paces the session.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Pacing {
    /// With the lockstep clock: the time between two answers to a watched or taught step.
    pub lockstep_period: Duration,
    /// Start each training episode by itself this long after the daemon waits with it
    /// (`None`: only Enter starts it).
    pub countdown: Option<Duration>,
}

/// A training episode the daemon waits to start (`waiting`).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct Waiting {
    /// The training episode.
    pub episode: u64,
    /// With a countdown: when the client starts it by itself.
    pub starts_at: Option<Duration>,
}

/// A `step` answer the client owes the daemon (lockstep clock).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
struct Owed {
    step: u64,
    due: Duration,
}

/// The answers owed, the start awaited, the phases watched.
#[derive(Clone, Debug)]
pub(super) struct Pace {
    pacing: Pacing,
    owed: Option<Owed>,
    last_due: Option<Duration>,
    waiting: Option<Waiting>,
    watching: bool,
}

impl Pace {
    pub(super) fn new(pacing: Pacing) -> Self {
        Pace {
            pacing,
            owed: None,
            last_due: None,
            waiting: None,
            watching: false,
        }
    }

    /// A person sees the steps of `phase` at the clock's pace: training, and the phases
    /// watched.
    pub(super) fn watched(&self, phase: Phase) -> bool {
        phase == Phase::Train || (self.watching && WATCHABLE.contains(&phase))
    }

    /// Lockstep: the daemon waits for an answer for `step`, shown at `now`. A `watched` step
    /// is answered one period after the previous answer's time, not after arrival, so the
    /// daemon's own time per step does not slow the pace; another at once.
    pub(super) fn owe(&mut self, step: u64, watched: bool, now: Duration) {
        let period = self.pacing.lockstep_period;
        let due = match (watched, self.last_due) {
            (false, _) => now,
            (true, None) => now + period,
            (true, Some(last)) => (last + period).max(now),
        };
        self.last_due = watched.then_some(due);
        self.owed = Some(Owed { step, due });
    }

    /// The daemon waits with training episode `episode` since `now`.
    pub(super) fn wait(&mut self, episode: u64, now: Duration) {
        self.waiting = Some(Waiting {
            episode,
            starts_at: self.pacing.countdown.map(|c| now + c),
        });
    }

    /// `resume`, which also starts the training episode the daemon waits with: its first
    /// step's answer is due a period from now.
    pub(super) fn resume(&mut self, now: Duration) -> TeacherMessage {
        if self.waiting.take().is_some()
            && let Some(owed) = &mut self.owed
        {
            owed.due = now + self.pacing.lockstep_period;
            self.last_due = Some(owed.due);
        }
        TeacherMessage::Resume {}
    }

    /// Watch the evaluation and test episodes, or stop watching them.
    pub(super) fn toggle_watch(&mut self) -> TeacherMessage {
        self.watching = !self.watching;
        let phases = if self.watching {
            WATCHABLE.to_vec()
        } else {
            vec![]
        };
        TeacherMessage::Watch { phases }
    }

    /// The run is over: nothing is owed or awaited any more.
    pub(super) fn finish(&mut self) {
        self.waiting = None;
        self.owed = None;
    }

    /// What is due at `now`: the `resume` of a countdown that ran out, the `step` answer
    /// unless the session is `paused` or waits for its start.
    pub(super) fn due(&mut self, now: Duration, paused: bool) -> Vec<TeacherMessage> {
        let mut out = vec![];
        if self
            .waiting
            .and_then(|w| w.starts_at)
            .is_some_and(|t| t <= now)
        {
            out.push(self.resume(now));
        }
        let answering = !paused && self.waiting.is_none();
        if let Some(owed) = self.owed.filter(|o| o.due <= now && answering) {
            self.owed = None;
            out.push(TeacherMessage::Step { step: owed.step });
        }
        out
    }

    /// The next times something may be due.
    pub(super) fn deadlines(&self) -> [Option<Duration>; 2] {
        [
            self.owed.map(|o| o.due),
            self.waiting.and_then(|w| w.starts_at),
        ]
    }

    pub(super) fn waiting(&self) -> Option<Waiting> {
        self.waiting
    }

    pub(super) fn watching(&self) -> bool {
        self.watching
    }
}
