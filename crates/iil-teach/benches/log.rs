//! The cost of logging one CartPole transition (JSON encoding, zstd chunk, policy checks).

use std::{hint::black_box, path::Path};

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use iil_teach::log::{ChunkPolicy, RunLog};

#[path = "../tests/common/mod.rs"]
mod common;

const STEPS: u64 = 200;

fn log_transitions(c: &mut Criterion) {
    // Bytes per transition of a whole 50-episode run (all channels, summary and footer).
    let mut log = RunLog::new(
        Vec::new(),
        Path::new("bench.mcap"),
        &common::info(),
        ChunkPolicy::default(),
    )
    .unwrap();
    let written = common::write_run(&mut log, 1, 50, STEPS, |_, _| {}).unwrap();
    let bytes = log.finish().unwrap().len();
    println!(
        "log: {} transitions, {bytes} bytes, {:.1} bytes per transition",
        written.len(),
        bytes as f64 / written.len() as f64
    );

    let mut g = common::Gen(2);
    let mut state = [0.0f32; 4];
    let transitions: Vec<_> = (0..STEPS)
        .map(|s| common::transition(&mut g, &mut state, 0, s, s + 1 == STEPS))
        .collect();
    let mut group = c.benchmark_group("log");
    group.throughput(Throughput::Elements(STEPS));
    group.bench_function("cartpole_episode_200_transitions", |b| {
        b.iter_batched_ref(
            || {
                RunLog::new(
                    Vec::with_capacity(1 << 20),
                    Path::new("bench.mcap"),
                    &common::info(),
                    ChunkPolicy::default(),
                )
                .unwrap()
            },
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
    group.finish();
}

criterion_group!(benches, log_transitions);
criterion_main!(benches);
