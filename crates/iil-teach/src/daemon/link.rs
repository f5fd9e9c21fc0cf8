//! One teacher connection: its lines arrive on a reader thread, stamped with their arrival
//! time, so the loop can wait for them with a timeout (lockstep), drain them without
//! blocking (realtime) and notice a signal meanwhile. Daemon messages go out one per line.

use std::io::{self, BufReader, Read, Write};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, TryRecvError};
use std::time::{Duration, Instant};

use crate::protocol::{DaemonMessage, ErrorReply, LineReader};

/// What the reader thread delivers.
#[derive(Debug)]
pub enum Incoming {
    /// One input line (its text, or the error reply for it: too long, not UTF-8).
    Line {
        /// When it arrived.
        arrived: Instant,
        /// Its 1-based number.
        number: u64,
        /// Its text.
        text: Result<String, ErrorReply>,
    },
    /// The teacher closed the connection (or reading it failed: the message says why).
    Closed(Option<String>),
}

/// A teacher connection.
pub struct Link {
    incoming: Receiver<Incoming>,
    out: Box<dyn Write + Send>,
    buf: Vec<u8>,
}

impl Link {
    /// Reads NDJSON lines from `input` on a thread; writes to `out`.
    pub fn spawn(input: impl Read + Send + 'static, out: impl Write + Send + 'static) -> Link {
        let (tx, incoming) = mpsc::channel();
        std::thread::spawn(move || {
            let mut lines = LineReader::new(BufReader::new(input));
            loop {
                let item = match lines.next_line() {
                    Ok(Some((number, text))) => Incoming::Line {
                        arrived: Instant::now(),
                        number,
                        text: text.map(str::to_string),
                    },
                    Ok(None) => Incoming::Closed(None),
                    Err(e) => Incoming::Closed(Some(e.to_string())),
                };
                let last = matches!(item, Incoming::Closed(_));
                if tx.send(item).is_err() || last {
                    break;
                }
            }
        });
        Link {
            incoming,
            out: Box::new(out),
            buf: Vec::with_capacity(512),
        }
    }

    /// Sends one message (a line) and flushes it.
    pub fn send(&mut self, message: &DaemonMessage) -> io::Result<()> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, message).map_err(io::Error::other)?;
        self.buf.push(b'\n');
        self.out.write_all(&self.buf)?;
        self.out.flush()
    }

    /// The next item, waiting at most `timeout` (`None`: nothing arrived).
    pub fn recv_timeout(&self, timeout: Duration) -> Option<Incoming> {
        match self.incoming.recv_timeout(timeout) {
            Ok(item) => Some(item),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => Some(Incoming::Closed(None)),
        }
    }

    /// The next item if one is waiting.
    pub fn try_recv(&self) -> Option<Incoming> {
        match self.incoming.try_recv() {
            Ok(item) => Some(item),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Incoming::Closed(None)),
        }
    }
}
