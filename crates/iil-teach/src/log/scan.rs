//! Reading a log front to back, record by record, trusting nothing past the data section.
//!
//! Every intact record is delivered, in file order. A damaged one — a chunk whose CRC fails or
//! that does not decompress or parse, a record that does not parse or whose fields do not fill
//! its length exactly, a length over [`MAX_RECORD_BYTES`] — is skipped and named ([`Damage`]),
//! and reading goes on at the next record: the first byte after the damaged record's start
//! where a chunk, message index, attachment, metadata or data end record starts that reads
//! whole. (Where the damaged record's length is intact, that is the record its length points
//! to.) Reading ends at the data end record, or where the file ends (a writer that died leaves
//! a cut record there).

use std::{collections::BTreeMap, convert::Infallible, fmt, io::Read, ops::ControlFlow, sync::Arc};

use mcap::{
    Attachment, Channel, Message,
    read::ChannelAccumulator,
    records::{Header, Metadata, Record, op},
    sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions},
};
use serde::Serialize;

use crate::contract::LogError;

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
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ScanEnd {
    /// The data section ended with its `DataEnd` record (the writer finished the file).
    pub complete: bool,
    /// Why reading stopped before the end of the data section, if it did (the file ends
    /// there, cut inside a record or after the last one).
    pub stopped: Option<String>,
    /// Intact chunks read.
    pub chunks: u64,
    /// The damaged stretches skipped, in file order.
    pub damaged: Vec<Damage>,
}

/// A stretch of the file a scan skipped because the record starting there is damaged.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Damage {
    /// The damaged record's kind as its opcode says (`chunk`, `attachment`, ...), with the
    /// chunk's number for a chunk (counting from 0 the chunk records the scan found, intact
    /// or not, so it is the chunk's index in the summary unless an earlier skip spans more
    /// than one record).
    pub record: String,
    /// The byte offset of the damaged record.
    pub start: u64,
    /// Where reading went on: the next record, or the end of the file.
    pub end: u64,
    /// Why the record was skipped.
    pub reason: String,
}

impl fmt::Display for Damage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} at bytes {}..{} ({} bytes skipped): {}",
            self.record,
            self.start,
            self.end,
            self.end - self.start,
            self.reason
        )
    }
}

/// Reads `input` linearly, calling `visit` for every item of every intact record. An input
/// that does not even start like an MCAP file (magic, header) is an error.
pub fn scan(
    input: impl Read,
    mut visit: impl FnMut(Item) -> Result<(), LogError>,
) -> Result<ScanEnd, LogError> {
    match scan_while(input, |item| {
        visit(item).map(ControlFlow::<Infallible>::Continue)
    })? {
        ControlFlow::Continue(end) => Ok(end),
        ControlFlow::Break(never) => match never {},
    }
}

/// [`scan`] until `visit` breaks: reading ends there, the rest of the file unread, with what
/// `visit` broke with; `Continue` with how the scan ended when it read the whole file.
pub fn scan_while<B>(
    input: impl Read,
    mut visit: impl FnMut(Item) -> Result<ControlFlow<B>, LogError>,
) -> Result<ControlFlow<B, ScanEnd>, LogError> {
    let mut source = Source::new(input);
    let mut scanner = Scanner {
        channels: ChannelAccumulator::default(),
        chunks_found: 0,
        end: ScanEnd::default(),
    };
    if let ControlFlow::Break(b) = header(&mut source, &mut visit)? {
        return Ok(ControlFlow::Break(b));
    }
    let ended = |end| Ok(ControlFlow::Continue(end));
    loop {
        let start = source.offset();
        let Some(&opcode) = source.peek(1)?.first() else {
            return ended(scanner.stopped(NO_DATA_END.into()));
        };
        let (reason, cut) = match record_at(&mut source)? {
            Ok((decoded, length)) => {
                source.advance(length);
                match scanner.deliver(decoded, opcode, start, length, &mut visit)? {
                    Delivered::Record => continue,
                    Delivered::DataEnd => {
                        scanner.end.complete = true;
                        return ended(scanner.end);
                    }
                    Delivered::Broken(b) => return Ok(ControlFlow::Break(b)),
                }
            }
            Err(Bad::Cut(reason)) => (reason, true),
            Err(Bad::Damaged(reason)) => (reason, false),
        };
        let found = resync(&mut source)?;
        if cut && !found {
            // Nothing intact after it: the file was cut here (its writer died).
            return ended(scanner.stopped(format!("cut at byte {start}: {reason}")));
        }
        scanner.skipped(opcode, start, source.offset(), reason);
        if !found {
            return ended(scanner.stopped(NO_DATA_END.into()));
        }
    }
}

/// Why a scan of a file that ends after a whole record (or damage) stopped.
const NO_DATA_END: &str = "the file ends without a data end record";

/// What delivering a record came to.
enum Delivered<B> {
    /// Its items (or none, if it was damage): reading goes on.
    Record,
    /// The data end record.
    DataEnd,
    /// The visitor broke off with this.
    Broken(B),
}

/// Checks the magic and delivers the header record, which must follow it.
fn header<B>(
    source: &mut Source<impl Read>,
    visit: &mut impl FnMut(Item) -> Result<ControlFlow<B>, LogError>,
) -> Result<ControlFlow<B>, LogError> {
    let magic = source.peek(mcap::MAGIC.len())?;
    if magic.is_empty() {
        return Err(LogError::NotMcap("the file is empty".into()));
    }
    if magic != mcap::MAGIC {
        return Err(LogError::NotMcap(format!(
            "it starts with {magic:02x?}, not MCAP's magic"
        )));
    }
    source.advance(mcap::MAGIC.len());
    match record_at(source)? {
        Ok((Decoded::Record(Record::Header(header)), length)) => {
            source.advance(length);
            visit(Item::Header(header))
        }
        Ok(_) => Err(LogError::NotMcap("its first record is not a header".into())),
        Err(Bad::Cut(reason) | Bad::Damaged(reason)) => {
            Err(LogError::NotMcap(format!("its header record: {reason}")))
        }
    }
}

/// The opcodes of the records a data section holds.
const DATA_SECTION: [u8; 9] = [
    op::HEADER,
    op::SCHEMA,
    op::CHANNEL,
    op::MESSAGE,
    op::CHUNK,
    op::MESSAGE_INDEX,
    op::ATTACHMENT,
    op::METADATA,
    op::DATA_END,
];

/// The records reading may go on at after damage: those outside chunks in iil's logs. (Not
/// the schema, channel and message records an uncompressed damaged chunk holds.)
const RESUMES_AT: [u8; 5] = [
    op::CHUNK,
    op::MESSAGE_INDEX,
    op::ATTACHMENT,
    op::METADATA,
    op::DATA_END,
];

/// The length of a record's opcode and length fields.
const FRAME_HEAD: usize = 9;

/// Why there is no record to read at a position.
enum Bad {
    /// The file ends inside the record (or the record's length is wrong).
    Cut(String),
    /// The record is damaged.
    Damaged(String),
}

/// A record read whole: a chunk's records, decompressed and CRC-checked, or another record.
enum Decoded {
    Chunk(Vec<Record<'static>>),
    Record(Record<'static>),
}

/// The record at `source`'s position, decoded, and its length with opcode and length fields;
/// or why there is none.
fn record_at(source: &mut Source<impl Read>) -> Result<Result<(Decoded, usize), Bad>, LogError> {
    let head = source.peek(FRAME_HEAD)?;
    let Some((opcode, length)) = frame_head(head) else {
        return Ok(Err(Bad::Cut(format!(
            "only {} of the 9 bytes of its opcode and length are in the file",
            head.len()
        ))));
    };
    if !DATA_SECTION.contains(&opcode) {
        return Ok(Err(Bad::Damaged(format!(
            "opcode {opcode:#04x} has no place in a data section"
        ))));
    }
    let Some(length) = usize::try_from(length)
        .ok()
        .filter(|&n| n <= MAX_RECORD_BYTES)
    else {
        return Ok(Err(Bad::Damaged(format!(
            "its length {length} is over the limit of {MAX_RECORD_BYTES} bytes"
        ))));
    };
    let framed_length = FRAME_HEAD + length;
    let framed = source.peek(framed_length)?;
    if framed.len() < framed_length {
        return Ok(Err(Bad::Cut(format!(
            "its length {length} runs past the end of the file ({} bytes left)",
            framed.len() - FRAME_HEAD
        ))));
    }
    Ok(decode(opcode, framed)
        .map(|decoded| (decoded, framed_length))
        .map_err(Bad::Damaged))
}

/// The opcode and length of a record from its first 9 bytes (None if there are fewer).
fn frame_head(head: &[u8]) -> Option<(u8, u64)> {
    let (&opcode, length) = head.split_first()?;
    let length = u64::from_le_bytes(length.try_into().ok()?);
    Some((opcode, length))
}

/// Decodes the record `framed` (opcode, length, body), whose fields must fill its length
/// exactly (a wrong length is damage even where the record still parses); a chunk is
/// decompressed and its CRC checked whole.
fn decode(opcode: u8, framed: &[u8]) -> Result<Decoded, String> {
    let body = &framed[FRAME_HEAD..];
    let record = parse(opcode, body)?;
    if let Some(fields) = fields_length(&record)
        && fields != body.len()
    {
        return Err(format!(
            "its length {} is not that of its fields ({fields} bytes)",
            body.len()
        ));
    }
    if opcode == op::CHUNK {
        return chunk_records(framed).map(Decoded::Chunk);
    }
    Ok(Decoded::Record(record.into_owned()))
}

/// The bytes the fields of `record` take (the MCAP specification's layout), for every record
/// a data section holds but a message, whose data is the rest of its body.
fn fields_length(record: &Record<'_>) -> Option<usize> {
    let string = |s: &str| 4 + s.len();
    let map = |m: &BTreeMap<String, String>| {
        4 + m.iter().map(|(k, v)| string(k) + string(v)).sum::<usize>()
    };
    Some(match record {
        Record::Header(h) => string(&h.profile) + string(&h.library),
        Record::Schema { header, data } => {
            2 + string(&header.name) + string(&header.encoding) + 4 + data.len()
        }
        Record::Channel(c) => {
            2 + 2 + string(&c.topic) + string(&c.message_encoding) + map(&c.metadata)
        }
        Record::Chunk { header, data } => {
            8 + 8 + 8 + 4 + string(&header.compression) + 8 + data.len()
        }
        Record::MessageIndex(index) => 2 + 4 + 16 * index.records.len(),
        Record::Attachment { header, data, .. } => {
            8 + 8 + string(&header.name) + string(&header.media_type) + 8 + data.len() + 4
        }
        Record::Metadata(m) => string(&m.name) + map(&m.metadata),
        Record::DataEnd(_) => 4,
        _ => return None,
    })
}

/// `mcap::parse_record`, which panics on an attachment too short to hold its CRC after its
/// data length field: that is refused here first.
fn parse(opcode: u8, body: &[u8]) -> Result<Record<'_>, String> {
    if opcode == op::ATTACHMENT && !attachment_has_crc(body) {
        return Err("the attachment is too short for its fields".into());
    }
    mcap::parse_record(opcode, body).map_err(|e| e.to_string())
}

/// True if an attachment's `body` holds 4 bytes (its CRC) after its header and data length:
/// log time and create time (8 bytes each), name and media type (u32 length + bytes each),
/// data length (8 bytes).
fn attachment_has_crc(body: &[u8]) -> bool {
    let string_end = |at: usize| -> Option<usize> {
        let length = u32::from_le_bytes(body.get(at..at + 4)?.try_into().ok()?);
        at.checked_add(4)?.checked_add(length as usize)
    };
    string_end(16)
        .and_then(string_end)
        .and_then(|at| at.checked_add(8 + 4))
        .is_some_and(|end| end <= body.len())
}

/// The records of one chunk record (`framed`: opcode, length, body), all or none: the whole
/// chunk is decompressed and its CRC checked before any record is returned.
fn chunk_records(framed: &[u8]) -> Result<Vec<Record<'static>>, String> {
    let options = LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_skip_end_magic(true)
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(MAX_RECORD_BYTES);
    let mut reader = LinearReader::new_with_options(options);
    let mut input = framed;
    let mut records = Vec::new();
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| e.to_string())? {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(input.len());
                reader.insert(n).copy_from_slice(&input[..n]);
                reader.notify_read(n);
                input = &input[n..];
            }
            LinearReadEvent::Record { opcode, data } => {
                records.push(parse(opcode, data)?.into_owned());
            }
        }
    }
    Ok(records)
}

/// Moves `source` past damage: one byte on, then to the first byte where reading can go on
/// ([`RESUMES_AT`], a record read whole), or to the end of the file. True if a record was
/// found.
fn resync(source: &mut Source<impl Read>) -> Result<bool, LogError> {
    loop {
        source.advance(1);
        let Some(&opcode) = source.peek(1)?.first() else {
            return Ok(false);
        };
        if RESUMES_AT.contains(&opcode) && record_at(source)?.is_ok() {
            return Ok(true);
        }
    }
}

/// What a scan keeps between records.
struct Scanner {
    channels: ChannelAccumulator<'static>,
    /// Chunk records found, intact or damaged.
    chunks_found: u64,
    end: ScanEnd,
}

impl Scanner {
    /// Delivers the items of a record read whole (`opcode`, at `start`, `length` bytes long).
    /// A record whose items cannot all be delivered (a message on a channel no intact record
    /// defined) is damage: none of it is delivered.
    fn deliver<B>(
        &mut self,
        decoded: Decoded,
        opcode: u8,
        start: u64,
        length: usize,
        visit: &mut impl FnMut(Item) -> Result<ControlFlow<B>, LogError>,
    ) -> Result<Delivered<B>, LogError> {
        let (records, chunk) = match decoded {
            Decoded::Record(Record::DataEnd(_)) => return Ok(Delivered::DataEnd),
            Decoded::Record(record) => (vec![record], false),
            Decoded::Chunk(records) => (records, true),
        };
        let items = match self.items(records) {
            Ok(items) => items,
            Err(reason) => {
                self.skipped(opcode, start, start + length as u64, reason);
                return Ok(Delivered::Record);
            }
        };
        let chunk_end = chunk.then_some(Item::ChunkEnd);
        for item in items.into_iter().chain(chunk_end) {
            if matches!(item, Item::ChunkEnd) {
                self.chunks_found += 1;
                self.end.chunks += 1;
            }
            if let ControlFlow::Break(b) = visit(item)? {
                return Ok(Delivered::Broken(b));
            }
        }
        Ok(Delivered::Record)
    }

    /// The items of `records`, each channel linked to its schema and each message to its
    /// channel; indexes and other records any writer rebuilds give none.
    fn items(&mut self, records: Vec<Record<'static>>) -> Result<Vec<Item>, String> {
        let mut items = Vec::new();
        for record in records {
            let item = match record {
                Record::Schema { header, data } => {
                    let id = header.id;
                    self.channels
                        .add_schema(header, data)
                        .map_err(|e| format!("schema {id}: {e}"))?;
                    continue;
                }
                Record::Channel(channel) => {
                    let id = channel.id;
                    self.channels
                        .add_channel(channel)
                        .map_err(|e| format!("channel {id}: {e}"))?;
                    let channel = self.channels.get(id);
                    Item::Channel(channel.ok_or_else(|| format!("channel {id} was not kept"))?)
                }
                Record::Message { header, data } => {
                    let id = header.channel_id;
                    let channel = self.channels.get(id).ok_or_else(|| {
                        format!("a message on channel {id}, which no intact record defines")
                    })?;
                    Item::Message(Message {
                        channel,
                        sequence: header.sequence,
                        log_time: header.log_time,
                        publish_time: header.publish_time,
                        data,
                    })
                }
                Record::Header(header) => Item::Header(header),
                Record::Metadata(metadata) => Item::Metadata(metadata),
                Record::Attachment { header, data, .. } => Item::Attachment(Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                }),
                _ => continue,
            };
            items.push(item);
        }
        Ok(items)
    }

    /// The scan ends here, for `reason`.
    fn stopped(mut self, reason: String) -> ScanEnd {
        self.end.stopped = Some(reason);
        self.end
    }

    /// Notes the damaged record with `opcode` that started at `start`, reading going on at
    /// `end`. A chunk is named by its number.
    fn skipped(&mut self, opcode: u8, start: u64, end: u64, reason: String) {
        let record = match opcode {
            op::CHUNK => {
                self.chunks_found += 1;
                format!("chunk {}", self.chunks_found - 1)
            }
            op::MESSAGE_INDEX => "message index".into(),
            op::ATTACHMENT => "attachment".into(),
            op::METADATA => "metadata record".into(),
            op::DATA_END => "data end record".into(),
            opcode => format!("record (opcode {opcode:#04x})"),
        };
        self.end.damaged.push(Damage {
            record,
            start,
            end,
            reason,
        });
    }
}

/// The input with a window of bytes read ahead, so that a record can be read whole and the
/// bytes after damage searched for the next record.
struct Source<R> {
    input: R,
    buf: Vec<u8>,
    /// The current position in `buf`.
    pos: usize,
    /// The file offset of `buf[0]`.
    base: u64,
    eof: bool,
}

/// Bytes read from the input at a time, and how far the window runs behind before the bytes
/// already read are dropped.
const READ_AHEAD: usize = 1 << 16;

impl<R: Read> Source<R> {
    fn new(input: R) -> Self {
        Source {
            input,
            buf: Vec::new(),
            pos: 0,
            base: 0,
            eof: false,
        }
    }

    /// The file offset of the current position.
    fn offset(&self) -> u64 {
        self.base + self.pos as u64
    }

    /// The `n` bytes at the current position; fewer only where the file ends.
    fn peek(&mut self, n: usize) -> Result<&[u8], LogError> {
        let to = self.pos + n;
        while self.buf.len() < to && !self.eof {
            self.fill(to - self.buf.len())?;
        }
        Ok(&self.buf[self.pos..to.min(self.buf.len())])
    }

    /// Reads at least `need` more bytes into the window (at least [`READ_AHEAD`]), or up to
    /// the end of the input.
    fn fill(&mut self, need: usize) -> Result<(), LogError> {
        let want = need.max(READ_AHEAD);
        let read = (&mut self.input)
            .take(want as u64)
            .read_to_end(&mut self.buf)
            .map_err(LogError::Read)?;
        self.eof = read < want;
        Ok(())
    }

    /// Moves the current position `n` bytes on.
    fn advance(&mut self, n: usize) {
        self.pos += n;
        if self.pos >= READ_AHEAD && self.pos * 2 >= self.buf.len() {
            self.buf.drain(..self.pos);
            self.base += self.pos as u64;
            self.pos = 0;
        }
    }
}
