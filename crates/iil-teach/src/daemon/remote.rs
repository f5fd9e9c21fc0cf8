//! The teacher outside the process, as a [`Teacher`] of the one teaching loop: it streams
//! the session's events to its client as protocol messages and turns the client's lines into
//! feedback and [`Requests`].
//!
//! Lockstep: after each `observation` it waits for the answer for that step (`feedback`,
//! `intervene`, `step`; also `reset` and `shutdown`), handling every other line meanwhile.
//! Realtime: it never waits; at each tick it takes what arrived since the last one (answers
//! naming the latest observation's step, key events) and applies it to this tick's step.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use iil_core::Feedback;
use iil_envs::{Keys, Space};

use super::link::{Incoming, Link};
use super::wire;
use crate::contract::{
    Observer, Requests, RunError, SessionEvent, StepIndex, Teacher, TeacherError, TeacherView,
};
use crate::convert::to_core_action;
use crate::keys::{KeyInput, KeyTracker};
use crate::log::Topic;
use crate::protocol::{
    CheckpointedMessage, Clock, DaemonMessage, ErrorCode, ErrorReply, ExecutedMessage, Expect,
    FeedbackSpace, FinishedMessage, ImageRef, LateMessage, ObsPayload, ObservationMessage,
    PROTOCOL_VERSION, StatusReply, TeacherMessage, decode,
};
use crate::records::{ClientInfo, FeedbackSignal, FeedbackSource, Phase, RunSummary};
use crate::teacher::TeacherKind;

/// How often a wait looks at the stop flag (a signal).
const POLL: Duration = Duration::from_millis(20);

/// What a remote teacher teaches and how.
#[derive(Clone, Debug)]
pub struct RemoteSetup {
    /// The run's name (for `status`).
    pub run: String,
    /// The kind of teacher the run was configured with (for logs).
    pub kind: TeacherKind,
    /// The session's clock.
    pub clock: Clock,
    /// What `feedback` must look like.
    pub feedback: FeedbackSpace,
    /// The env's action space (for `intervene`).
    pub action_space: Space,
    /// The fine keys' strength relative to the coarse ones.
    pub fine: f32,
    /// The env's control period (lockstep: the simulated time of a step).
    pub control_dt: Duration,
}

/// The daemon's client as a teacher.
pub struct RemoteTeacher {
    link: Link,
    setup: RemoteSetup,
    /// Set by a signal handler: stop after the current step.
    stop: Arc<AtomicBool>,
    start: Instant,
    keys: KeyTracker,
    /// The keys of the current step's tick.
    step_keys: Keys,
    /// The step of the latest observation.
    current: Option<StepIndex>,
    /// Lockstep: the current step has its answer.
    answered: bool,
    /// The protocol feedback for the current step (lockstep) or the next tick (realtime).
    answer: Option<Feedback>,
    source: FeedbackSource,
    paused: bool,
    /// The connection is gone.
    gone: bool,
    asked: Requests,
    /// The client's first message arrived (and was recorded as [`ClientInfo`]).
    introduced: bool,
    /// The client draws scenes (`hello.scenes`).
    scenes: bool,
    /// The client starts each training episode (`hello.wait_for_start`).
    wait_for_start: bool,
    /// The phases besides training the client watches (`watch`).
    watched: Vec<Phase>,
    /// A training episode's first step is shown and waits for `resume`.
    waiting: bool,
    global_step: u64,
    feedback_count: u64,
}

impl RemoteTeacher {
    /// The teacher behind `link`; `stop` is a signal's flag.
    pub fn new(link: Link, setup: RemoteSetup, stop: Arc<AtomicBool>) -> Self {
        RemoteTeacher {
            link,
            setup,
            stop,
            start: Instant::now(),
            keys: KeyTracker::new(),
            step_keys: Keys::default(),
            current: None,
            answered: false,
            answer: None,
            source: FeedbackSource::Protocol,
            paused: false,
            gone: false,
            asked: Requests::default(),
            introduced: false,
            scenes: false,
            wait_for_start: false,
            watched: Vec::new(),
            waiting: false,
            global_step: 0,
            feedback_count: 0,
        }
    }

    /// Waits up to `within` for the client's first line, so that a `hello` sent at once after
    /// `ready` applies from the session's first step (its scenes, its start).
    pub fn greet(&mut self, within: Duration) {
        let deadline = Instant::now() + within;
        self.pump(true, |t| t.introduced || Instant::now() >= deadline);
        // The session starts now: arrivals count from here, as the session's time does.
        self.start = Instant::now();
    }

    fn lockstep(&self) -> bool {
        self.setup.clock == Clock::Lockstep
    }

    /// Now on the teacher's time axis: wall time since the start (realtime), or the
    /// simulated time of the current step (lockstep; the late ticks after an episode share
    /// the time of the step after its last, as the log's records do).
    fn now(&self) -> Duration {
        match self.setup.clock {
            Clock::Lockstep => self.setup.control_dt * self.global_step as u32,
            Clock::Realtime { .. } => self.start.elapsed(),
        }
    }

    fn send(&mut self, message: &DaemonMessage) {
        if self.gone {
            return;
        }
        if self.link.send(message).is_err() {
            self.hang_up();
        }
    }

    /// The client is gone: the session stops after the current step.
    fn hang_up(&mut self) {
        self.gone = true;
        self.asked.stop = true;
        self.answered = true;
    }

    fn refuse(&mut self, line: u64, code: ErrorCode, message: String) {
        self.send(&DaemonMessage::Error(ErrorReply::at(line, code, message)));
    }

    fn check_signal(&mut self) {
        if self.stop.load(Ordering::Relaxed) {
            self.asked.stop = true;
            self.answered = true;
        }
    }

    /// Handles what arrived until `done` holds, waiting (lockstep) or not (realtime drain).
    fn pump(&mut self, wait: bool, done: impl Fn(&Self) -> bool) {
        loop {
            self.check_signal();
            if self.gone || done(self) {
                return;
            }
            let item = match wait {
                true => self.link.recv_timeout(POLL),
                false => self.link.try_recv(),
            };
            match item {
                Some(item) => self.handle(item),
                None if wait => {}
                None => return,
            }
        }
    }

    fn handle(&mut self, item: Incoming) {
        let (arrived, number, text) = match item {
            Incoming::Line {
                arrived,
                number,
                text,
            } => (arrived, number, text),
            Incoming::Closed(_) => return self.hang_up(),
        };
        let text = match text {
            Ok(text) => text,
            Err(reply) => return self.send(&DaemonMessage::Error(reply)),
        };
        let expect = Expect {
            step: self.current.filter(|_| !self.answered).map(|c| c.step),
            feedback: &self.setup.feedback,
            action_space: &self.setup.action_space,
            clock: self.setup.clock,
        };
        match decode(number, &text, &expect) {
            Ok(message) => self.apply(number, arrived, message),
            Err(reply) => self.send(&DaemonMessage::Error(reply)),
        }
    }

    fn apply(&mut self, line: u64, arrived: Instant, message: TeacherMessage) {
        if !self.introduced {
            self.introduced = true;
            let (client, protocol) = match &message {
                TeacherMessage::Hello {
                    protocol, client, ..
                } => (client.clone().unwrap_or_default(), *protocol),
                _ => (String::new(), PROTOCOL_VERSION),
            };
            self.asked.client = Some(ClientInfo { client, protocol });
        }
        let taught = self.current.is_some_and(|c| c.phase == Phase::Train);
        match message {
            TeacherMessage::Hello {
                scenes,
                wait_for_start,
                ..
            } => {
                self.scenes = scenes;
                self.wait_for_start = wait_for_start;
            }
            TeacherMessage::Feedback { step, .. } | TeacherMessage::Intervene { step, .. }
                if !taught =>
            {
                let phase = self.current.map_or("no", |c| c.phase.name());
                let text = format!("step {step} is in the {phase} phase, which has no teacher");
                self.refuse(line, ErrorCode::NotAllowed, text);
            }
            TeacherMessage::Feedback { h, .. } => {
                self.answer = wire::from_h(&h, &self.setup.feedback);
                self.answered = true;
            }
            TeacherMessage::Intervene { action, .. } => {
                self.answer = Some(Feedback::Intervention(to_core_action(&action)));
                self.answered = true;
            }
            TeacherMessage::Step { .. } => self.answered = true,
            TeacherMessage::Key { key, event } => {
                let at = match self.setup.clock {
                    Clock::Lockstep => self.now(),
                    Clock::Realtime { .. } => arrived.saturating_duration_since(self.start),
                };
                match key {
                    // Like `reset`: the episode ends after this step, which it answers.
                    KeyInput::Restart if event == crate::keys::KeyEvent::Press => {
                        self.asked.end_episode = true;
                        self.answered = true;
                    }
                    KeyInput::Restart => {}
                    KeyInput::Feedback(k) => self.keys.event(at, k, event),
                }
                let signal = FeedbackSignal::Key { key, event };
                let arrival = at.as_nanos() as u64;
                self.asked
                    .received
                    .push((arrival, FeedbackSource::Keyboard, signal));
            }
            TeacherMessage::Reset {} => {
                self.asked.end_episode = true;
                self.answered = true;
            }
            TeacherMessage::Pause {} => self.paused = true,
            TeacherMessage::Resume {} => self.paused = false,
            TeacherMessage::Watch { phases } => {
                self.watched.clone_from(&phases);
                self.asked.watch = Some(phases);
            }
            TeacherMessage::Checkpoint {} => self.asked.checkpoint = true,
            TeacherMessage::Status {} => {
                let status = self.status();
                self.send(&DaemonMessage::Status(status));
            }
            TeacherMessage::Shutdown {} => {
                self.asked.stop = true;
                self.answered = true;
            }
        }
    }

    fn status(&self) -> StatusReply {
        let at = self.current.unwrap_or(StepIndex {
            phase: Phase::Pretrain,
            episode: 0,
            step: 0,
        });
        StatusReply {
            run: self.setup.run.clone(),
            phase: at.phase,
            episode: at.episode,
            step: at.step,
            global_step: self.global_step,
            paused: self.paused,
            clock: self.setup.clock,
            feedback_count: self.feedback_count,
        }
    }

    fn take(&mut self) -> Requests {
        std::mem::take(&mut self.asked)
    }

    /// Shows the client the tick `at` with `message` (an `observation` or a `late` tick) and,
    /// in lockstep, waits for its answer; either way notes the keys of the tick.
    fn tick(&mut self, at: StepIndex, message: DaemonMessage) {
        if !self.lockstep() {
            self.realtime_keys();
        }
        self.show(at, message);
        if self.lockstep() {
            self.lockstep_answer();
        }
    }

    /// Realtime: takes what arrived since the last tick (answers naming the step shown then)
    /// and the keys held or pressed meanwhile.
    fn realtime_keys(&mut self) {
        self.pump(false, |_| false);
        self.step_keys = self.keys.tick(self.now());
    }

    /// Lockstep: waits for the answer to the step shown; the keys sent meanwhile count.
    fn lockstep_answer(&mut self) {
        self.pump(true, |t| t.answered);
        self.step_keys = self.keys.tick(self.now());
    }

    /// Shows the tick `at`: an answer naming it counts from now.
    fn show(&mut self, at: StepIndex, message: DaemonMessage) {
        self.current = Some(at);
        self.answered = false;
        // Lockstep: the answer comes now. Realtime: the answer that arrived since the last
        // tick acts at this one, if it takes feedback; it does not wait for the next that does.
        if self.lockstep() || at.phase != Phase::Train {
            self.answer = None;
        }
        self.send(&message);
    }

    /// The first step of a training episode, when the client starts episodes: shows it and
    /// pauses (`waiting`); once `resume` ends the hold, the step takes its answer and keys.
    fn wait_for_start(&mut self, at: StepIndex, message: DaemonMessage) {
        if !self.lockstep() {
            self.realtime_keys();
        }
        self.show(at, message);
        self.send(&DaemonMessage::Waiting {
            episode: at.episode,
        });
        self.paused = true;
        self.waiting = true;
        self.asked.hold = true;
    }

    /// The episode the client was `waiting` with starts.
    fn started(&mut self) {
        self.waiting = false;
        match self.lockstep() {
            true => self.lockstep_answer(),
            false => self.realtime_keys(),
        }
    }

    /// The run's summary for the client.
    fn finished(&self, summary: &RunSummary) -> FinishedMessage {
        FinishedMessage {
            run: summary.name.clone(),
            episodes: summary.training.len() as u64,
            threshold: summary.threshold,
            solved_at: summary.solved_at,
            final_eval_mean: summary.final_eval_mean(),
            test_returns: summary.test_returns.clone(),
            test_mean: summary.test_mean(),
            global_step: self.global_step,
            feedback_count: self.feedback_count,
        }
    }

    /// The feedback of the current tick: the client's answer, or else its keys through the
    /// env's key mapping.
    fn answer_or_keys(&mut self, env: &dyn iil_envs::Env) -> Option<Feedback> {
        let feedback = match self.answer.take() {
            Some(f) => {
                self.source = FeedbackSource::Protocol;
                Some(f)
            }
            None => {
                self.source = FeedbackSource::Keyboard;
                wire::from_keys(self.step_keys, &self.setup.feedback, env, self.setup.fine)
            }
        };
        self.feedback_count += u64::from(feedback.is_some());
        feedback
    }
}

impl Teacher for RemoteTeacher {
    /// A person's keys stay held across episodes: a key is held from press to release.
    fn new_episode(&mut self) {}

    fn feedback(&mut self, view: TeacherView<'_>) -> Result<Option<Feedback>, TeacherError> {
        Ok(self.answer_or_keys(view.env))
    }

    fn feedback_after_end(
        &mut self,
        env: &dyn iil_envs::Env,
        _t: u64,
    ) -> Result<Option<Feedback>, TeacherError> {
        Ok(self.answer_or_keys(env))
    }

    fn source(&self) -> FeedbackSource {
        self.source
    }
}

/// The relay: the session's events the client is shown, and its control messages back.
impl Observer for RemoteTeacher {
    fn notify(&mut self, _now_ns: u64, event: &SessionEvent<'_>) -> Result<Requests, RunError> {
        match *event {
            SessionEvent::Step {
                at,
                obs,
                image,
                state,
                proposed,
                scene,
            } => {
                let obs = match image {
                    Some(frame) => ObsPayload::Image(ImageRef {
                        topic: Topic::Camera.name().to_string(),
                        sequence: frame.sequence,
                        height: frame.image.height,
                        width: frame.image.width,
                    }),
                    None => ObsPayload::Vector(obs.to_vec()),
                };
                let message = DaemonMessage::Observation(ObservationMessage {
                    episode: at.episode,
                    step: at.step,
                    phase: at.phase,
                    obs,
                    state: state.to_vec(),
                    proposed: crate::convert::to_env_action(proposed),
                    scene: scene.cloned(),
                });
                match self.wait_for_start && at.phase == Phase::Train && at.step == 0 {
                    true => self.wait_for_start(at, message),
                    false => self.tick(at, message),
                }
            }
            SessionEvent::Late { at, tick, ticks } => {
                let message = DaemonMessage::Late(LateMessage {
                    episode: at.episode,
                    step: at.step,
                    tick,
                    ticks,
                });
                self.tick(at, message);
                // A `pause` during the late ticks holds the session after this one.
                self.asked.hold = self.paused && !self.asked.stop;
            }
            SessionEvent::Executed {
                at,
                action,
                reward,
                terminated,
                truncated,
            } => {
                self.global_step += 1;
                self.send(&DaemonMessage::Executed(ExecutedMessage {
                    episode: at.episode,
                    step: at.step,
                    phase: at.phase,
                    action: crate::convert::to_env_action(action),
                    reward,
                    terminated,
                    truncated,
                }));
                // Control lines sent after the step's answer (`pause`, ...) act now.
                self.pump(false, |_| false);
                self.asked.hold = self.paused && !self.asked.stop;
            }
            SessionEvent::Held => {
                self.pump(true, |t| {
                    !t.paused || t.asked.stop || t.asked.checkpoint || t.asked.end_episode
                });
                self.asked.hold = self.paused && !self.asked.stop;
                if !self.asked.hold && self.waiting {
                    self.started();
                }
            }
            SessionEvent::Checkpointed(progress) => {
                self.send(&DaemonMessage::Checkpointed(CheckpointedMessage {
                    global_step: progress.global_steps,
                    feedback_count: progress.feedback_count,
                }));
            }
            SessionEvent::Resumed(progress) => {
                self.global_step = progress.global_steps;
                self.feedback_count = progress.feedback_count;
            }
            SessionEvent::EpisodeEnd { summary, .. } => {
                self.send(&DaemonMessage::EpisodeEnd(summary.clone()));
            }
            SessionEvent::Evaluation(evaluation) => {
                self.send(&DaemonMessage::Evaluation(evaluation.clone()));
            }
            SessionEvent::Finished { summary, .. } => {
                self.send(&DaemonMessage::Finished(self.finished(summary)));
            }
            // Part of the log, not of what the client is shown.
            SessionEvent::Tick
            | SessionEvent::Camera(_)
            | SessionEvent::Feedback(_)
            | SessionEvent::Transition(_)
            | SessionEvent::Trained(_)
            | SessionEvent::Client(_)
            | SessionEvent::Checkpoint { .. } => return Ok(Requests::default()),
        }
        self.check_signal();
        Ok(self.take())
    }

    fn wants_scene(&self, phase: Phase) -> bool {
        self.scenes && (phase == Phase::Train || self.watched.contains(&phase))
    }
}
