//! `scan_log`: the records of an iil log for `iil.log`, read by iil-teach's front-to-back scan
//! ([`iil_teach::log::scan`]), which skips (and names) damaged records and ends at a cut one;
//! `read_log`: the same scan with the messages decoded into columns as it goes
//! ([`iil_teach::log::Tables`]); `replay_frames`: the frames of a logged episode, replayed
//! ([`iil_teach::replay`]).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use iil_teach::log::{BackgroundTables, Item, Tables, Topic, TransitionRows, scan_while};
use iil_teach::records::Phase;
use iil_teach::replay::{Choice, Replay};

use iil_teach::contract::LogError;
use mcap::Message;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

use crate::error::Error;
use crate::tables::tables_to_py;

/// What the scan delivered but the messages, before it becomes Python objects.
#[derive(Default)]
struct Scanned {
    /// The Header record's library string.
    library: String,
    complete: bool,
    /// The file ends with MCAP's magic (its footer was written).
    ends_with_magic: bool,
    stopped: Option<String>,
    /// The damaged records skipped, each named (`Damage`'s display).
    damaged: Vec<String>,
    /// Channel id → (topic, schema name, message encoding).
    channels: BTreeMap<u16, (String, String, String)>,
    /// Schema name → schema data.
    schemas: BTreeMap<String, Vec<u8>>,
    metadata: Vec<(String, BTreeMap<String, String>)>,
    /// (name, media type, log time, create time, data).
    attachments: Vec<(String, String, u64, u64, Vec<u8>)>,
}

/// Every complete record of the log at `path`, as a dict: `library` (the header's), `complete`
/// (the data section ended with its data end record), `ends_with_magic` (the file's last bytes
/// are MCAP's magic, as after a footer), `stopped` (why the scan ended early, or None),
/// `damaged` (a list of str naming each damaged record skipped: kind, byte range, why), `channels` (id →
/// (topic, schema, encoding)), `schemas` (name → bytes), `messages` (a list of (channel id,
/// log time, sequence, bytes)), `metadata` (a list of (name, dict)) and `attachments` (a list
/// of (name, media type, log time, create time, bytes)). The GIL is released while the file is
/// read. A file that is not MCAP raises ValueError, an unreadable one OSError.
#[pyfunction]
pub fn scan_log(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyDict>> {
    let mut messages = Vec::new();
    let scanned = py.detach(|| {
        read(&path, |m| {
            messages.push((m.channel.id, m.log_time, m.sequence, m.data.into_owned()));
            true
        })
    })?;
    let dict = records_to_py(py, scanned)?;
    let list = PyList::empty(py);
    for (channel, log_time, sequence, data) in messages {
        list.append((channel, log_time, sequence, PyBytes::new(py, &data)))?;
    }
    dict.set_item("messages", list)?;
    Ok(dict)
}

/// [`scan_log`] with the messages of the channels `topics` (topic names) decoded into
/// columns instead (`docs/mcap.md`, "Reading a log from Python"): `tables` maps each such
/// topic to its columns, `{name: values}` in order of first appearance, each a numpy array
/// (integers, floats with NaN for null and missing, booleans) or a list of the values
/// `json.loads` gives (NaN where a message lacks the field). `episode_starts` keeps only the
/// transitions at step 0. A message that does not decode raises `UndecodableLogError` (a
/// ValueError).
#[pyfunction]
#[pyo3(signature = (path, topics, episode_starts = false))]
pub fn read_log(
    py: Python<'_>,
    path: PathBuf,
    topics: Vec<String>,
    episode_starts: bool,
) -> PyResult<Bound<'_, PyDict>> {
    let topics = topics
        .iter()
        .map(|name| {
            Topic::from_name(name)
                .ok_or_else(|| Error::Value(format!("{name:?} is not a channel of an iil log")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let rows = if episode_starts {
        TransitionRows::EpisodeStarts
    } else {
        TransitionRows::All
    };
    let (scanned, tables) = py.detach(|| -> Result<_, Error> {
        let io = |e: std::io::Error| Error::Io(format!("{}: {e}", path.display()));
        let mut tables = BackgroundTables::spawn(Tables::new(topics, rows)).map_err(io)?;
        // A message that does not decode stops the scan; `finish` names it.
        let scanned = read(&path, |m| tables.push(m));
        let tables = tables.finish()?;
        Ok((scanned?, tables))
    })?;
    // What the scan freed (its chunks, the messages) makes room for the Python objects.
    crate::return_freed_memory();
    let dict = records_to_py(py, scanned)?;
    dict.set_item("tables", tables_to_py(py, tables)?)?;
    Ok(dict)
}

/// Everything the scan read but the messages, as [`scan_log`]'s dict.
fn records_to_py(py: Python<'_>, scanned: Scanned) -> PyResult<Bound<'_, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("library", scanned.library)?;
    dict.set_item("complete", scanned.complete)?;
    dict.set_item("ends_with_magic", scanned.ends_with_magic)?;
    dict.set_item("stopped", scanned.stopped)?;
    dict.set_item("damaged", scanned.damaged)?;
    dict.set_item("channels", scanned.channels)?;
    let schemas = PyDict::new(py);
    for (name, data) in &scanned.schemas {
        schemas.set_item(name, PyBytes::new(py, data))?;
    }
    dict.set_item("schemas", schemas)?;
    dict.set_item("metadata", scanned.metadata)?;
    let attachments = PyList::empty(py);
    for (name, media_type, log_time, create_time, data) in scanned.attachments {
        attachments.append((
            name,
            media_type,
            log_time,
            create_time,
            PyBytes::new(py, &data),
        ))?;
    }
    dict.set_item("attachments", attachments)?;
    Ok(dict)
}

/// The frames of one episode of the log at `path`, replayed from it with its overlays, as a
/// `T × H × W × 3` uint8 array (T = the episode's steps + 1): the episode `episode` of
/// `phase` (`"train"`, `"eval"`, `"test"` or `"pretrain"`; default its last), or with
/// `solved` the training episode at which the run was solved; `size` (width, height) pixels,
/// by default the env's frame size. A log the env does not reproduce exactly raises
/// `NotReplayableError`, a missing episode ValueError. The GIL is released while it replays.
#[pyfunction]
#[pyo3(signature = (path, phase = "train", episode = None, solved = false, size = None))]
pub fn replay_frames<'py>(
    py: Python<'py>,
    path: PathBuf,
    phase: &str,
    episode: Option<u64>,
    solved: bool,
    size: Option<(usize, usize)>,
) -> PyResult<Bound<'py, PyAny>> {
    let phase = Phase::from_name(phase).map_err(Error::Value)?;
    if size.is_some_and(|(w, h)| w == 0 || h == 0) {
        return Err(Error::Value(format!("size {size:?} is not (width, height) in pixels")).into());
    }
    let choice = match (solved, episode) {
        (true, Some(_)) => {
            return Err(Error::Value("give episode or solved=True, not both".into()).into());
        }
        (true, None) => Choice::Solved,
        (false, Some(n)) => Choice::Episode(phase, n),
        (false, None) => Choice::Last(phase),
    };
    // The frames go straight into the array's one buffer.
    let replayed = py.detach(|| -> Result<_, Error> {
        let replay = Replay::open(&path, choice, size)?;
        let (w, h) = replay.frame_size();
        let t = replay.episode().length as usize + 1;
        let mut pixels = Vec::with_capacity(t * h * w * 3);
        replay.run(
            |frame| {
                pixels.extend_from_slice(&frame.rgb);
                Ok::<_, Error>(())
            },
            |_| {},
        )?;
        Ok((pixels, [t, h, w, 3]))
    });
    let (pixels, shape) = replayed?;
    Ok(PyArray1::from_vec(py, pixels).reshape(shape)?.into_any())
}

/// Scans the log at `path`, handing each message to `on_message` (false: stop reading).
fn read(
    path: &Path,
    mut on_message: impl FnMut(Message<'static>) -> bool,
) -> Result<Scanned, Error> {
    let io = |e: std::io::Error| Error::Io(format!("{}: {e}", path.display()));
    let mut file = BufReader::new(File::open(path).map_err(io)?);
    let mut scanned = Scanned::default();
    let flow = scan_while(&mut file, |item| {
        match item {
            Item::Header(h) => scanned.library = h.library,
            Item::Channel(channel) => {
                let schema = channel.schema.as_ref();
                if let Some(s) = schema {
                    scanned.schemas.insert(s.name.clone(), s.data.to_vec());
                }
                let name = schema.map(|s| s.name.clone()).unwrap_or_default();
                let definition = (
                    channel.topic.clone(),
                    name,
                    channel.message_encoding.clone(),
                );
                scanned.channels.insert(channel.id, definition);
            }
            Item::Message(m) => {
                if !on_message(m) {
                    return Ok(ControlFlow::Break(()));
                }
            }
            Item::Metadata(m) => scanned.metadata.push((m.name, m.metadata)),
            Item::Attachment(a) => scanned.attachments.push((
                a.name,
                a.media_type,
                a.log_time,
                a.create_time,
                a.data.into_owned(),
            )),
            Item::ChunkEnd => {}
        }
        Ok(ControlFlow::Continue(()))
    })
    .map_err(|e| match e {
        LogError::Read(e) => io(e),
        e => Error::Value(e.to_string()),
    })?;
    let ControlFlow::Continue(end) = flow else {
        return Ok(scanned);
    };
    scanned.complete = end.complete;
    scanned.stopped = end.stopped;
    scanned.damaged = end.damaged.iter().map(ToString::to_string).collect();
    scanned.ends_with_magic = ends_with_magic(file.get_mut()).map_err(io)?;
    Ok(scanned)
}

fn ends_with_magic(file: &mut File) -> std::io::Result<bool> {
    let magic = mcap::MAGIC;
    if file.seek(SeekFrom::End(0))? < 2 * magic.len() as u64 {
        return Ok(false);
    }
    file.seek(SeekFrom::End(-(magic.len() as i64)))?;
    let mut tail = vec![0; magic.len()];
    file.read_exact(&mut tail)?;
    Ok(tail == magic)
}
