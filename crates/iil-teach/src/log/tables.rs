//! A log's messages as tables, one per channel, one row per message: the JSON fields as
//! columns ([`columns`](super::columns)), shaped as `iil.log.read` shows them (`docs/mcap.md`,
//! "Reading a log from Python"), plus the message's `log_time`:
//!
//! - `/iil/transition`: `feedback` split into `feedback_kind`, `feedback_source`, `feedback_h`
//!   and `feedback_action` (null where the step had none, or where the feedback lacks the
//!   field), `info` into one float column per key, `info.<key>`;
//! - `/iil/feedback`: the `signal`'s fields beside the event's own (the signal's win);
//! - `/iil/camera`: `log_time`, `sequence`, `width`, `height`, `encoding` and the `image`,
//!   its pixels decoded (`height × width × channels`);
//! - `/iil/episode`, `/iil/evaluation`: the fields as they are.
//!
//! Messages are decoded as the scan delivers them (on a thread beside it, with
//! [`BackgroundTables`]), straight into the columns: no JSON value is built but the few
//! objects that stay whole. Only the selected channels are decoded, and
//! [`TransitionRows::EpisodeStarts`] keeps only each episode's first transition, reading the
//! others no further than their `step` field.

use std::{
    borrow::Cow,
    collections::HashMap,
    fmt,
    sync::mpsc::{SyncSender, sync_channel},
    thread::JoinHandle,
};

use mcap::Message;
use serde::de::{
    self, Deserialize, DeserializeSeed, Deserializer, Error as _, IgnoredAny, MapAccess, Visitor,
};
use serde_json::{Map, Value};

use super::columns::{Cells, Column, Image, Push};
use super::{Topic, base64_decode};

/// Which transitions a table keeps.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum TransitionRows {
    /// Every one.
    #[default]
    All,
    /// Each episode's first (`step` 0), of every phase.
    EpisodeStarts,
}

/// A channel's messages as columns.
#[derive(Debug)]
pub struct Table {
    /// Messages (rows) kept.
    pub rows: usize,
    /// The columns in order of first appearance, each `rows` long.
    pub columns: Vec<(String, Column)>,
}

/// A message that does not decode into its channel's table.
#[derive(Debug, thiserror::Error)]
#[error("message {sequence} on {topic}: {reason}")]
pub struct TableError {
    /// The channel's topic.
    pub topic: &'static str,
    /// The message's sequence number on its channel.
    pub sequence: u32,
    /// What is wrong with it.
    pub reason: String,
}

/// The tables of the selected channels, filled message by message.
#[derive(Debug)]
pub struct Tables {
    /// By [`Topic::index`]; None for a channel not selected.
    builders: [Option<TableBuilder>; Topic::ALL.len()],
    transitions: TransitionRows,
}

impl Tables {
    /// Empty tables of `topics`' channels (messages on others are skipped undecoded).
    pub fn new(topics: impl IntoIterator<Item = Topic>, transitions: TransitionRows) -> Self {
        let mut builders = [const { None }; Topic::ALL.len()];
        for topic in topics {
            builders[topic.index()] = Some(TableBuilder::default());
        }
        Tables {
            builders,
            transitions,
        }
    }

    /// Decodes `message` into its channel's table, if that channel is selected.
    pub fn push(&mut self, message: &Message<'_>) -> Result<(), TableError> {
        let Some(topic) = Topic::from_name(&message.channel.topic) else {
            return Ok(());
        };
        let Some(table) = self.builders[topic.index()].as_mut() else {
            return Ok(());
        };
        let data = &message.data[..];
        let keep = topic != Topic::Transition
            || self.transitions == TransitionRows::All
            || starts_episode(data);
        let decoded = if keep {
            table.row(topic, message.log_time, message.sequence, data)
        } else {
            Ok(())
        };
        decoded.map_err(|reason| TableError {
            topic: topic.name(),
            sequence: message.sequence,
            reason,
        })
    }

    /// The selected channels' tables, in channel order.
    pub fn finish(self) -> Vec<(Topic, Table)> {
        Topic::ALL
            .into_iter()
            .zip(self.builders)
            .filter_map(|(topic, builder)| Some((topic, builder?.finish())))
            .collect()
    }
}

/// [`Tables`] filled on a thread of their own, so that decoding the messages runs beside the
/// scan that reads and decompresses them (each about a third of reading a log).
#[derive(Debug)]
pub struct BackgroundTables {
    sender: Option<SyncSender<Vec<Message<'static>>>>,
    batch: Vec<Message<'static>>,
    worker: JoinHandle<Result<Tables, TableError>>,
}

/// Messages handed to the decoding thread at a time, and batches under way at most.
const BATCH: usize = 1024;
const BATCHES_UNDER_WAY: usize = 4;

impl BackgroundTables {
    /// Starts the thread that fills `tables`.
    pub fn spawn(mut tables: Tables) -> std::io::Result<Self> {
        let (sender, batches) = sync_channel::<Vec<Message<'static>>>(BATCHES_UNDER_WAY);
        let worker = std::thread::Builder::new()
            .name("iil-log-tables".into())
            .spawn(move || {
                for batch in batches {
                    for message in &batch {
                        tables.push(message)?;
                    }
                }
                Ok(tables)
            })?;
        Ok(BackgroundTables {
            sender: Some(sender),
            batch: Vec::with_capacity(BATCH),
            worker,
        })
    }

    /// Hands `message` on; false once decoding has failed (reading can stop: [`Self::finish`]
    /// says why).
    pub fn push(&mut self, message: Message<'static>) -> bool {
        self.batch.push(message);
        self.batch.len() < BATCH || self.send()
    }

    fn send(&mut self) -> bool {
        let batch = std::mem::replace(&mut self.batch, Vec::with_capacity(BATCH));
        self.sender.as_ref().is_some_and(|s| s.send(batch).is_ok())
    }

    /// The tables, once every message handed on is decoded; or the first that did not decode.
    pub fn finish(mut self) -> Result<Vec<(Topic, Table)>, TableError> {
        self.send();
        // The thread ends when the channel closes.
        self.sender = None;
        match self.worker.join() {
            Ok(tables) => tables.map(Tables::finish),
            Err(panic) => std::panic::resume_unwind(panic),
        }
    }
}

/// One table being filled: its columns by name, each one value per row so far.
#[derive(Debug, Default)]
struct TableBuilder {
    rows: usize,
    names: Vec<String>,
    columns: Vec<Cells>,
    index: HashMap<String, usize>,
    /// The column the row before put its n-th field in: rows of a channel mostly repeat their
    /// keys in order, so a key is compared with one name instead of hashed.
    hints: Vec<usize>,
    /// The fields of the row being decoded so far.
    fields: usize,
}

impl TableBuilder {
    /// Decodes one message into a row of `topic`'s shape.
    fn row(
        &mut self,
        topic: Topic,
        log_time: u64,
        sequence: u32,
        data: &[u8],
    ) -> Result<(), String> {
        // One UTF-8 check of the whole message, not one per string.
        let text = std::str::from_utf8(data).map_err(|e| format!("it is not UTF-8: {e}"))?;
        let mut json = serde_json::Deserializer::from_str(text);
        match topic {
            Topic::Transition => Row::<Transition>::new(self).deserialize(&mut json),
            Topic::Episode | Topic::Evaluation => Row::<Plain>::new(self).deserialize(&mut json),
            Topic::Feedback | Topic::Camera => Map::deserialize(&mut json).and_then(|object| {
                let shaped = match topic {
                    Topic::Feedback => self.feedback_row(object),
                    _ => self.camera_row(object, sequence),
                };
                shaped.map_err(serde_json::Error::custom)
            }),
        }
        .and_then(|()| json.end())
        .map_err(|e| e.to_string())?;
        self.column("log_time")?.push_u64(log_time);
        self.end_row();
        Ok(())
    }

    /// The event's fields and its signal's (which win), as `{**event, **signal}`.
    fn feedback_row(&mut self, mut event: Map<String, Value>) -> Result<(), String> {
        let Some(Value::Object(signal)) = event.remove("signal") else {
            return Err("its signal is missing or not an object".into());
        };
        let event = event.iter().filter(|(k, _)| !signal.contains_key(*k));
        for (key, value) in event.chain(&signal) {
            if key != "log_time" {
                self.column(key)?
                    .push_from(value)
                    .map_err(|e| e.to_string())?;
            }
        }
        Ok(())
    }

    /// A `foxglove.RawImage`'s size and encoding, and its pixels as an image.
    fn camera_row(&mut self, image: Map<String, Value>, sequence: u32) -> Result<(), String> {
        let field = |key: &str| image.get(key).ok_or(format!("it has no {key}"));
        let size = |key: &str| {
            field(key)?
                .as_u64()
                .map(|n| n as usize)
                .ok_or(format!("its {key} is not a size"))
        };
        let text = field("data")?.as_str().ok_or("its data is not a string")?;
        let pixels = base64_decode(text)?;
        let (width, height) = (size("width")?, size("height")?);
        let channels = size("step")? / width.max(1);
        let shape = if pixels.is_empty() {
            vec![0]
        } else if width * height * channels == pixels.len() {
            vec![height, width, channels]
        } else {
            return Err(format!(
                "{} bytes of pixels are not {height} × {width} × {channels}",
                pixels.len()
            ));
        };
        self.column("sequence")?.push_int(sequence.into());
        for key in ["width", "height", "encoding"] {
            self.column(key)?
                .push_from(field(key)?)
                .map_err(|e| e.to_string())?;
        }
        self.column("image")?.push_image(Image { pixels, shape });
        Ok(())
    }

    /// The column `name` of the row being decoded, created (with a gap for every row before)
    /// if it is new. A field a row gives twice is an error.
    fn column(&mut self, name: &str) -> Result<&mut Cells, String> {
        let at = self.fields;
        self.fields += 1;
        let hinted = self.hints.get(at).copied();
        let i = match hinted.filter(|&i| self.names[i] == name) {
            Some(i) => i,
            None => {
                let i = match self.index.get(name) {
                    Some(&i) => i,
                    None => self.add_column(name),
                };
                match self.hints.get_mut(at) {
                    Some(hint) => *hint = i,
                    None => self.hints.push(i),
                }
                i
            }
        };
        let cells = &mut self.columns[i];
        if cells.len() > self.rows {
            return Err(format!("it gives {name} twice"));
        }
        Ok(cells)
    }

    fn add_column(&mut self, name: &str) -> usize {
        let mut cells = Cells::default();
        for _ in 0..self.rows {
            cells.push_missing();
        }
        self.names.push(name.to_owned());
        self.columns.push(cells);
        self.index.insert(name.to_owned(), self.columns.len() - 1);
        self.columns.len() - 1
    }

    /// Ends the row: a column it gave nothing has a gap there.
    fn end_row(&mut self) {
        self.rows += 1;
        self.fields = 0;
        for cells in &mut self.columns {
            if cells.len() < self.rows {
                cells.push_missing();
            }
        }
    }

    fn finish(self) -> Table {
        let columns = self.columns.into_iter().map(Cells::into_column);
        Table {
            rows: self.rows,
            columns: self.names.into_iter().zip(columns).collect(),
        }
    }
}

/// The fields of a transition the row makes itself: the JSON's own would be overwritten.
const TRANSITION_OWN: [&str; 5] = [
    "feedback_kind",
    "feedback_source",
    "feedback_h",
    "feedback_action",
    "log_time",
];

/// The fields of the applied feedback a transition row shows, and their columns.
const FEEDBACK_FIELDS: [(&str, &str); 4] = [
    ("kind", "feedback_kind"),
    ("source", "feedback_source"),
    ("h", "feedback_h"),
    ("action", "feedback_action"),
];

/// A row's shape: what a field of the message's JSON object becomes.
trait Shape {
    /// Decodes the value of `key` into the row; false for a field the shape leaves to the
    /// columns as it is.
    fn field<'de, A: MapAccess<'de>>(
        table: &mut TableBuilder,
        key: &str,
        map: &mut A,
    ) -> Result<bool, A::Error>;

    /// Fields the row must have had (checked when it ends).
    const REQUIRED: &'static [&'static str];
}

/// The episode and evaluation summaries: every field as it is.
struct Plain;

impl Shape for Plain {
    fn field<'de, A: MapAccess<'de>>(
        _: &mut TableBuilder,
        key: &str,
        map: &mut A,
    ) -> Result<bool, A::Error> {
        let own = key == "log_time";
        if own {
            map.next_value::<IgnoredAny>()?;
        }
        Ok(own)
    }

    const REQUIRED: &'static [&'static str] = &[];
}

/// A transition: `feedback` and `info` split into columns.
struct Transition;

impl Shape for Transition {
    fn field<'de, A: MapAccess<'de>>(
        table: &mut TableBuilder,
        key: &str,
        map: &mut A,
    ) -> Result<bool, A::Error> {
        match key {
            "feedback" => map.next_value_seed(Feedback(table))?,
            "info" => map.next_value_seed(Info(table))?,
            key if TRANSITION_OWN.contains(&key) => {
                map.next_value::<IgnoredAny>()?;
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    const REQUIRED: &'static [&'static str] = &["feedback", "info"];
}

/// Decodes one message's JSON object into a row of shape `S`.
struct Row<'a, S> {
    table: &'a mut TableBuilder,
    shape: std::marker::PhantomData<S>,
}

impl<'a, S> Row<'a, S> {
    fn new(table: &'a mut TableBuilder) -> Self {
        Row {
            table,
            shape: std::marker::PhantomData,
        }
    }
}

impl<'de, S: Shape> DeserializeSeed<'de> for Row<'_, S> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_map(self)
    }
}

impl<'de, S: Shape> Visitor<'de> for Row<'_, S> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON object")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let table = self.table;
        let mut required = vec![false; S::REQUIRED.len()];
        while let Some(Key(key)) = map.next_key()? {
            if let Some(i) = S::REQUIRED.iter().position(|r| *r == key) {
                required[i] = true;
            }
            if !S::field(table, &key, &mut map)? {
                let cells = table.column(&key).map_err(A::Error::custom)?;
                map.next_value_seed(Push(cells))?;
            }
        }
        match S::REQUIRED.iter().zip(required).find(|(_, seen)| !seen) {
            Some((missing, _)) => Err(A::Error::custom(format!("it has no {missing}"))),
            None => Ok(()),
        }
    }
}

/// A transition's applied feedback (null, or an object) as its `feedback_<field>` columns.
struct Feedback<'a>(&'a mut TableBuilder);

impl Feedback<'_> {
    fn nulls_but(self, given: [bool; 4]) -> Result<(), String> {
        for ((_, column), given) in FEEDBACK_FIELDS.into_iter().zip(given) {
            if !given {
                self.0.column(column)?.push_null();
            }
        }
        Ok(())
    }
}

impl<'de> DeserializeSeed<'de> for Feedback<'_> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Feedback<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("null or a feedback object")
    }

    fn visit_unit<E: de::Error>(self) -> Result<(), E> {
        self.nulls_but([false; 4]).map_err(E::custom)
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut given = [false; 4];
        while let Some(Key(key)) = map.next_key()? {
            let Some(i) = FEEDBACK_FIELDS.iter().position(|(f, _)| *f == key) else {
                map.next_value::<IgnoredAny>()?;
                continue;
            };
            given[i] = true;
            let cells = self
                .0
                .column(FEEDBACK_FIELDS[i].1)
                .map_err(A::Error::custom)?;
            map.next_value_seed(Push(cells))?;
        }
        self.nulls_but(given).map_err(A::Error::custom)
    }
}

/// A transition's `info` object as one float column per key, `info.<key>`.
struct Info<'a>(&'a mut TableBuilder);

impl<'de> DeserializeSeed<'de> for Info<'_> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for Info<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an object of numbers")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        while let Some(Key(key)) = map.next_key()? {
            let value = match map.next_value()? {
                Value::Number(n) => n.as_f64(),
                Value::Bool(b) => Some(f64::from(u8::from(b))),
                _ => None,
            };
            let value =
                value.ok_or_else(|| A::Error::custom(format!("info.{key} is not a number")))?;
            let cells = self
                .0
                .column(&format!("info.{key}"))
                .map_err(A::Error::custom)?;
            cells.push_float(value);
        }
        Ok(())
    }
}

/// True if the transition `data` is an episode's first (its `step` is 0), read no further
/// than that field; one without a step (or whose JSON breaks before it) is decoded whole,
/// which reports a broken one.
fn starts_episode(data: &[u8]) -> bool {
    let mut step = None;
    // The probe stops the parser at the step with an error: the rest is not read.
    let _ = StepProbe(&mut step).deserialize(&mut serde_json::Deserializer::from_slice(data));
    step.is_none_or(|s| s == 0.0)
}

/// Reads a JSON object's fields up to `step`, which it notes.
struct StepProbe<'a>(&'a mut Option<f64>);

impl<'de> DeserializeSeed<'de> for StepProbe<'_> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for StepProbe<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON object")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        while let Some(Key(key)) = map.next_key()? {
            if key == "step" {
                let step: Value = map.next_value()?;
                *self.0 = Some(step.as_f64().unwrap_or(f64::NAN));
                return Err(A::Error::custom("stopped at the step"));
            }
            map.next_value::<IgnoredAny>()?;
        }
        Ok(())
    }
}

/// An object's key, borrowed from the message where it has no escapes.
struct Key<'de>(Cow<'de, str>);

impl<'de> Deserialize<'de> for Key<'de> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct KeyVisitor;
        impl<'de> Visitor<'de> for KeyVisitor {
            type Value = Key<'de>;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a key")
            }

            fn visit_borrowed_str<E>(self, s: &'de str) -> Result<Key<'de>, E> {
                Ok(Key(Cow::Borrowed(s)))
            }

            fn visit_str<E>(self, s: &str) -> Result<Key<'de>, E> {
                Ok(Key(Cow::Owned(s.to_owned())))
            }
        }
        deserializer.deserialize_str(KeyVisitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::{collections::BTreeMap, sync::Arc};

    use crate::log::columns::Cell;
    use mcap::Channel;

    fn message(topic: Topic, sequence: u32, json: &str) -> Message<'static> {
        let channel = Channel {
            id: topic.index() as u16,
            topic: topic.name().into(),
            schema: None,
            message_encoding: "json".into(),
            metadata: BTreeMap::new(),
        };
        Message {
            channel: Arc::new(channel),
            sequence,
            log_time: 1000 + u64::from(sequence),
            publish_time: 0,
            data: json.as_bytes().to_vec().into(),
        }
    }

    fn table(topic: Topic, rows: TransitionRows, messages: &[&str]) -> Result<Table, TableError> {
        let mut tables = Tables::new([topic], rows);
        for (i, json) in messages.iter().enumerate() {
            tables.push(&message(topic, i as u32, json))?;
        }
        let (found, table) = tables.finish().pop().unwrap();
        assert_eq!(found, topic);
        Ok(table)
    }

    fn names(table: &Table) -> Vec<&str> {
        table.columns.iter().map(|(n, _)| n.as_str()).collect()
    }

    fn get<'a>(table: &'a Table, name: &str) -> &'a Column {
        &table.columns.iter().find(|(n, _)| n == name).unwrap().1
    }

    const STEP: &str = r#"{"run":"r","episode":0,"step":STEP,"phase":"train","obs":[0.5],
        "feedback":FEEDBACK,"reward":1.0,"info":INFO}"#;

    fn transition(step: u32, feedback: &str, info: &str) -> String {
        STEP.replace("STEP", &step.to_string())
            .replace("FEEDBACK", feedback)
            .replace("INFO", info)
    }

    #[test]
    fn a_transition_splits_its_feedback_and_info_into_columns() {
        let rows = [
            transition(0, "null", "{}"),
            transition(
                1,
                r#"{"kind":"action_correction","h":[1.0],"source":"scripted"}"#,
                r#"{"d":2}"#,
            ),
        ];
        let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
        let t = table(Topic::Transition, TransitionRows::All, &rows).unwrap();
        assert_eq!(t.rows, 2);
        for name in [
            "feedback_kind",
            "feedback_source",
            "feedback_h",
            "feedback_action",
            "info.d",
        ] {
            assert!(names(&t).contains(&name), "{name} in {:?}", names(&t));
        }
        assert!(!names(&t).contains(&"feedback") && !names(&t).contains(&"info"));
        // The step without feedback has nulls there, the action correction no action.
        let Column::Cells(action) = get(&t, "feedback_action") else {
            panic!()
        };
        assert_eq!(
            action.reader().collect::<Vec<_>>(),
            [Cell::Null, Cell::Null]
        );
        // info: a float per key, NaN where a step has none.
        let Column::Float(d) = get(&t, "info.d") else {
            panic!()
        };
        assert!(d[0].is_nan() && d[1] == 2.0);
        assert!(matches!(get(&t, "log_time"), Column::Int(v) if v == &[1000, 1001]));
        assert!(matches!(get(&t, "step"), Column::Int(v) if v == &[0, 1]));
    }

    #[test]
    fn episode_starts_keeps_only_the_first_step_of_each_episode() {
        let rows: Vec<String> = [0, 1, 2, 0, 1].map(|s| transition(s, "null", "{}")).into();
        let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
        let t = table(Topic::Transition, TransitionRows::EpisodeStarts, &rows).unwrap();
        assert_eq!(t.rows, 2);
        // The messages kept are the first and fourth.
        assert!(matches!(get(&t, "log_time"), Column::Int(v) if v == &[1000, 1003]));
    }

    #[test]
    fn a_feedback_event_shows_its_signal_beside_its_own_fields() {
        let t = table(Topic::Feedback, TransitionRows::All, &[
            r#"{"run":"r","arrival_ns":5,"source":"keyboard","signal":{"kind":"key","key":"left","event":"press"}}"#,
            r#"{"run":"r","arrival_ns":6,"source":"scripted","signal":{"kind":"correction","step":1,"h":[1.0]}}"#,
        ])
        .unwrap();
        assert_eq!(t.rows, 2);
        assert!(matches!(get(&t, "step"), Column::Float(v) if v[0].is_nan() && v[1] == 1.0));
        let Column::Cells(key) = get(&t, "key") else {
            panic!()
        };
        assert_eq!(
            key.reader().collect::<Vec<_>>(),
            [Cell::Str("left"), Cell::Missing]
        );
        assert!(!names(&t).contains(&"signal"));
    }

    #[test]
    fn a_camera_image_is_decoded_into_its_pixels() {
        let data = crate::log::base64(&[1, 2, 3, 4, 5, 6]);
        let json = format!(
            r#"{{"timestamp":{{"sec":0,"nsec":0}},"frame_id":"camera","width":2,"height":1,"encoding":"rgb8","step":6,"data":"{data}"}}"#
        );
        let t = table(Topic::Camera, TransitionRows::All, &[&json]).unwrap();
        assert_eq!(
            names(&t),
            [
                "sequence", "width", "height", "encoding", "image", "log_time"
            ]
        );
        let Column::Cells(image) = get(&t, "image") else {
            panic!()
        };
        let Some(Cell::Image(image)) = image.reader().next() else {
            panic!()
        };
        assert_eq!(
            (image.pixels.as_slice(), image.shape.as_slice()),
            (&[1, 2, 3, 4, 5, 6][..], &[1, 2, 3][..])
        );
        let wrong = json.replace(r#""height":1"#, r#""height":2"#);
        let e = table(Topic::Camera, TransitionRows::All, &[&wrong]).unwrap_err();
        assert!(
            e.to_string()
                .contains("6 bytes of pixels are not 2 × 2 × 3"),
            "{e}"
        );
    }

    #[test]
    fn a_message_that_does_not_decode_is_named() {
        let no_info = STEP
            .replace("STEP", "0")
            .replace("FEEDBACK", "null")
            .replace(r#","info":INFO"#, "");
        let twice =
            transition(0, "null", "{}").replace(r#""reward":1.0"#, r#""reward":1.0,"reward":2.0"#);
        for (json, reason) in [
            (no_info.as_str(), "it has no info"),
            (twice.as_str(), "it gives reward twice"),
            ("[1]", "expected a JSON object"),
            ("{\"run\":", "EOF"),
        ] {
            let e = table(Topic::Transition, TransitionRows::All, &[json]).unwrap_err();
            assert!(
                e.to_string().starts_with("message 0 on /iil/transition: "),
                "{e}"
            );
            assert!(e.reason.contains(reason), "{e}");
        }
    }

    #[test]
    fn only_the_selected_channels_are_decoded() {
        let mut tables = Tables::new([Topic::Episode], TransitionRows::All);
        // Not JSON at all: skipped, as the channel is not selected.
        tables
            .push(&message(Topic::Transition, 0, "garbage"))
            .unwrap();
        tables
            .push(&message(Topic::Episode, 0, r#"{"return":1.0}"#))
            .unwrap();
        let tables = tables.finish();
        assert_eq!(tables.len(), 1);
        assert_eq!((tables[0].0, tables[0].1.rows), (Topic::Episode, 1));
    }

    #[test]
    fn background_tables_are_the_tables() {
        let rows: Vec<String> = (0..3000).map(|s| transition(s % 7, "null", "{}")).collect();
        let mut background =
            BackgroundTables::spawn(Tables::new(Topic::ALL, TransitionRows::All)).unwrap();
        for (i, json) in rows.iter().enumerate() {
            assert!(background.push(message(Topic::Transition, i as u32, json)));
        }
        let tables = background.finish().unwrap();
        let t = &tables[Topic::Transition.index()].1;
        assert_eq!(t.rows, 3000);
        let mut failing =
            BackgroundTables::spawn(Tables::new(Topic::ALL, TransitionRows::All)).unwrap();
        failing.push(message(Topic::Episode, 7, "not json"));
        let e = failing.finish().unwrap_err();
        assert_eq!((e.topic, e.sequence), ("/iil/episode", 7));
    }
}
