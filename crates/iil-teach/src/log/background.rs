//! Decoding a log's messages into tables on a thread of its own, beside the scan.

use std::{
    sync::mpsc::{SyncSender, sync_channel},
    thread::JoinHandle,
};

use mcap::Message;

use super::{Table, TableError, Tables, Topic};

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::TransitionRows;
    use crate::log::tables::tests::{message, transition};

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
