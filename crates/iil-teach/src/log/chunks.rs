//! When the log closes its current chunk, so that a writer that dies loses little.

use std::time::Duration;

/// The chunk-closing policy: a chunk is closed at every episode end, and as soon as it holds
/// messages spanning `max_age` of log time (so with the realtime clock, whose log time is wall
/// time, at least once per `max_age`; in lockstep, whose log time is simulated, once per
/// `max_age` of simulated time, which keeps lockstep files byte-identical run to run).
/// A closed chunk is on disk: it survives a hard kill of the writer.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct ChunkPolicy {
    max_age_ns: u64,
    /// The log time of the first message in the open chunk.
    opened_at: Option<u64>,
}

impl ChunkPolicy {
    /// Close at episode ends and once the open chunk spans `max_age`.
    pub fn new(max_age: Duration) -> Self {
        ChunkPolicy {
            max_age_ns: max_age.as_nanos().min(u64::MAX as u128) as u64,
            opened_at: None,
        }
    }

    /// The longest log-time span of a chunk.
    pub fn max_age(&self) -> Duration {
        Duration::from_nanos(self.max_age_ns)
    }

    /// Notes a message written at `log_time`; true if the chunk must be closed now.
    pub fn written(&mut self, log_time: u64) -> bool {
        let opened = *self.opened_at.get_or_insert(log_time);
        self.due(log_time, opened)
    }

    /// True if the open chunk is older than `max_age` at `now` (for an idle writer).
    pub fn due_at(&self, now: u64) -> bool {
        self.opened_at.is_some_and(|opened| self.due(now, opened))
    }

    /// The chunk was closed.
    pub fn closed(&mut self) {
        self.opened_at = None;
    }

    fn due(&self, now: u64, opened: u64) -> bool {
        now.saturating_sub(opened) >= self.max_age_ns
    }
}

impl Default for ChunkPolicy {
    /// Once a second (`docs/mcap.md`, "Layout").
    fn default() -> Self {
        ChunkPolicy::new(Duration::from_secs(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closes_once_the_chunk_spans_max_age() {
        let mut p = ChunkPolicy::new(Duration::from_millis(100));
        let ms = 1_000_000;
        assert!(!p.written(5 * ms));
        assert!(!p.written(50 * ms));
        assert!(!p.due_at(104 * ms));
        assert!(p.due_at(105 * ms));
        assert!(p.written(105 * ms));
        p.closed();
        assert!(!p.due_at(10_000 * ms), "an empty chunk is never due");
        assert!(!p.written(200 * ms));
        assert!(p.written(300 * ms));
    }
}
