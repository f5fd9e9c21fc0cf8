//! The daemon's Unix socket: created with mode 0600 (only its owner may connect), one
//! teacher at a time (later clients get a `busy` error and are closed), removed on exit.

use std::io::{self, Write};
use std::os::unix::fs::PermissionsExt;
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use crate::protocol::{DaemonMessage, ErrorCode, ErrorReply};

/// How often a wait for the first teacher looks at the stop flag.
const POLL: Duration = Duration::from_millis(20);

/// A bound socket; dropping it removes the socket file.
pub struct Socket {
    listener: UnixListener,
    path: PathBuf,
}

impl Socket {
    /// Binds `path` with mode 0600. An existing file is not replaced (another daemon, or a
    /// stale socket to remove by hand).
    pub fn bind(path: &Path) -> io::Result<Socket> {
        if path.exists() {
            // The caller names the path.
            return Err(io::Error::new(
                io::ErrorKind::AlreadyExists,
                "a file is there: another daemon serves it, or it is stale (remove it)",
            ));
        }
        // The umask makes the socket 0600 from its creation, with no window for others. It
        // is bound under a temporary name and renamed once listening: a client that sees
        // the path can connect (between bind and listen a connect is refused).
        static BOUND: AtomicU64 = AtomicU64::new(0);
        let n = BOUND.fetch_add(1, Ordering::Relaxed);
        let bound_at = path.with_file_name(format!(".iil-{}-{n}.sock", std::process::id()));
        // SAFETY: umask only swaps the process's file-mode mask.
        let old = unsafe { libc::umask(0o177) };
        let bound = UnixListener::bind(&bound_at);
        // SAFETY: as above, restoring the previous mask.
        unsafe { libc::umask(old) };
        let listener = bound?;
        if let Err(e) = std::fs::rename(&bound_at, path) {
            let _ = std::fs::remove_file(&bound_at);
            return Err(e);
        }
        let socket = Socket {
            listener,
            path: path.to_path_buf(),
        };
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o600))?;
        Ok(socket)
    }

    /// Waits for the first teacher (`None` if `stop` is set first); every later client gets
    /// a `busy` error and is closed, on a thread, for as long as the process runs.
    pub fn accept_one(&self, stop: &AtomicBool) -> io::Result<Option<UnixStream>> {
        self.listener.set_nonblocking(true)?;
        let stream = loop {
            match self.listener.accept() {
                Ok((stream, _)) => break stream,
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    if stop.load(Ordering::Relaxed) {
                        return Ok(None);
                    }
                    std::thread::sleep(POLL);
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        };
        stream.set_nonblocking(false)?;
        let refuser = self.listener.try_clone()?;
        refuser.set_nonblocking(false)?;
        std::thread::spawn(move || refuse_all(refuser));
        Ok(Some(stream))
    }

    /// The socket's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Shuts a teacher's connection down when dropped: the connection's reader thread may still
/// hold it, and the client must see the end of the session.
pub struct Hangup(pub UnixStream);

impl Drop for Hangup {
    fn drop(&mut self) {
        let _ = self.0.shutdown(std::net::Shutdown::Both);
    }
}

impl Drop for Socket {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

fn refuse_all(listener: UnixListener) {
    let busy = DaemonMessage::Error(ErrorReply::new(
        ErrorCode::Busy,
        "another teacher is connected; one teacher at a time",
    ));
    let mut line = serde_json::to_vec(&busy).unwrap_or_default();
    line.push(b'\n');
    loop {
        match listener.accept() {
            Ok((mut stream, _)) => {
                let _ = stream.write_all(&line);
                let _ = stream.shutdown(std::net::Shutdown::Both);
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(_) => return,
        }
    }
}
