//! What can stop the terminal client.

use std::{io, path::PathBuf, time::Duration};

use crate::protocol::ErrorReply;

/// Why `iil-teach tui` could not run or stopped early.
#[derive(Debug, thiserror::Error)]
pub enum TuiError {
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
    /// Reading or writing the terminal or the socket failed.
    #[error("I/O error: {0}")]
    Io(#[from] io::Error),
}
