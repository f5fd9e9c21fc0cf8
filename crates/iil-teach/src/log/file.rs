//! Creating a run's log file: a log never replaces a file, so no run loses what an earlier
//! one wrote.

use std::fs::{File, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};

use crate::contract::LogError;

/// How many `<stem>-N` names are tried before giving up (a directory full of them is a
/// mistake, not a sweep).
const MAX_SUFFIX: u32 = 9_999;

/// A log file just created, empty.
#[derive(Debug)]
pub struct NewLog {
    /// The file.
    pub file: File,
    /// Where it is: the path asked for, or the first free `<stem>-N.<ext>` beside it.
    pub path: PathBuf,
    /// The path asked for, when a file was there already and the log went to `path`.
    pub taken: Option<PathBuf>,
}

impl NewLog {
    /// Creates a log file at `path` (its directory too). A file at `path` is not replaced:
    /// the log goes to the first free `<stem>-1.<ext>`, `<stem>-2.<ext>`, … beside it. Each
    /// name is claimed with `create_new`, so runs starting at once never share a file.
    pub fn create(path: &Path) -> Result<NewLog, LogError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| LogError::io(dir, e))?;
        }
        for suffix in 0..=MAX_SUFFIX {
            let candidate = suffixed(path, suffix);
            match OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&candidate)
            {
                Ok(file) => {
                    return Ok(NewLog {
                        file,
                        taken: (suffix > 0).then(|| path.to_path_buf()),
                        path: candidate,
                    });
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(LogError::io(&candidate, e)),
            }
        }
        let taken = io::Error::new(
            io::ErrorKind::AlreadyExists,
            format!("it and {} numbered names beside it exist", MAX_SUFFIX),
        );
        Err(LogError::io(path, taken))
    }

    /// What to tell the user when the log did not go where asked (`None` when it did).
    pub fn note(&self) -> Option<String> {
        self.taken.as_ref().map(|taken| {
            format!(
                "{} exists (an earlier run's log, kept); this run logs to {}",
                taken.display(),
                self.path.display()
            )
        })
    }

    /// Starts a writer on the file with `start`. If that fails, the file (at most a header)
    /// is removed, so a run that never started takes no name from the next one.
    pub fn start<T, E>(self, start: impl FnOnce(File, &Path) -> Result<T, E>) -> Result<T, E> {
        let NewLog { file, path, .. } = self;
        start(file, &path).inspect_err(|_| {
            let _ = std::fs::remove_file(&path);
        })
    }
}

/// `path` itself for 0, else `<stem>-<suffix>.<ext>` beside it.
fn suffixed(path: &Path, suffix: u32) -> PathBuf {
    if suffix == 0 {
        return path.to_path_buf();
    }
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    let name = match path.extension() {
        Some(ext) => format!("{stem}-{suffix}.{}", ext.to_string_lossy()),
        None => format!("{stem}-{suffix}"),
    };
    path.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir()
            .join(format!("iil-log-file-{}", std::process::id()))
            .join(name);
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn an_existing_log_is_kept_and_the_new_one_gets_the_next_free_name() {
        let dir = dir("free");
        let path = dir.join("run.mcap");
        let mut first = NewLog::create(&path).unwrap();
        assert_eq!((first.path.as_path(), first.note()), (path.as_path(), None));
        first.file.write_all(b"first").unwrap();
        std::fs::write(dir.join("run-1.mcap"), b"second").unwrap();
        let third = NewLog::create(&path).unwrap();
        assert_eq!(third.path, dir.join("run-2.mcap"));
        assert_eq!(third.taken.as_deref(), Some(path.as_path()));
        let note = third.note().unwrap();
        assert!(
            note.contains("run.mcap exists") && note.ends_with("run-2.mcap"),
            "{note}"
        );
        assert_eq!(std::fs::read(&path).unwrap(), b"first");
        assert_eq!(std::fs::read(dir.join("run-1.mcap")).unwrap(), b"second");
    }

    #[test]
    fn a_run_that_fails_to_start_frees_its_name() {
        let path = dir("unstarted").join("run.mcap");
        let failed: Result<(), &str> = NewLog::create(&path).unwrap().start(|_, _| Err("no"));
        assert_eq!(failed, Err("no"));
        assert!(!path.exists());
        let started = NewLog::create(&path)
            .unwrap()
            .start(|_, p| Ok::<_, ()>(p.to_owned()));
        assert_eq!(started, Ok(path));
    }
}
