//! A client's socket to the daemon (`iil-teach tui`, `iil-teach web`): a reader thread
//! turning its lines into [`DaemonMessage`]s, and the writer of [`TeacherMessage`]s.

use std::{
    io::{self, BufReader, BufWriter, Write},
    os::unix::net::UnixStream,
    path::{Path, PathBuf},
    sync::mpsc::{self, Receiver, RecvTimeoutError},
    thread,
    time::Duration,
};

use crate::protocol::{DaemonMessage, ErrorReply, LineReader, Ready, TeacherMessage};

/// Why a client could not start teaching through the daemon.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    /// The socket could not be opened.
    #[error("cannot connect to the daemon's socket {}: {source}", path.display())]
    Connect {
        /// The socket's path.
        path: PathBuf,
        /// Why.
        #[source]
        source: io::Error,
    },
    /// The daemon answered with an error instead of `ready` (`busy`: a teacher is connected).
    #[error("the daemon refused the connection: {0}")]
    Refused(ErrorReply),
    /// The daemon's first message was something else than `ready`.
    #[error("the daemon's first message is not `ready`: {0}")]
    NotReady(String),
    /// No `ready` came in time.
    #[error("the daemon sent no `ready` within {0:?}")]
    NoReady(Duration),
    /// The daemon closed the connection before `ready`.
    #[error("the daemon closed the connection before sending `ready`")]
    Closed,
    /// Reading the socket failed.
    #[error("reading the daemon's socket: {0}")]
    Io(#[from] io::Error),
}

/// What came from the daemon.
#[derive(Debug)]
pub enum Incoming {
    /// A message (boxed: `ready` is large beside the other variants).
    Message(Box<DaemonMessage>),
    /// A line that is no message of the protocol (shown to the person, then ignored).
    Unreadable(String),
    /// The daemon closed the connection.
    Closed,
    /// Reading failed.
    Failed(io::Error),
}

/// A connection to `iil-teach serve --socket PATH`.
pub struct Connection {
    writer: BufWriter<UnixStream>,
    incoming: Receiver<Incoming>,
}

impl Connection {
    /// Connects to the daemon's socket at `path`.
    pub fn connect(path: &Path) -> Result<Self, ConnectError> {
        let connect_error = |source| ConnectError::Connect {
            path: path.to_path_buf(),
            source,
        };
        let stream = UnixStream::connect(path).map_err(connect_error)?;
        let reading = stream.try_clone().map_err(connect_error)?;
        let (sender, incoming) = mpsc::channel();
        thread::spawn(move || {
            let mut lines = LineReader::new(BufReader::new(reading));
            loop {
                let item = match lines.next_line() {
                    Ok(Some((_, Ok(text)))) => match serde_json::from_str(text) {
                        Ok(message) => Incoming::Message(Box::new(message)),
                        Err(e) => Incoming::Unreadable(format!("unreadable daemon line: {e}")),
                    },
                    Ok(Some((_, Err(reply)))) => Incoming::Unreadable(reply.to_string()),
                    Ok(None) => Incoming::Closed,
                    Err(e) => Incoming::Failed(e),
                };
                let last = matches!(item, Incoming::Closed | Incoming::Failed(_));
                if sender.send(item).is_err() || last {
                    break;
                }
            }
        });
        Ok(Connection {
            writer: BufWriter::new(stream),
            incoming,
        })
    }

    /// Waits up to `timeout` for the daemon's `ready`, which must come first.
    pub fn ready(&self, timeout: Duration) -> Result<Ready, ConnectError> {
        match self.incoming.recv_timeout(timeout) {
            Ok(Incoming::Message(message)) => match *message {
                DaemonMessage::Ready(ready) => Ok(ready),
                DaemonMessage::Error(reply) => Err(ConnectError::Refused(reply)),
                other => Err(ConnectError::NotReady(format!("{other:?}"))),
            },
            Ok(Incoming::Unreadable(problem)) => Err(ConnectError::NotReady(problem)),
            Ok(Incoming::Failed(e)) => Err(ConnectError::Io(e)),
            Ok(Incoming::Closed) | Err(RecvTimeoutError::Disconnected) => Err(ConnectError::Closed),
            Err(RecvTimeoutError::Timeout) => Err(ConnectError::NoReady(timeout)),
        }
    }

    /// The next thing from the daemon, if one has arrived.
    pub fn try_next(&self) -> Option<Incoming> {
        self.incoming.try_recv().ok()
    }

    /// Sends one line as it is (a client passing on messages it does not read) and flushes.
    pub fn send_line(&mut self, line: &str) -> io::Result<()> {
        self.writer.write_all(line.as_bytes())?;
        self.writer.write_all(b"\n")?;
        self.writer.flush()
    }

    /// Sends `messages`, one line each, and flushes.
    pub fn send(&mut self, messages: &[TeacherMessage]) -> io::Result<()> {
        if messages.is_empty() {
            return Ok(());
        }
        for message in messages {
            serde_json::to_writer(&mut self.writer, message)?;
            self.writer.write_all(b"\n")?;
        }
        self.writer.flush()
    }
}
