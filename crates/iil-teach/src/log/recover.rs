//! Rebuilding a log whose writer died or that is damaged: every intact chunk and record, into a
//! clean file.

use std::{
    fs::File,
    io::{BufReader, BufWriter, Read, Write},
    path::Path,
};

use mcap::write::NoSeek;
use serde::Serialize;

use super::{Item, ScanEnd, scan, write_options};
use crate::contract::LogError;

/// What `recover` kept.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Recovery {
    /// Messages copied.
    pub messages: u64,
    /// Metadata records copied.
    pub metadata: u64,
    /// Attachments copied.
    pub attachments: u64,
    /// How reading the input ended (intact chunks read, the damaged records skipped, where it
    /// stopped).
    #[serde(skip)]
    pub end: ScanEnd,
}

/// Reads every intact record of `input` (skipping damaged ones, up to its last complete
/// record) and writes them to `output`, a new, finished MCAP file (with summary and footer).
/// Refuses to write over `input`.
pub fn recover(input: &Path, output: &Path) -> Result<Recovery, LogError> {
    copy_file(input, output, None)
}

/// [`recover`] between streams; returns the output.
pub fn recover_to<R: Read, W: Write>(input: R, output: W) -> Result<(Recovery, W), LogError> {
    copy_adding(input, output, None)
}

/// A channel to add to a copy of a log: its topic, its schema (`jsonschema`) and its JSON
/// messages with their log times.
pub struct AddedChannel {
    /// The topic.
    pub topic: String,
    /// The schema's name (e.g. `foxglove.CompressedImage`, which Foxglove knows by name).
    pub schema_name: String,
    /// The JSON schema.
    pub schema: String,
    /// The messages: log time (ns) and JSON.
    pub messages: Vec<(u64, Vec<u8>)>,
}

/// Copies the log at `input` to a new file at `output` as [`recover`] does, adding `channel`
/// beside the log's own channels.
pub fn copy_with_channel(
    input: &Path,
    output: &Path,
    channel: AddedChannel,
) -> Result<Recovery, LogError> {
    copy_file(input, output, Some(channel))
}

/// [`copy_adding`] from the file `input` to a new file `output` (never `input` itself).
fn copy_file(
    input: &Path,
    output: &Path,
    added: Option<AddedChannel>,
) -> Result<Recovery, LogError> {
    if let (Ok(a), Ok(b)) = (input.canonicalize(), output.canonicalize())
        && a == b
    {
        return Err(LogError::SameFile(input.to_path_buf()));
    }
    let source = File::open(input).map_err(|e| LogError::io(input, e))?;
    let out = File::create(output).map_err(|e| LogError::io(output, e))?;
    let (copied, mut out) = copy_adding(BufReader::new(source), BufWriter::new(out), added)?;
    out.flush().map_err(|e| LogError::io(output, e))?;
    Ok(copied)
}

/// Every intact record of `input` into a new MCAP file on `output`, then `added`'s messages.
fn copy_adding<R: Read, W: Write>(
    input: R,
    output: W,
    added: Option<AddedChannel>,
) -> Result<(Recovery, W), LogError> {
    let mut writer = write_options().create(NoSeek::new(output))?;
    let mut recovery = Recovery {
        messages: 0,
        metadata: 0,
        attachments: 0,
        end: ScanEnd::default(),
    };
    let end = scan(input, |item| {
        match item {
            Item::Message(message) => {
                writer.write(&message)?;
                recovery.messages += 1;
            }
            Item::Metadata(metadata) => {
                writer.write_metadata(&metadata)?;
                recovery.metadata += 1;
            }
            Item::Attachment(attachment) => {
                writer.attach(&attachment)?;
                recovery.attachments += 1;
            }
            // The writer has its own header and defines each channel with its first message.
            Item::Header(_) | Item::Channel(_) => {}
            // Keep the input's chunk boundaries (episode ends, the once-a-second closes).
            Item::ChunkEnd => writer.flush()?,
        }
        Ok(())
    })?;
    recovery.end = end;
    if let Some(added) = added {
        let schema =
            writer.add_schema(&added.schema_name, "jsonschema", added.schema.as_bytes())?;
        let channel = writer.add_channel(schema, &added.topic, "json", &Default::default())?;
        for (sequence, (log_time, data)) in added.messages.iter().enumerate() {
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: sequence as u32,
                log_time: *log_time,
                publish_time: *log_time,
            };
            writer.write_to_known_channel(&header, data)?;
        }
    }
    writer.finish()?;
    Ok((recovery, writer.into_inner().into_inner()))
}
