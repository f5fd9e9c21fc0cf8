//! The realtime clock: the loop ticks at N Hz whatever the teacher does, and every tick's
//! jitter (how late it woke after its deadline) is measured.

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use super::Session;
use crate::contract::{Record, RunError, SessionEvent};
use crate::records::{Phase, TickStats};

/// Sleep until this long before a deadline, then spin to it: the OS timer wakes a sleeper
/// tens of µs to a few ms late on a loaded machine; a spinning thread that keeps its core is
/// not late (a yielding one may lose the core for a whole time slice).
const SPIN: Duration = Duration::from_micros(2000);

/// Paces a loop at a fixed rate.
#[derive(Debug)]
pub struct Ticker {
    period: Duration,
    start: Instant,
    /// Unix time of `start`, ns (realtime log times are wall time).
    epoch_ns: u64,
    next: Instant,
    /// Jitter of every tick since the last [`Ticker::take_stats`], ns.
    jitter: Vec<u64>,
    /// Ticks that woke more than a period late (the loop fell behind and was re-anchored).
    missed: u64,
    /// Steps ran unpaced since the last tick ([`Ticker::skip`]): the next tick is a period
    /// from its wait.
    skipped: bool,
}

impl Ticker {
    /// A ticker at `hz` (finite, > 0) whose first tick is one period from now.
    pub fn new(hz: f64) -> Self {
        let period = Duration::from_secs_f64(1.0 / hz);
        let start = Instant::now();
        let epoch_ns = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        Ticker {
            period,
            start,
            epoch_ns,
            next: start + period,
            jitter: Vec::new(),
            missed: 0,
            skipped: false,
        }
    }

    /// The tick period.
    pub fn period(&self) -> Duration {
        self.period
    }

    /// When the ticker started.
    pub fn start(&self) -> Instant {
        self.start
    }

    /// Waits for the next tick; returns the wall time (Unix ns) it woke at.
    pub fn wait(&mut self) -> u64 {
        if std::mem::take(&mut self.skipped) {
            self.restart();
        }
        let deadline = self.next;
        let now = Instant::now();
        if deadline > now + SPIN {
            std::thread::sleep(deadline - now - SPIN);
        }
        let mut woke = Instant::now();
        while woke < deadline {
            std::hint::spin_loop();
            woke = Instant::now();
        }
        let late = woke - deadline;
        self.jitter.push(late.as_nanos() as u64);
        self.next = deadline + self.period;
        if late > self.period {
            self.missed += 1;
            self.next = woke + self.period;
        }
        self.wall_ns(woke)
    }

    /// A step that is not paced goes now: returns the wall time (Unix ns); the next
    /// [`Ticker::wait`] ticks a period after it starts waiting.
    pub fn skip(&mut self) -> u64 {
        self.skipped = true;
        self.wall_ns(Instant::now())
    }

    /// The wall time (Unix ns) of `instant`.
    pub fn wall_ns(&self, instant: Instant) -> u64 {
        self.epoch_ns + instant.saturating_duration_since(self.start).as_nanos() as u64
    }

    /// Starts ticking again from now (after a pause: the time paused is no jitter).
    pub fn restart(&mut self) {
        self.next = Instant::now() + self.period;
    }

    /// The jitter of the ticks since the last call, and starts a new stretch.
    pub fn take_stats(&mut self) -> TickStats {
        let mut jitter = std::mem::take(&mut self.jitter);
        jitter.sort_unstable();
        let at = |q: f64| match jitter.len() {
            0 => 0,
            n => jitter[((q * n as f64).ceil() as usize).clamp(1, n) - 1],
        };
        let stats = TickStats {
            hz: 1.0 / self.period.as_secs_f64(),
            ticks: jitter.len() as u64,
            missed: self.missed,
            p50_ns: at(0.5),
            p99_ns: at(0.99),
            max_ns: jitter.last().copied().unwrap_or(0),
        };
        self.missed = 0;
        stats
    }
}

/// Runs the calling thread (and the threads it starts afterwards) under the `SCHED_FIFO`
/// real-time policy at `priority` (1–99): the kernel then wakes the realtime loop at its
/// deadline and lets no ordinary process take its core, however loaded the machine is.
/// Needs root or `CAP_SYS_NICE`; the error says which refusal it was.
pub fn realtime_priority(priority: i32) -> std::io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid sched_param that outlives the call; pid 0 is this thread.
    match unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } {
        0 => Ok(()),
        _ => Err(std::io::Error::last_os_error()),
    }
}

impl<R: Record> Session<R> {
    /// Realtime: a step of `phase` waits for the next tick when the phase is paced (training,
    /// and the phases watched), else goes at once; the log time becomes the wall time, and
    /// the observers hear of the tick (the log closes an idle chunk older than a second).
    pub(super) fn tick(&mut self, phase: Phase) -> Result<(), RunError> {
        let paced = phase == Phase::Train || self.watched.contains(&phase);
        if let Some(ticker) = &mut self.ticker {
            self.now_ns = if paced { ticker.wait() } else { ticker.skip() };
            self.notify(SessionEvent::Tick)?;
        }
        Ok(())
    }

    /// Realtime: the tick jitter since the last call (the episode's); lockstep: none.
    pub(super) fn take_tick_stats(&mut self) -> Option<TickStats> {
        self.ticker.as_mut().map(Ticker::take_stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_a_period_apart_and_measured() {
        let mut t = Ticker::new(200.0);
        let start = t.wall_ns(t.start());
        let mut last = start;
        for _ in 0..10 {
            last = t.wait();
        }
        // Ten ticks of 5 ms: the tenth wakes 50 ms after the start at the earliest.
        assert!(last - start >= 50_000_000, "{}", last - start);
        let stats = t.take_stats();
        assert_eq!(stats.ticks, 10);
        assert!(stats.p50_ns <= stats.p99_ns && stats.p99_ns <= stats.max_ns);
        assert_eq!(t.take_stats().ticks, 0);
    }

    #[test]
    fn realtime_priority_sets_fifo_or_says_why_not() {
        assert_eq!(
            realtime_priority(100).unwrap_err().kind(),
            std::io::ErrorKind::InvalidInput,
            "priority 100 is out of SCHED_FIFO's 1-99"
        );
        // In a thread of its own, so the test harness keeps its policy.
        let policy = std::thread::spawn(|| {
            realtime_priority(1).map(|()| unsafe { libc::sched_getscheduler(0) })
        })
        .join()
        .unwrap();
        match policy {
            Ok(p) => assert_eq!(p, libc::SCHED_FIFO),
            Err(e) => assert_eq!(e.kind(), std::io::ErrorKind::PermissionDenied, "{e}"),
        }
    }

    #[test]
    fn a_tick_after_skipped_steps_is_a_period_after_its_wait() {
        let mut t = Ticker::new(100.0);
        let first = t.wait();
        std::thread::sleep(Duration::from_millis(35));
        let skipped = t.skip();
        let next = t.wait();
        assert!(next - skipped >= 10_000_000, "{}", next - skipped);
        // The wait after the unpaced steps is no jitter and no missed tick.
        let stats = t.take_stats();
        assert_eq!((stats.ticks, stats.missed), (2, 0), "{stats:?}");
        assert!(stats.max_ns < 10_000_000, "{stats:?}");
        assert!(skipped - first >= 35_000_000);
    }

    #[test]
    fn a_stall_counts_as_missed_and_reanchors() {
        let mut t = Ticker::new(100.0);
        t.wait();
        std::thread::sleep(Duration::from_millis(35));
        let late = t.wait();
        let next = t.wait();
        // Re-anchored: the next tick is one period after the late one, not in the past.
        assert!(next - late >= 10_000_000, "{}", next - late);
        let stats = t.take_stats();
        assert_eq!(stats.ticks, 3);
        assert!(stats.missed >= 1, "{stats:?}");
        assert!(stats.max_ns >= 25_000_000, "{stats:?}");
    }
}
