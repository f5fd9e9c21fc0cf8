//! Replaying a logged run, for videos of its episodes (`iil-teach render`, Python's
//! `iil.log.frames`; `docs/teaching.md`, "Videos of logged episodes").
//!
//! The env is rebuilt from the log's `iil.config` record (id, options, the test phase's
//! options, seed), reset and stepped with the logged executed actions in log order, exactly as
//! the session did: the run's seed at the first reset, the env's PRNG stream going on across
//! every episode of every phase, the test phase's env rebuilt and reseeded when it has options
//! of its own. Every episode before the chosen one is replayed too (the stream runs through
//! them); replay stops at the chosen episode's end. At every step the replay checks, bit for
//! bit as the log stores them, the observation (`/iil/transition`'s `obs`, or the
//! `/iil/camera` image of an image observation), the privileged state, the reward and the
//! episode's end against the log: a log that the env does not reproduce exactly — a mismatch,
//! a resumed session (`serve --resume` reseeds the env at its checkpoint), a missing config, a
//! gap — is refused ([`ReplayError::NotReplayable`], naming the first step that differs).
//!
//! Each frame of the chosen episode is the env's scene with overlays: the
//! proposed and executed actions and the teacher's correction as arrows, the phase, episode,
//! step and actions as text. An episode of T steps has T + 1 frames (the state before each
//! step, then the last state).
//!
//! ```no_run
//! use std::path::Path;
//! use iil_teach::records::Phase;
//! use iil_teach::replay::{Choice, Replay};
//!
//! let replay = Replay::open(Path::new("runs/cartpole.mcap"), Choice::Last(Phase::Train), None)?;
//! let mut frames = Vec::new();
//! replay.run(|frame| {
//!     frames.push(frame);
//!     Ok::<_, iil_teach::replay::ReplayError>(())
//! }, |_steps| {})?;
//! assert_eq!(frames.len() as u64, replay.episode().length + 1);
//! # Ok::<(), iil_teach::replay::ReplayError>(())
//! ```

mod index;
mod overlay;
mod replayer;
mod text;

use std::fs::File;
use std::io::BufReader;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use iil_envs::Image;

pub use index::{Choice, EpisodeRef};
pub use overlay::{CORRECTION, EXECUTED, PROPOSED};

use crate::contract::{LogError, StepIndex};
use crate::log::{Item, LoggedRun, Topic, scan_while};

/// Why a log gives no frames.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The file could not be read as a log.
    #[error("{}: {source}", path.display())]
    Read {
        /// The log.
        path: PathBuf,
        /// What went wrong.
        source: LogError,
    },
    /// The log has no episode of the kind asked for.
    #[error("{0}")]
    NoEpisode(String),
    /// The env draws no scene, so there is nothing to show.
    #[error("{0} draws no pictures")]
    NoScene(String),
    /// The log cannot be replayed exactly: the env does not reproduce it.
    #[error("the log cannot be replayed exactly: {}{reason}", at.map_or(String::new(), |a| format!("{}: ", step_name(a))))]
    NotReplayable {
        /// The step where the replay and the log first part (`None`: before any step).
        at: Option<StepIndex>,
        /// How.
        reason: String,
    },
}

impl ReplayError {
    fn not_replayable(at: Option<StepIndex>, reason: impl Into<String>) -> Self {
        ReplayError::NotReplayable {
            at,
            reason: reason.into(),
        }
    }
}

/// `train episode 3, step 17`.
fn step_name(at: StepIndex) -> String {
    format!(
        "{} episode {}, step {}",
        at.phase.name(),
        at.episode,
        at.step
    )
}

/// One episode of a log, ready to be replayed.
#[derive(Debug)]
pub struct Replay {
    path: PathBuf,
    run: LoggedRun,
    episode: EpisodeRef,
    size: (usize, usize),
    control_dt: f64,
}

impl Replay {
    /// Reads the log at `path` (its config and episode summaries: a first pass over the file,
    /// up to the episode's summary) and picks the episode `choice` names; frames are `size` (width, height) pixels, by
    /// default the env's frame size (`Env::frame_size`).
    pub fn open(
        path: &Path,
        choice: Choice,
        size: Option<(usize, usize)>,
    ) -> Result<Replay, ReplayError> {
        let index = index::read(path, choice)?;
        let config = index.config.as_deref().ok_or_else(|| {
            ReplayError::not_replayable(
                None,
                "the log has no iil.config record (the run's configuration), so its env cannot be rebuilt",
            )
        })?;
        let run = LoggedRun::parse(config).map_err(|e| ReplayError::not_replayable(None, e))?;
        let env = replayer::make(&run, &run.env_options)?;
        let episode = index.pick(choice)?;
        Ok(Replay {
            path: path.to_path_buf(),
            size: size.unwrap_or_else(|| env.frame_size()),
            control_dt: env.spec().control_dt,
            run,
            episode,
        })
    }

    /// The env id of the run.
    pub fn env_id(&self) -> &str {
        &self.run.env
    }

    /// The episode the frames show.
    pub fn episode(&self) -> EpisodeRef {
        self.episode
    }

    /// The frames' width and height in pixels.
    pub fn frame_size(&self) -> (usize, usize) {
        self.size
    }

    /// The env's control rate, steps per second, on the log's time axis (a step is the
    /// control period in whole nanoseconds, as the session counts it): a video's natural
    /// frame rate.
    pub fn control_rate(&self) -> f64 {
        1e9 / (self.control_dt * 1e9).round()
    }

    /// The log times (ns) of the chosen episode's steps, from its transitions on
    /// `/iil/transition`, in order.
    pub fn step_log_times(&self) -> Result<Vec<u64>, ReplayError> {
        let read = |source| ReplayError::Read {
            path: self.path.clone(),
            source,
        };
        let file = File::open(&self.path).map_err(|e| read(LogError::Read(e)))?;
        let first = self.episode.steps_before;
        let (mut seen, mut times) = (0u64, Vec::with_capacity(self.episode.length as usize));
        // Stops once the episode's last step is read (`Break`), or at the file's end.
        let _ = scan_while(BufReader::new(file), |item| {
            if let Item::Message(m) = item
                && m.channel.topic == Topic::Transition.name()
            {
                if seen >= first {
                    times.push(m.log_time);
                }
                seen += 1;
            }
            Ok(match seen >= self.steps() {
                true => ControlFlow::Break(()),
                false => ControlFlow::Continue(()),
            })
        })
        .map_err(read)?;
        Ok(times)
    }

    /// The steps the replay takes: those of every episode before the chosen one, and its own.
    pub fn steps(&self) -> u64 {
        self.episode.steps_before + self.episode.length
    }

    /// Replays the log up to the end of the chosen episode, giving `frame` each of its frames
    /// in order (its length + 1) and `progress` the steps replayed so far after each step. An
    /// error of `frame` ends the replay and is returned.
    pub fn run<E: From<ReplayError>>(
        &self,
        mut frame: impl FnMut(Image) -> Result<(), E>,
        mut progress: impl FnMut(u64),
    ) -> Result<(), E> {
        let read = |source| ReplayError::Read {
            path: self.path.clone(),
            source,
        };
        let file = File::open(&self.path).map_err(|e| read(LogError::Read(e)))?;
        let mut replayer = replayer::Replayer::new(&self.run, self.episode, self.size)?;
        let flow = scan_while(BufReader::new(file), |item| {
            let Item::Message(m) = item else {
                return Ok(ControlFlow::Continue(()));
            };
            let replayed = replayer.message(&m.channel.topic, &m.data, &mut frame, &mut progress);
            Ok(match replayed {
                Err(e) => ControlFlow::Break(Some(e)),
                Ok(()) if replayer.done() => ControlFlow::Break(None),
                Ok(()) => ControlFlow::Continue(()),
            })
        })
        .map_err(read)?;
        match flow {
            ControlFlow::Break(Some(e)) => Err(e),
            _ => Ok(replayer.finished()?),
        }
    }
}

/// The frames of the episode `choice` names in the log at `path`, `size` pixels (default the
/// env's frame size): [`Replay::open`] and [`Replay::run`] collecting them.
pub fn frames(
    path: &Path,
    choice: Choice,
    size: Option<(usize, usize)>,
) -> Result<Vec<Image>, ReplayError> {
    let replay = Replay::open(path, choice, size)?;
    let mut frames = Vec::with_capacity(replay.episode.length as usize + 1);
    replay.run(
        |f| {
            frames.push(f);
            Ok::<_, ReplayError>(())
        },
        |_| {},
    )?;
    Ok(frames)
}
