//! The MCAP log of a run (`docs/mcap.md`): JSON-schema channels with JSON messages, so
//! Foxglove and the official `mcap` readers open it without our code.
//!
//! - [`RunLog`] writes: `/iil/transition`, `/iil/feedback`, `/iil/episode`, `/iil/evaluation`,
//!   `/iil/camera`, the `iil.config` metadata record and safetensors attachments, in zstd
//!   chunks closed by a [`ChunkPolicy`], to a file [`NewLog`] creates (never over an
//!   existing one).
//! - [`scan`] reads any log linearly, a finished one, one whose writer died or one with damaged
//!   chunks (skipped and named).
//! - [`scan_while`] is [`scan`] that stops where its reader has what it needs.
//! - [`Tables`] decodes the messages a scan delivers into columns, a table per channel
//!   (`iil.log.read`'s DataFrames).
//! - [`recover`] rebuilds a clean file from what [`scan`] can read; [`inspect`] summarises it,
//!   with the teacher's reaction delay estimated by [`delay`].
//!
//! ```
//! use std::path::Path;
//! use iil_teach::log::{ChunkPolicy, RunInfo, RunLog, inspect_reader};
//! use iil_teach::records::{EpisodeSummary, Phase};
//!
//! let info = RunInfo { run: "demo".into(), config: serde_json::json!({"env": "CartPole-v0"}), seed: 0 };
//! let mut log = RunLog::new(Vec::new(), Path::new("demo.mcap"), &info, ChunkPolicy::default()).unwrap();
//! let summary = EpisodeSummary { run: "demo".into(), phase: Phase::Train, episode: 0,
//!     episode_return: 21.0, length: 21, feedback_count: 12, feedback_rate: 12.0 / 21.0,
//!     terminated: true, truncated: false };
//! log.episode(420_000_000, &summary).unwrap();
//! let bytes = log.finish().unwrap();
//! let inspection = inspect_reader(bytes.as_slice()).unwrap();
//! assert_eq!(inspection.channels["/iil/episode"], 1);
//! assert!(inspection.complete);
//! ```

mod background;
mod chunks;
pub mod columns;
pub mod delay;
mod file;
mod final_agent;
mod image;
mod inspect;
mod logged_run;
mod observer;
mod recover;
mod rows;
mod scan;
mod tables;
mod topic;
mod writer;

pub use background::BackgroundTables;
pub use chunks::ChunkPolicy;
pub use file::NewLog;
pub use final_agent::{final_agent, policy_action};
pub use image::{RawImage, Time, base64, base64_decode};
pub use inspect::{Inspection, RunStats, TargetOutcome, inspect, inspect_reader};
pub(crate) use logged_run::LoggedRun;
pub use observer::{
    AGENT_ATTACHMENT, CHECKPOINT_ATTACHMENT, CLIENT_METADATA, CLOCK_METADATA, PROGRESS_ATTACHMENT,
};
pub use recover::{AddedChannel, Recovery, copy_with_channel, recover, recover_to};
pub use scan::{Damage, Item, MAX_RECORD_BYTES, ScanEnd, scan, scan_while};
pub use tables::{Table, TableError, Tables, TransitionRows};
pub use topic::Topic;
pub use writer::{
    CONFIG_METADATA, JSON_MEDIA_TYPE, RunInfo, RunLog, SAFETENSORS_MEDIA_TYPE, write_options,
};
