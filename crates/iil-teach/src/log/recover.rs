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
    if let (Ok(a), Ok(b)) = (input.canonicalize(), output.canonicalize())
        && a == b
    {
        return Err(LogError::SameFile(input.to_path_buf()));
    }
    let source = File::open(input).map_err(|e| LogError::io(input, e))?;
    let out = File::create(output).map_err(|e| LogError::io(output, e))?;
    let (recovery, mut out) = recover_to(BufReader::new(source), BufWriter::new(out))?;
    out.flush().map_err(|e| LogError::io(output, e))?;
    Ok(recovery)
}

/// [`recover`] between streams; returns the output.
pub fn recover_to<R: Read, W: Write>(input: R, output: W) -> Result<(Recovery, W), LogError> {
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
    writer.finish()?;
    Ok((recovery, writer.into_inner().into_inner()))
}
