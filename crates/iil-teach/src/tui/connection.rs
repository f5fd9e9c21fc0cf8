//! The socket to the daemon: a reader thread turning its lines into [`DaemonMessage`]s, and
//! the writer of [`TeacherMessage`]s.

use std::{
    io::{self, BufReader, BufWriter, Write},
    os::unix::net::UnixStream,
    path::Path,
    sync::mpsc::{self, Receiver, RecvTimeoutError},
    thread,
    time::Duration,
};

use super::TuiError;
use crate::protocol::{DaemonMessage, LineReader, Ready, TeacherMessage};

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
    pub fn connect(path: &Path) -> Result<Self, TuiError> {
        let connect_error = |source| TuiError::Connect {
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
    pub fn ready(&self, timeout: Duration) -> Result<Ready, TuiError> {
        match self.incoming.recv_timeout(timeout) {
            Ok(Incoming::Message(message)) => match *message {
                DaemonMessage::Ready(ready) => Ok(ready),
                DaemonMessage::Error(reply) => Err(TuiError::Refused(reply)),
                other => Err(TuiError::NotReady(format!("{other:?}"))),
            },
            Ok(Incoming::Unreadable(problem)) => Err(TuiError::NotReady(problem)),
            Ok(Incoming::Failed(e)) => Err(TuiError::Io(e)),
            Ok(Incoming::Closed) | Err(RecvTimeoutError::Disconnected) => Err(TuiError::Closed),
            Err(RecvTimeoutError::Timeout) => Err(TuiError::NoReady(timeout)),
        }
    }

    /// The next thing from the daemon, if one has arrived.
    pub fn try_next(&self) -> Option<Incoming> {
        self.incoming.try_recv().ok()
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
