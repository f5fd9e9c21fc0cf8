//! `serve --resume`: the last checkpoint of a log (the agent's state and the session's
//! counters) and the config it was taken under.

use std::path::{Path, PathBuf};

use serde_json::Value;

use super::DaemonError;
use crate::log::{CHECKPOINT_ATTACHMENT, PROGRESS_ATTACHMENT};
use crate::log::{CONFIG_METADATA, Item, scan};
use crate::records::Progress;
use crate::run_config::ResolvedRun;

/// The last checkpoint of a log.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    /// The resolved config the log was written under (`iil.config`).
    pub config: Value,
    /// The session's counters.
    pub progress: Progress,
    /// The agent's state (`Agent::save`).
    pub agent_state: Vec<u8>,
}

/// Reads the config and the last checkpoint of the log at `path` (a finished log or one
/// whose writer died: everything up to its last complete chunk counts).
pub fn read_checkpoint(path: &Path) -> Result<Checkpoint, DaemonError> {
    let refuse = |reason: String| DaemonError::Resume {
        path: path.to_path_buf(),
        reason,
    };
    let file = std::fs::File::open(path).map_err(|e| refuse(e.to_string()))?;
    let (mut config, mut progress, mut state) = (None, None, None);
    scan(std::io::BufReader::new(file), |item| {
        match item {
            Item::Metadata(m) if m.name == CONFIG_METADATA => {
                config = m.metadata.get("config").cloned();
            }
            Item::Attachment(a) if a.name == CHECKPOINT_ATTACHMENT => {
                state = Some(a.data.into_owned());
            }
            Item::Attachment(a) if a.name == PROGRESS_ATTACHMENT => {
                progress = Some(a.data.into_owned());
            }
            _ => {}
        }
        Ok(())
    })
    .map_err(|e| refuse(e.to_string()))?;
    let config = config.ok_or_else(|| refuse(format!("no {CONFIG_METADATA} metadata")))?;
    let config: Value =
        serde_json::from_str(&config).map_err(|e| refuse(format!("{CONFIG_METADATA}: {e}")))?;
    let (Some(progress), Some(agent_state)) = (progress, state) else {
        return Err(refuse(
            "no checkpoint in the log (send `checkpoint` to the daemon to take one)".into(),
        ));
    };
    let progress = serde_json::from_slice(&progress)
        .map_err(|e| refuse(format!("{PROGRESS_ATTACHMENT}: {e}")))?;
    Ok(Checkpoint {
        config,
        progress,
        agent_state,
    })
}

impl Checkpoint {
    /// The run to resume must be the checkpoint's (apart from where its log goes): the first
    /// differing key is named.
    pub fn check_config(&self, path: &Path, run: &ResolvedRun) -> Result<(), DaemonError> {
        let ours = serde_json::to_value(run).map_err(|e| DaemonError::Resume {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let (Value::Object(theirs), Value::Object(ours)) = (&self.config, &ours) else {
            return Err(DaemonError::Resume {
                path: path.to_path_buf(),
                reason: "iil.config is not an object".into(),
            });
        };
        let keys = theirs
            .keys()
            .chain(ours.keys())
            .filter(|k| *k != "log_path");
        for key in keys {
            if theirs.get(key) != ours.get(key) {
                return Err(DaemonError::Resume {
                    path: path.to_path_buf(),
                    reason: format!(
                        "config key `{key}` is {} in the log but {} now; resume with the run's own config",
                        theirs.get(key).unwrap_or(&Value::Null),
                        ours.get(key).unwrap_or(&Value::Null)
                    ),
                });
            }
        }
        Ok(())
    }
}

/// Where a resumed session logs: next to the run's log, `<name>-resumed-<global step>.mcap`.
pub fn resumed_path(run: &ResolvedRun, progress: &Progress) -> PathBuf {
    run.log_path.with_file_name(format!(
        "{}-resumed-{}.mcap",
        run.name, progress.global_steps
    ))
}
