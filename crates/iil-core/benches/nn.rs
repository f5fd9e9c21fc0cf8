//! Network speed (goals from `docs/algorithms.md`, "Speed goals"): CNN 64×64×3 → 6 forward ≤ 200 µs
//! and a training step on a batch of 32 ≤ 10 ms; the D-COACH feedback step's learning on 4-16-16-2
//! ≤ 5 µs.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

#[path = "support/workloads.rs"]
mod workloads;
use workloads::{CnnWorkload, LayerWorkload, MlpWorkload};

fn mlp(c: &mut Criterion) {
    let mut w = MlpWorkload::warmed_up();
    c.bench_function("mlp_4_16_16_2/forward_1", |b| b.iter(|| w.forward_1()));
    c.bench_function("mlp_4_16_16_2/adam_fit_1", |b| {
        b.iter(|| black_box(w.fit_1()))
    });
    c.bench_function("mlp_4_16_16_2/adam_fit_32", |b| {
        b.iter(|| black_box(w.fit_32()))
    });
    c.bench_function("mlp_4_16_16_2/dcoach_feedback_step", |b| {
        b.iter(|| black_box(w.feedback_step()))
    });
}

fn cnn(c: &mut Criterion) {
    let mut w = CnnWorkload::warmed_up();
    c.bench_function("cnn_kuka_64x64x3_6/forward_1", |b| b.iter(|| w.forward_1()));
    let mut group = c.benchmark_group("cnn_kuka_64x64x3_6");
    group.sample_size(20);
    group.bench_function("adam_train_step_32", |b| {
        b.iter(|| black_box(w.train_step_32()))
    });
    group.finish();
}

fn layers(c: &mut Criterion) {
    let mut soft_argmax = LayerWorkload::soft_argmax();
    c.bench_function("soft_argmax_16x16x32/forward_backward_32", |b| {
        b.iter(|| soft_argmax.forward_backward_32())
    });
    let mut coords = LayerWorkload::coord_channels();
    c.bench_function("coord_channels_64x64x3/forward_backward_32", |b| {
        b.iter(|| coords.forward_backward_32())
    });
}

criterion_group!(benches, mlp, cnn, layers);
criterion_main!(benches);
