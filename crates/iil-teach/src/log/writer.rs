//! Writing a run's log.

use std::{
    collections::BTreeMap,
    fs::File,
    io::{BufWriter, Write},
    path::{Path, PathBuf},
};

use iil_envs::Image;
use mcap::{
    Attachment, WriteOptions, Writer,
    records::{MessageHeader, Metadata},
    write::NoSeek,
};
use serde::Serialize;

use super::{ChunkPolicy, RawImage, Topic};
use crate::contract::LogError;
use crate::records::{EpisodeSummary, EvaluationSummary, FeedbackEvent, Transition};

/// The metadata record holding the run's configuration.
pub const CONFIG_METADATA: &str = "iil.config";

/// The media type of JSON attachments (a checkpoint's counters).
pub const JSON_MEDIA_TYPE: &str = "application/json";

/// The media type of weight attachments.
pub const SAFETENSORS_MEDIA_TYPE: &str = "application/x-safetensors";

/// The writer options of every log (and of `recover`'s output): zstd chunks of at most 1 MiB
/// uncompressed, compressed on the calling thread, and chunks built in memory so the file only
/// ever receives whole chunks.
pub fn write_options() -> WriteOptions {
    WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_threads(0)
        .chunk_size(Some(WriteOptions::DEFAULT_CHUNK_SIZE))
        .disable_seeking(true)
        .library(format!("iil-teach {}", env!("CARGO_PKG_VERSION")))
}

/// What the `iil.config` metadata record holds.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    /// The run's name.
    pub run: String,
    /// The full resolved configuration, as JSON.
    pub config: serde_json::Value,
    /// The seed of the run.
    pub seed: u64,
}

impl RunInfo {
    fn metadata(&self) -> Metadata {
        let metadata = BTreeMap::from([
            ("run".to_string(), self.run.clone()),
            ("config".to_string(), self.config.to_string()),
            ("seed".to_string(), self.seed.to_string()),
            (
                "crate_version".to_string(),
                env!("CARGO_PKG_VERSION").to_string(),
            ),
        ]);
        Metadata {
            name: CONFIG_METADATA.to_string(),
            metadata,
        }
    }
}

/// The log of one run: typed records in, an MCAP file out. Every `log_time` is given by the
/// caller (simulated time in lockstep, so identical input gives a byte-identical file).
pub struct RunLog<W: Write> {
    writer: Writer<NoSeek<W>>,
    channels: [u16; Topic::ALL.len()],
    sequences: [u32; Topic::ALL.len()],
    policy: ChunkPolicy,
    buf: Vec<u8>,
    path: PathBuf,
}

impl RunLog<BufWriter<File>> {
    /// Creates (or truncates) the file at `path`.
    pub fn create(path: &Path, info: &RunInfo, policy: ChunkPolicy) -> Result<Self, LogError> {
        let file = File::create(path).map_err(|e| LogError::io(path, e))?;
        Self::new(BufWriter::new(file), path, info, policy)
    }
}

impl<W: Write> RunLog<W> {
    /// A log written to `out`; `path` names it in error messages. Writes the header, the
    /// channels and the `iil.config` metadata record.
    pub fn new(out: W, path: &Path, info: &RunInfo, policy: ChunkPolicy) -> Result<Self, LogError> {
        let mut writer = write_options().create(NoSeek::new(out))?;
        let mut channels = [0; Topic::ALL.len()];
        for topic in Topic::ALL {
            let schema =
                writer.add_schema(topic.schema_name(), "jsonschema", topic.schema().as_bytes())?;
            channels[topic.index()] =
                writer.add_channel(schema, topic.name(), "json", &BTreeMap::new())?;
        }
        writer.write_metadata(&info.metadata())?;
        Ok(RunLog {
            writer,
            channels,
            sequences: [0; Topic::ALL.len()],
            policy,
            buf: Vec::with_capacity(1024),
            path: path.to_path_buf(),
        })
    }

    /// Logs one step.
    pub fn transition(&mut self, log_time: u64, t: &Transition) -> Result<(), LogError> {
        self.write(Topic::Transition, log_time, t)
    }

    /// Logs one raw feedback event.
    pub fn feedback(&mut self, log_time: u64, e: &FeedbackEvent) -> Result<(), LogError> {
        self.write(Topic::Feedback, log_time, e)
    }

    /// Logs an episode's summary and closes the chunk.
    pub fn episode(&mut self, log_time: u64, s: &EpisodeSummary) -> Result<(), LogError> {
        self.write(Topic::Episode, log_time, s)?;
        self.close_chunk()
    }

    /// Logs an evaluation's summary and closes the chunk.
    pub fn evaluation(&mut self, log_time: u64, s: &EvaluationSummary) -> Result<(), LogError> {
        self.write(Topic::Evaluation, log_time, s)?;
        self.close_chunk()
    }

    /// Logs an image observation; returns its sequence number on `/iil/camera` (what an
    /// `observation` message's image reference names).
    pub fn camera(&mut self, log_time: u64, image: &Image) -> Result<u32, LogError> {
        let sequence = self.sequences[Topic::Camera.index()];
        self.write(Topic::Camera, log_time, &RawImage::rgb8(log_time, image))?;
        Ok(sequence)
    }

    /// Attaches weights (safetensors bytes) under `name`, e.g. `policy.safetensors`.
    pub fn attach(
        &mut self,
        log_time: u64,
        name: &str,
        safetensors: &[u8],
    ) -> Result<(), LogError> {
        self.writer.attach(&Attachment {
            log_time,
            create_time: log_time,
            name: name.to_string(),
            media_type: SAFETENSORS_MEDIA_TYPE.to_string(),
            data: safetensors.into(),
        })?;
        self.policy.closed();
        Ok(())
    }

    /// Attaches a JSON document under `name` (a checkpoint's session counters).
    pub fn attach_json(&mut self, log_time: u64, name: &str, json: &[u8]) -> Result<(), LogError> {
        self.writer.attach(&Attachment {
            log_time,
            create_time: log_time,
            name: name.to_string(),
            media_type: JSON_MEDIA_TYPE.to_string(),
            data: json.into(),
        })?;
        self.policy.closed();
        Ok(())
    }

    /// Writes a metadata record `name` (the realtime clock's `iil.clock`).
    pub fn metadata(
        &mut self,
        name: &str,
        metadata: BTreeMap<String, String>,
    ) -> Result<(), LogError> {
        self.writer.write_metadata(&Metadata {
            name: name.to_string(),
            metadata,
        })?;
        Ok(())
    }

    /// Closes the open chunk, if it is older than the policy allows at `now` (for a writer that
    /// has been idle: the realtime loop calls this every tick).
    pub fn poll(&mut self, now: u64) -> Result<(), LogError> {
        if self.policy.due_at(now) {
            self.close_chunk()?;
        }
        Ok(())
    }

    /// Closes the open chunk and flushes it to the output.
    pub fn close_chunk(&mut self) -> Result<(), LogError> {
        self.writer.flush()?;
        self.policy.closed();
        Ok(())
    }

    /// Writes the summary and footer; returns the output.
    pub fn finish(mut self) -> Result<W, LogError> {
        self.writer.finish()?;
        let mut out = self.writer.into_inner().into_inner();
        out.flush().map_err(|e| LogError::io(&self.path, e))?;
        Ok(out)
    }

    fn write<T: Serialize>(
        &mut self,
        topic: Topic,
        log_time: u64,
        record: &T,
    ) -> Result<(), LogError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, record).map_err(|source| LogError::Json {
            topic: topic.name(),
            source,
        })?;
        let i = topic.index();
        let header = MessageHeader {
            channel_id: self.channels[i],
            sequence: self.sequences[i],
            log_time,
            publish_time: log_time,
        };
        self.sequences[i] = self.sequences[i].wrapping_add(1);
        self.writer.write_to_known_channel(&header, &self.buf)?;
        if self.policy.written(log_time) {
            self.close_chunk()?;
        }
        Ok(())
    }
}
