//! The cost of logging one CartPole transition (JSON encoding, zstd chunk, policy checks), and
//! the bytes a run's log takes per transition.

use std::{hint::black_box, path::Path};

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use iil_teach::log::{ChunkPolicy, RunLog};

#[path = "../tests/common/mod.rs"]
mod common;

const STEPS: u64 = 200;

fn new_log() -> RunLog<Vec<u8>> {
    let out = Vec::with_capacity(1 << 20);
    RunLog::new(
        out,
        Path::new("bench.mcap"),
        &common::info(),
        ChunkPolicy::default(),
    )
    .unwrap()
}

/// CPU time of this process (user + system), from /proc/self/stat, in seconds.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Bytes per transition of a 50-episode run (all channels, summary and footer included), and
/// the CPU time per transition of a 2000-episode run (generating the records included), which
/// unlike criterion's wall time does not grow when other processes share the cores.
fn whole_runs() {
    let mut log = new_log();
    let written = common::write_run(&mut log, 1, 50, STEPS, |_, _| {}).unwrap();
    let bytes = log.finish().unwrap().len();
    let n = written.len() as f64;
    println!(
        "log: {n} transitions, {bytes} bytes, {:.1} bytes per transition",
        bytes as f64 / n
    );

    let mut log = new_log();
    let start = cpu_seconds();
    let written = common::write_run(&mut log, 1, 2000, STEPS, |_, _| {}).unwrap();
    log.finish().unwrap();
    if let (Some(start), Some(end)) = (start, cpu_seconds()) {
        let per = (end - start) * 1e6 / written.len() as f64;
        println!(
            "log: {per:.2} us of CPU per transition over {} transitions",
            written.len()
        );
    }
}

fn log_transitions(c: &mut Criterion) {
    whole_runs();
    let mut g = common::Gen(2);
    let mut state = [0.0f32; 4];
    let transitions: Vec<_> = (0..STEPS)
        .map(|s| common::transition(&mut g, &mut state, 0, s, s + 1 == STEPS))
        .collect();
    let mut group = c.benchmark_group("log");
    group.throughput(Throughput::Elements(STEPS));
    group.bench_function("cartpole_episode_200_transitions", |b| {
        b.iter_batched_ref(
            new_log,
            |log| {
                for (i, t) in transitions.iter().enumerate() {
                    log.transition(i as u64 * common::DT_NS, black_box(t))
                        .unwrap();
                }
                log.close_chunk().unwrap();
            },
            BatchSize::SmallInput,
        )
    });
    group.bench_function("json_only_200_transitions", |b| {
        let mut buf = Vec::with_capacity(1024);
        b.iter(|| {
            for t in &transitions {
                buf.clear();
                serde_json::to_writer(&mut buf, black_box(t)).unwrap();
            }
        })
    });
    group.finish();
}

criterion_group!(benches, log_transitions);
criterion_main!(benches);
