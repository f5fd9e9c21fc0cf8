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
//! [`BackgroundTables`](super::BackgroundTables)), straight into the columns: no JSON value
//! is built but the few objects that stay whole. Only the selected channels are decoded, and
//! [`TransitionRows::EpisodeStarts`] keeps only each episode's first transition, reading the
//! others no further than their `step` field.

use std::collections::HashMap;

use mcap::Message;

use super::Topic;
use super::columns::{Cells, Column};
use super::rows::{self, starts_episode};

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

/// One table being filled: its columns by name, each one value per row so far.
#[derive(Debug, Default)]
pub(super) struct TableBuilder {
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
    /// Decodes one message into a row of `topic`'s shape ([`rows`](super::rows)), with its
    /// `log_time`.
    fn row(
        &mut self,
        topic: Topic,
        log_time: u64,
        sequence: u32,
        data: &[u8],
    ) -> Result<(), String> {
        rows::decode(self, topic, sequence, data)?;
        self.column("log_time")?.push_u64(log_time);
        self.end_row();
        Ok(())
    }

    /// The column `name` of the row being decoded, created (with a gap for every row before)
    /// if it is new. A field a row gives twice is an error.
    pub(super) fn column(&mut self, name: &str) -> Result<&mut Cells, String> {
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

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use std::{collections::BTreeMap, sync::Arc};

    use crate::log::columns::Cell;
    use mcap::Channel;

    /// A message of `topic` holding `json`.
    pub(in crate::log) fn message(topic: Topic, sequence: u32, json: &str) -> Message<'static> {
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

    /// A transition's JSON at `step` with this feedback and info.
    pub(in crate::log) fn transition(step: u32, feedback: &str, info: &str) -> String {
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
}
