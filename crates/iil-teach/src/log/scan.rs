//! Reading a log front to back, record by record, trusting nothing past the data section:
//! every complete chunk and record is delivered, and reading stops cleanly at the first one
//! that is cut or damaged (a writer that died), or at the end of the data section.

use std::{borrow::Cow, io::Read};

use mcap::{
    Attachment, Message,
    read::{ChannelAccumulator, ChunkReader},
    records::{Metadata, Record},
    sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions},
};

use super::LogError;

/// One item of the data section, in file order.
#[derive(Debug)]
pub enum Item {
    /// A message, linked to its channel and schema.
    Message(Message<'static>),
    Metadata(Metadata),
    Attachment(Attachment<'static>),
    /// The end of a complete chunk (after its messages).
    ChunkEnd,
}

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

/// Reads `input` linearly, calling `visit` for every item of every complete record.
pub fn scan(
    mut input: impl Read,
    mut visit: impl FnMut(Item) -> Result<(), LogError>,
) -> Result<ScanEnd, LogError> {
    let options = LinearReaderOptions::default()
        .with_skip_end_magic(true)
        .with_emit_chunks(true);
    let mut reader = LinearReader::new_with_options(options);
    let mut channels = ChannelAccumulator::default();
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
            Ok(LinearReadEvent::Record { opcode, data }) => mcap::parse_record(opcode, data),
            Err(e) => Err(e),
        };
        let step = match record {
            Ok(Record::DataEnd(_)) => {
                end.complete = true;
                return Ok(end);
            }
            Ok(Record::Chunk { header, data }) => {
                chunk(header, &data, &mut channels, &mut visit).map(|()| end.chunks += 1)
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

fn chunk(
    header: mcap::records::ChunkHeader,
    data: &[u8],
    channels: &mut ChannelAccumulator<'static>,
    visit: &mut impl FnMut(Item) -> Result<(), LogError>,
) -> Result<(), Halt> {
    // Decompress and check the whole chunk (CRC included) before delivering any of it.
    let records: Vec<Record<'static>> = ChunkReader::new(header, data)?
        .map(|r| r.map(Record::into_owned))
        .collect::<Result<_, _>>()
        .map_err(|e| Halt::Stop(format!("damaged chunk: {e}")))?;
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
            channels.add_channel(channel)?;
            return Ok(());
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
        Record::Metadata(metadata) => Item::Metadata(metadata),
        Record::Attachment { header, data, .. } => Item::Attachment(Attachment {
            log_time: header.log_time,
            create_time: header.create_time,
            name: header.name,
            media_type: header.media_type,
            data: Cow::Owned(data.into_owned()),
        }),
        // Header, indexes, statistics and summary records are rebuilt by any writer.
        _ => return Ok(()),
    };
    visit(item).map_err(Halt::Fail)
}
