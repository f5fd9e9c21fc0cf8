//! What happens in a session, told to its observers in the order it happens, and what an
//! observer may ask of the session in return.

use iil_core::Action;
use iil_envs::Image;
use iil_envs::scene::Scene;

use super::RunError;
use crate::records::{
    ClientInfo, EpisodeSummary, EvaluationSummary, FeedbackEvent, FeedbackSignal, FeedbackSource,
    Phase, Progress, RunSummary, TickStats, TrainingRecord, Transition,
};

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

/// An image observation and its place among the session's images (0, 1, ...: the log's
/// `/iil/camera` sequence).
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    /// The image's index among the session's image observations.
    pub sequence: u32,
    /// The image.
    pub image: &'a Image,
}

/// Something that happened in the session, in the order it happened.
#[derive(Clone, Copy, Debug)]
pub enum SessionEvent<'a> {
    /// The realtime clock ticked (lockstep: never): the session's time moved on.
    Tick,
    /// An image observation arrived (after a reset or a step).
    Camera(Frame<'a>),
    /// A step is about to be executed: what a person at the screen sees. Comes before the
    /// step's [`Teacher::feedback`](super::Teacher::feedback) (taught steps only).
    Step {
        /// Which step.
        at: StepIndex,
        /// The observation vector (empty for an image observation).
        obs: &'a [f32],
        /// The image observation, as its [`SessionEvent::Camera`] told it.
        image: Option<Frame<'a>>,
        /// The env's privileged state.
        state: &'a [f32],
        /// The agent's proposed action.
        proposed: &'a Action,
        /// What a person sees of the env now, when an observer draws it
        /// ([`Observer::wants_scene`]).
        scene: Option<&'a Scene>,
    },
    /// A feedback event: one the teacher gave the loop, or one received raw by a teacher
    /// outside the process ([`Requests::received`]).
    Feedback(&'a FeedbackEvent),
    /// The step's record: observation, proposal, feedback, label, execution.
    Transition(&'a Transition),
    /// The step was executed and recorded; the session's clock and step count have moved on.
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
    /// the tick's [`Teacher::feedback_after_end`](super::Teacher::feedback_after_end).
    Late {
        /// The tick as a step past the episode's end (its last step + `tick`).
        at: StepIndex,
        /// Which late tick, from 1.
        tick: u64,
        /// The late ticks after each training episode.
        ticks: u64,
    },
    /// An episode finished.
    EpisodeEnd {
        /// Its summary.
        summary: &'a EpisodeSummary,
        /// The realtime clock's jitter over the episode (lockstep: none).
        clock: Option<&'a TickStats>,
    },
    /// The evaluation after a training episode finished.
    Evaluation(&'a EvaluationSummary),
    /// A training episode and its evaluation are done.
    Trained(&'a TrainingRecord),
    /// A teacher's client introduced itself.
    Client(&'a ClientInfo),
    /// A checkpoint to keep: the agent's state and the session's counters. Observers that
    /// store it have it on disk, as far as their output goes, when they return.
    Checkpoint {
        /// The session's counters.
        progress: &'a Progress,
        /// The agent's state (`Agent::save`).
        agent_state: &'a [u8],
    },
    /// The checkpoint a teacher asked for is kept (after [`SessionEvent::Checkpoint`]).
    Checkpointed(&'a Progress),
    /// The session continues from a checkpoint (`serve --resume`): its counters go on.
    Resumed(&'a Progress),
    /// An observer asked to [`hold`](Requests::hold): the session waits and tells again.
    Held,
    /// The session is over: the agent's final state (`Agent::save`) and the run's summary.
    Finished {
        /// The agent's state.
        agent_state: &'a [u8],
        /// What the run reports.
        summary: &'a RunSummary,
    },
}

/// What an observer asks of the session after an event (the default: nothing).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Requests {
    /// Keep a checkpoint now.
    pub checkpoint: bool,
    /// End the current episode after its current step.
    pub end_episode: bool,
    /// Finish the current step, then stop the run (summary, final attachment, closed log).
    pub stop: bool,
    /// Do not go on yet (paused): the session tells [`SessionEvent::Held`] and asks again.
    pub hold: bool,
    /// The client that introduced itself (`hello`).
    pub client: Option<ClientInfo>,
    /// With the realtime clock: the phases besides training whose steps are paced at the
    /// clock (watched), replacing the ones before; the others run as fast as the machine goes.
    pub watch: Option<Vec<Phase>>,
    /// Raw feedback events received, with their arrival (ns since the session started) and
    /// sender.
    pub received: Vec<(u64, FeedbackSource, FeedbackSignal)>,
}

impl Requests {
    /// Both observers' requests: each flag asked by either, the client introduced first, the
    /// events received in order, the later watch.
    pub fn merge(mut self, other: Requests) -> Requests {
        self.checkpoint |= other.checkpoint;
        self.end_episode |= other.end_episode;
        self.stop |= other.stop;
        self.hold |= other.hold;
        self.client = self.client.or(other.client);
        self.watch = other.watch.or(self.watch);
        self.received.extend(other.received);
        self
    }
}

/// Who watches a session: its log, the relay to a teacher outside the process, a progress
/// display. Told every [`SessionEvent`] at the session's log time `now_ns`.
pub trait Observer: Send {
    /// `event` happened at log time `now_ns`; returns what the observer asks of the session
    /// (default: nothing).
    fn notify(&mut self, now_ns: u64, event: &SessionEvent<'_>) -> Result<Requests, RunError> {
        let _ = (now_ns, event);
        Ok(Requests::default())
    }

    /// Whether the observer draws the env in `phase`: the session then gives each
    /// [`SessionEvent::Step`] of the phase its scene (default: no; a scene costs a little).
    fn wants_scene(&self, phase: Phase) -> bool {
        let _ = phase;
        false
    }
}

/// The observer that keeps a session's record (the MCAP log): closed when the session
/// finishes, giving its output.
pub trait Record: Observer {
    /// What closing gives (the log's bytes or file).
    type Output;

    /// Closes the record after [`SessionEvent::Finished`].
    fn close(self) -> Result<Self::Output, RunError>;
}
