//! Reading a log front to back, record by record, trusting nothing past the data section:
//! every complete chunk and record is delivered, and reading stops cleanly at the first one
//! that is cut or damaged (a writer that died), or at the end of the data section.

use std::{borrow::Cow, io::Read, sync::Arc};

use mcap::{
    Attachment, Channel, Message,
    read::ChannelAccumulator,
    records::{Header, Metadata, Record, op},
    sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions},
};

use super::LogError;

/// One item of the data section, in file order.
#[derive(Debug)]
pub enum Item {
    /// The file's header (profile, and the library that wrote it).
    Header(Header),
    /// A channel as its record defines it, with its schema (before any of its messages).
    Channel(Arc<Channel<'static>>),
    /// A message, linked to its channel and schema.
    Message(Message<'static>),
    /// A metadata record (`iil.config`).
    Metadata(Metadata),
    /// An attachment (weights).
    Attachment(Attachment<'static>),
    /// The end of a complete chunk (after its messages).
    ChunkEnd,
}

/// The largest record (or decompressed chunk) a scan accepts; a larger length is damage.
pub const MAX_RECORD_BYTES: usize = 256 << 20;

/// How a scan ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScanEnd {
    /// The data section ended with its `DataEnd` record (the writer finished the file).
    pub complete: bool,
    /// Why reading stopped before the end of the data section, if it did.
    pub stopped: Option<String>,
    /// Complete chunks read.
    pub chunks: u64,
}

/// Reads `input` linearly, calling `visit` for every item of every complete record. An input
/// that does not even start like an MCAP file (magic, header) is an error.
pub fn scan(
    mut input: impl Read,
    mut visit: impl FnMut(Item) -> Result<(), LogError>,
) -> Result<ScanEnd, LogError> {
    let options = LinearReaderOptions::default()
        .with_skip_end_magic(true)
        .with_emit_chunks(true)
        .with_record_length_limit(MAX_RECORD_BYTES);
    let mut reader = LinearReader::new_with_options(options);
    let mut channels = ChannelAccumulator::default();
    let mut raw_chunk = Vec::new();
    let mut any_record = false;
    let mut end = ScanEnd {
        complete: false,
        stopped: None,
        chunks: 0,
    };
    while let Some(event) = reader.next_event() {
        let record = match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                let buf = reader.insert(need);
                let read = loop {
                    match input.read(buf) {
                        Ok(n) => break n,
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                        Err(e) => return Err(LogError::Read(e)),
                    }
                };
                reader.notify_read(read);
                continue;
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                any_record = true;
                if opcode == op::CHUNK {
                    // Kept framed (opcode, length, body) for the chunk's own reader.
                    raw_chunk.clear();
                    raw_chunk.push(op::CHUNK);
                    raw_chunk.extend_from_slice(&(data.len() as u64).to_le_bytes());
                    raw_chunk.extend_from_slice(data);
                }
                mcap::parse_record(opcode, data)
            }
            Err(e) if !any_record => return Err(LogError::NotMcap(e.to_string())),
            Err(e) => Err(e),
        };
        let step = match record {
            Ok(Record::DataEnd(_)) => {
                end.complete = true;
                return Ok(end);
            }
            Ok(Record::Chunk { .. }) => {
                chunk(&raw_chunk, &mut channels, &mut visit).map(|()| end.chunks += 1)
            }
            Ok(record) => outside_chunk(record, &mut channels, &mut visit),
            Err(e) => Err(Halt::Stop(e.to_string())),
        };
        match step {
            Ok(()) => {}
            Err(Halt::Stop(reason)) => {
                end.stopped = Some(reason);
                return Ok(end);
            }
            Err(Halt::Fail(e)) => return Err(e),
        }
    }
    if !any_record {
        return Err(LogError::NotMcap("the file is empty".into()));
    }
    end.stopped = Some("the file ends without a data end record".into());
    Ok(end)
}

/// Why a scan ends early.
enum Halt {
    /// The input is cut or damaged here: the rest of the file is not trusted.
    Stop(String),
    /// The visitor failed.
    Fail(LogError),
}

impl From<mcap::McapError> for Halt {
    fn from(e: mcap::McapError) -> Self {
        Halt::Stop(e.to_string())
    }
}

/// Delivers the records of one chunk record (`framed`: opcode, length, body), all or none:
/// the whole chunk is decompressed and its CRC checked before any record is delivered.
fn chunk(
    framed: &[u8],
    channels: &mut ChannelAccumulator<'static>,
    visit: &mut impl FnMut(Item) -> Result<(), LogError>,
) -> Result<(), Halt> {
    let options = LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_skip_end_magic(true)
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(MAX_RECORD_BYTES);
    let mut reader = LinearReader::new_with_options(options);
    let mut input = framed;
    let mut records = Vec::new();
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                let n = need.min(input.len());
                reader.insert(n).copy_from_slice(&input[..n]);
                reader.notify_read(n);
                input = &input[n..];
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                let record = mcap::parse_record(opcode, data)
                    .map_err(|e| Halt::Stop(format!("damaged chunk: {e}")))?;
                records.push(record.into_owned());
            }
            Err(e) => return Err(Halt::Stop(format!("damaged chunk: {e}"))),
        }
    }
    for record in records {
        outside_chunk(record, channels, visit)?;
    }
    visit(Item::ChunkEnd).map_err(Halt::Fail)
}

fn outside_chunk(
    record: Record<'_>,
    channels: &mut ChannelAccumulator<'static>,
    visit: &mut impl FnMut(Item) -> Result<(), LogError>,
) -> Result<(), Halt> {
    let item = match record {
        Record::Schema { header, data } => {
            channels.add_schema(header, Cow::Owned(data.into_owned()))?;
            return Ok(());
        }
        Record::Channel(channel) => {
            let id = channel.id;
            channels.add_channel(channel)?;
            match channels.get(id) {
                Some(channel) => Item::Channel(channel),
                None => return Err(Halt::Stop(format!("channel {id} was not kept"))),
            }
        }
        Record::Message { header, data } => {
            let channel = channels.get(header.channel_id).ok_or_else(|| {
                Halt::Stop(format!("message on unknown channel {}", header.channel_id))
            })?;
            Item::Message(Message {
                channel,
                sequence: header.sequence,
                log_time: header.log_time,
                publish_time: header.publish_time,
                data: Cow::Owned(data.into_owned()),
            })
        }
        Record::Header(header) => Item::Header(header),
        Record::Metadata(metadata) => Item::Metadata(metadata),
        Record::Attachment { header, data, .. } => Item::Attachment(Attachment {
            log_time: header.log_time,
            create_time: header.create_time,
            name: header.name,
            media_type: header.media_type,
            data: Cow::Owned(data.into_owned()),
        }),
        // Indexes, statistics and summary records are rebuilt by any writer.
        _ => return Ok(()),
    };
    visit(item).map_err(Halt::Fail)
}
