//! The realtime clock's tick jitter (how late each tick wakes after its deadline), measured
//! over a teaching session served at 50 Hz (`serve --hz 50`: CartPole-v0, D-COACH, a client
//! that only watches, as a person who gives no feedback), read back from the log's
//! `iil.clock` records, and over the bare [`Ticker`] loop:
//!
//! ```text
//! cargo run --release -p iil-teach --example tick_jitter -- [SECONDS] [HZ] [RT_PRIORITY]
//! ```
//!
//! With RT_PRIORITY (1-99) both run under SCHED_FIFO at that priority, as
//! `serve --rt-priority` does. Prints p50 / p99 / max jitter; the goal is p99 < 1 ms at 50 Hz.

use std::io::{BufRead, BufReader};
use std::os::unix::net::UnixStream;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use anyhow::Context;
use iil_teach::daemon::{self, ServeOptions, Transport};
use iil_teach::log::{Item, scan};
use iil_teach::protocol::Clock;
use iil_teach::run_config::RunConfig;
use iil_teach::session::{Ticker, realtime_priority};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let seconds: f64 = args
        .next()
        .map_or(Ok(20.0), |s| s.parse())
        .context("SECONDS")?;
    let hz: f64 = args.next().map_or(Ok(50.0), |s| s.parse()).context("HZ")?;
    let priority: Option<i32> = args
        .next()
        .map(|s| s.parse())
        .transpose()
        .context("RT_PRIORITY")?;
    if let Some(p) = priority {
        realtime_priority(p).with_context(|| format!("SCHED_FIFO at priority {p}"))?;
    }
    let policy = priority.map_or("SCHED_OTHER".to_string(), |p| format!("SCHED_FIFO {p}"));

    // The bare ticker: sleep-then-spin to each deadline.
    let mut ticker = Ticker::new(hz);
    let ticks = (seconds * hz / 2.0).max(1.0) as u64;
    for _ in 0..ticks {
        ticker.wait();
    }
    let s = ticker.take_stats();
    println!(
        "ticker   {hz} Hz, {policy}, {} ticks: jitter p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs, {} missed",
        s.ticks,
        s.p50_ns as f64 / 1e3,
        s.p99_ns as f64 / 1e3,
        s.max_ns as f64 / 1e3,
        s.missed
    );

    // A served session for the other half of the time.
    let dir = std::env::temp_dir().join(format!("iil-tick-jitter-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let mut config = RunConfig::from_toml("episodes = 1000\neval_episodes = 1\ntest_episodes = 0")?;
    config.out_dir = dir.clone();
    let run = config.resolve()?;
    let log = run.log_path.clone();
    let socket = dir.join("jitter.sock");
    let stop = Arc::new(AtomicBool::new(false));
    let options = ServeOptions {
        transport: Transport::Socket(socket.clone()),
        clock: Clock::Realtime { hz },
        resume: None,
        watch: Vec::new(),
    };
    let daemon = std::thread::spawn({
        let stop = Arc::clone(&stop);
        move || daemon::serve(run, &options, stop)
    });
    while !socket.exists() {
        std::thread::sleep(Duration::from_millis(5));
    }
    let stream = UnixStream::connect(&socket)?;
    let (mut writer, reader) = (stream.try_clone()?, BufReader::new(stream));
    let start = Instant::now();
    let mut shut = false;
    for line in reader.lines() {
        line?;
        if !shut && start.elapsed().as_secs_f64() > seconds / 2.0 {
            std::io::Write::write_all(&mut writer, b"{\"type\":\"shutdown\"}\n")?;
            shut = true;
        }
    }
    daemon
        .join()
        .map_err(|_| anyhow::anyhow!("the daemon panicked"))??;

    let (mut ticks, mut missed, mut p99s, mut max) = (0u64, 0u64, Vec::new(), 0u64);
    scan(std::fs::File::open(&log)?, |item| {
        if let Item::Metadata(m) = item
            && m.name == "iil.clock"
        {
            let get = |k: &str| m.metadata[k].parse::<u64>().unwrap_or(0);
            ticks += get("ticks");
            missed += get("missed");
            p99s.push(get("jitter_p99_ns"));
            max = max.max(get("jitter_max_ns"));
        }
        Ok(())
    })?;
    p99s.sort_unstable();
    let at =
        |q: f64| p99s.get(((q * p99s.len() as f64) as usize).min(p99s.len().saturating_sub(1)));
    println!(
        "session  {hz} Hz, {policy}, {ticks} ticks in {} episodes: per-episode p99 median {:.1} µs, worst {:.1} µs; max {:.1} µs, {missed} missed",
        p99s.len(),
        at(0.5).copied().unwrap_or(0) as f64 / 1e3,
        p99s.last().copied().unwrap_or(0) as f64 / 1e3,
        max as f64 / 1e3
    );
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}
