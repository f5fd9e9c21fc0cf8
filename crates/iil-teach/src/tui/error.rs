//! What can stop the terminal client.

use std::io;

use crate::connection::ConnectError;

/// Why `iil-teach tui` could not run or stopped early.
#[derive(Debug, thiserror::Error)]
pub enum TuiError {
    /// The daemon could not be reached, or sent no `ready`.
    #[error(transparent)]
    Connect(#[from] ConnectError),
    /// Reading or writing the terminal or the socket failed.
    #[error("I/O error: {0}")]
    Io(#[from] io::Error),
}
