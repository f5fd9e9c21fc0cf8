//! The first pass over a log: its config and the episodes it holds, to pick one.

use std::fs::File;
use std::io::BufReader;
use std::ops::ControlFlow;
use std::path::Path;

use serde::de::DeserializeOwned;

use super::ReplayError;
use crate::contract::LogError;
use crate::log::{CONFIG_METADATA, Item, Topic, scan_while};
use crate::records::{EpisodeSummary, EvaluationSummary, Phase};

/// Which episode of a log to show.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Choice {
    /// The last finished episode of the phase.
    Last(Phase),
    /// The episode of the phase with this index (the log's `episode`, from 0).
    Episode(Phase, u64),
    /// The training episode at which the run was solved: the first whose evaluation reached
    /// the env's threshold.
    Solved,
}

/// An episode of a log, and where it is among the log's steps.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct EpisodeRef {
    /// Its phase.
    pub phase: Phase,
    /// Its index within the phase.
    pub episode: u64,
    /// Its steps.
    pub length: u64,
    /// The steps of every episode before it in the log (all phases).
    pub steps_before: u64,
}

/// What the first pass keeps.
pub(super) struct Index {
    /// The `config` of the `iil.config` record.
    pub config: Option<String>,
    /// Every finished episode, in log order.
    episodes: Vec<EpisodeRef>,
    /// The training episode after which the first evaluation reached the threshold.
    solved: Option<u64>,
}

/// Reads the log at `path`'s config, episode summaries and evaluations, up to what `choice`
/// needs: an episode of a phase or the solving one is known once its summary (or the
/// evaluation that solved) is read, so the rest of the file is not (a report's strip of the
/// first test episode reads the training part of a long log, not its test phase).
pub(super) fn read(path: &Path, choice: Choice) -> Result<Index, ReplayError> {
    let failed = |source| ReplayError::Read {
        path: path.to_path_buf(),
        source,
    };
    let file = File::open(path).map_err(|e| failed(LogError::Read(e)))?;
    let mut index = Index {
        config: None,
        episodes: Vec::new(),
        solved: None,
    };
    let mut steps = 0;
    let flow = scan_while(BufReader::new(file), |item| {
        // Whether the record completes what `choice` needs.
        let read = match item {
            Item::Metadata(m) if m.name == CONFIG_METADATA => {
                index.config = m.metadata.get("config").cloned();
                Ok(false)
            }
            Item::Message(m) => match Topic::from_name(&m.channel.topic) {
                Some(Topic::Episode) => parse::<EpisodeSummary>(Topic::Episode, &m.data).map(|s| {
                    index.episodes.push(EpisodeRef {
                        phase: s.phase,
                        episode: s.episode,
                        length: s.length,
                        steps_before: steps,
                    });
                    steps += s.length;
                    choice == Choice::Episode(s.phase, s.episode)
                }),
                Some(Topic::Evaluation) => parse::<EvaluationSummary>(Topic::Evaluation, &m.data)
                    .map(|e| {
                        let first = e.solved && index.solved.is_none();
                        if first {
                            index.solved = Some(e.after_episode);
                        }
                        first && choice == Choice::Solved
                    }),
                _ => Ok(false),
            },
            _ => Ok(false),
        };
        Ok(match read {
            Ok(false) => ControlFlow::Continue(()),
            // The config record precedes every message.
            Ok(true) => ControlFlow::Break(None),
            Err(unreadable) => ControlFlow::Break(Some(unreadable)),
        })
    })
    .map_err(failed)?;
    match flow {
        ControlFlow::Break(Some(unreadable)) => Err(unreadable),
        _ => Ok(index),
    }
}

/// A message of `topic`, or why it cannot be replayed from.
pub(super) fn parse<T: DeserializeOwned>(topic: Topic, data: &[u8]) -> Result<T, ReplayError> {
    serde_json::from_slice(data).map_err(|e| {
        ReplayError::not_replayable(None, format!("an unreadable {} message: {e}", topic.name()))
    })
}

impl Index {
    /// The episode `choice` names.
    pub fn pick(&self, choice: Choice) -> Result<EpisodeRef, ReplayError> {
        let (phase, episode) = match choice {
            Choice::Solved => {
                let e = self.solved.ok_or_else(|| {
                    ReplayError::NoEpisode(
                        "the run was never solved (no evaluation reached the threshold)".into(),
                    )
                })?;
                (Phase::Train, Some(e))
            }
            Choice::Episode(phase, e) => (phase, Some(e)),
            Choice::Last(phase) => (phase, None),
        };
        let mut of_phase = self.episodes.iter().filter(|e| e.phase == phase);
        let found = match episode {
            Some(n) => of_phase.find(|e| e.episode == n),
            None => of_phase.next_back(),
        };
        found.copied().ok_or_else(|| {
            let n = self.episodes.iter().filter(|e| e.phase == phase).count();
            let which = episode.map_or(String::new(), |e| format!(" {e}"));
            ReplayError::NoEpisode(format!(
                "the log has no finished {} episode{which} ({n} {} episodes in it)",
                phase.name(),
                phase.name()
            ))
        })
    }
}
