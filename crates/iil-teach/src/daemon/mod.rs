//! The teaching daemon (`iil-teach serve`, `docs/daemon.md`): a teaching [`Session`] whose teacher
//! is outside the process, speaking the NDJSON protocol ([`crate::protocol`],
//! `docs/protocol.md`) over stdin/stdout or a Unix socket.
//!
//! The loop is the one [`Session`] loop; the client is its [`Teacher`]: a [`RemoteTeacher`]
//! over a [`Link`]. [`teach`] is the other end for the scripted teachers
//! (`iil-teach teacher --connect`): with one seed and the lockstep clock, a run taught through
//! the daemon logs what the in-process run logs.
//!
//! [`Teacher`]: crate::contract::Teacher

mod client;
mod link;
mod remote;
mod resume;
mod socket;
pub mod wire;

use std::io::BufWriter;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

pub use client::{Taught, teach};
pub use link::{Incoming, Link};
pub use remote::{RemoteSetup, RemoteTeacher};
pub use resume::{Checkpoint, read_checkpoint, resumed_path};
pub use socket::Socket;

use crate::contract::{Record, RunError};
use crate::protocol::{Clock, DaemonMessage};
use crate::records::Phase;
use crate::run_config::ResolvedRun;
use crate::session::{RunSummary, Session};

/// How long the daemon waits after `ready` for the client's first line before the session's
/// first step (a `hello` takes effect from that step).
pub const GREETING: Duration = Duration::from_millis(500);

/// Where the teacher is.
#[derive(Clone, Debug, PartialEq)]
pub enum Transport {
    /// stdin / stdout of the daemon.
    Stdio,
    /// A Unix socket at this path (mode 0600, removed on exit).
    Socket(PathBuf),
}

/// How to serve.
#[derive(Clone, Debug, PartialEq)]
pub struct ServeOptions {
    /// Where the teacher is.
    pub transport: Transport,
    /// The session's clock.
    pub clock: Clock,
    /// Continue from the last checkpoint of this log.
    pub resume: Option<PathBuf>,
    /// With the realtime clock: the phases besides training paced at it from the start.
    pub watch: Vec<Phase>,
}

/// Everything serving can fail with.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// The session failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A file or the socket could not be used.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// What the system said.
        source: std::io::Error,
    },
    /// A log cannot be resumed from.
    #[error("resuming from {path}: {reason}")]
    Resume {
        /// The log.
        path: PathBuf,
        /// Why not.
        reason: String,
    },
    /// The daemon's messages were not what a teacher expects.
    #[error("the daemon: {0}")]
    Protocol(String),
    /// The run was stopped before a teacher connected: no log was written.
    #[error("stopped before a teacher connected")]
    NoTeacher,
}

impl DaemonError {
    fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> DaemonError {
        let what = what.into();
        move |source| DaemonError::Io { what, source }
    }
}

/// Serves `run`: waits for the teacher, sends `ready`, runs the protocol of the run (from its
/// checkpoint with `resume`) and closes the log. `stop` (set by SIGINT / SIGTERM) ends it
/// like `shutdown`: the current step finishes, the log is closed cleanly. Reports on stderr
/// (stdout may be the protocol): the socket once it is bound, and where the log went when
/// its file was taken.
pub fn serve(
    mut run: ResolvedRun,
    options: &ServeOptions,
    stop: Arc<AtomicBool>,
) -> Result<RunSummary, DaemonError> {
    let checkpoint = match &options.resume {
        Some(path) => {
            let checkpoint = read_checkpoint(path)?;
            checkpoint.check_config(path, &run)?;
            run.log_path = resumed_path(&run, &checkpoint.progress);
            Some(checkpoint)
        }
        None => None,
    };
    let (link, _socket, _hangup) = match &options.transport {
        Transport::Stdio => (Link::spawn(std::io::stdin(), std::io::stdout()), None, None),
        Transport::Socket(path) => {
            let socket = Socket::bind(path)
                .map_err(DaemonError::io(format!("binding {}", path.display())))?;
            eprintln!("iil-teach serve: {} on {}", run.name, path.display());
            let stream = socket
                .accept_one(&stop)
                .map_err(DaemonError::io("accepting a teacher"))?
                .ok_or(DaemonError::NoTeacher)?;
            let input = stream
                .try_clone()
                .map_err(DaemonError::io("cloning the connection"))?;
            let hangup = stream
                .try_clone()
                .map_err(DaemonError::io("cloning the connection"))?;
            (
                Link::spawn(input, stream),
                Some(socket),
                Some(socket::Hangup(hangup)),
            )
        }
    };
    let log = run.create_log().map_err(RunError::from)?;
    if let Some(note) = log.note() {
        eprintln!("iil-teach serve: {note}");
    }
    let clock = options.clock;
    let mut session = log.start(|file, path| {
        Session::with_teacher(run, BufWriter::new(file), path, |run, env| {
            let setup = RemoteSetup {
                run: run.name.clone(),
                kind: run.teacher_kind,
                clock,
                feedback: wire::feedback_space(run, env),
                action_space: env.spec().action_space.clone(),
                fine: run.teacher.fine,
                control_dt: Duration::from_secs_f64(env.spec().control_dt),
            };
            let mut link = link;
            // A client that is already gone shows as a closed connection at the first wait.
            let _ = link.send(&DaemonMessage::Ready(wire::ready(run, env, clock)));
            let mut teacher = RemoteTeacher::new(link, setup, stop);
            teacher.greet(GREETING);
            Ok(Box::new(teacher))
        })
    })?;
    if let Clock::Realtime { hz } = clock {
        session.realtime(hz);
        session.watch(&options.watch);
    }
    if let Some(c) = &checkpoint {
        session.resume(&c.progress, &c.agent_state)?;
    }
    drive(&mut session)?;
    let (summary, _) = session.finish()?;
    Ok(summary)
}

/// The protocol of the run from wherever the session is, until it ends or is stopped.
fn drive<R: Record>(session: &mut Session<R>) -> Result<(), RunError> {
    let (episodes, tests) = {
        let run = session.run_config();
        (run.episodes as u64, run.test_episodes as u64)
    };
    session.pretrain()?;
    while session.train_episodes_started() < episodes && !session.stopping() {
        session.train_episode()?;
    }
    while session.test_episodes_started() < tests && !session.stopping() {
        session.test_episode()?;
    }
    Ok(())
}
