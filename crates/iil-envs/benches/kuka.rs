//! KukaReach speed: one 64×64 camera frame, and one full env step (IK + physics + frame).
//! Goals: ≥ 1000 frames/s and ≥ 500 steps/s on one core.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use iil_envs::Env;
use iil_envs::kuka::{KukaObservation, KukaReach, KukaReachOptions};

fn render(c: &mut Criterion) {
    let mut env = KukaReach::new(false, KukaReachOptions::default()).unwrap();
    env.reset(Some(0), None).unwrap();
    let mut group = c.benchmark_group("kuka");
    group.throughput(Throughput::Elements(1));
    group.bench_function("render_64x64", |b| b.iter(|| env.render()));
    group.bench_function("render_64x64_one_pass", |b| {
        b.iter(|| env.render_one_pass())
    });
    group.bench_function("env_step_image_64x64", |b| {
        b.iter(|| {
            let action = env.expert();
            if env.step(&action).unwrap().done() {
                env.reset(None, None).unwrap();
            }
        })
    });
    let vector = KukaReachOptions {
        observation: KukaObservation::Vector,
        ..KukaReachOptions::default()
    };
    let mut env = KukaReach::new(false, vector).unwrap();
    env.reset(Some(0), None).unwrap();
    group.bench_function("env_step_vector", |b| {
        b.iter(|| {
            let action = env.expert();
            if env.step(&action).unwrap().done() {
                env.reset(None, None).unwrap();
            }
        })
    });
    group.finish();
}

criterion_group!(benches, render);
criterion_main!(benches);
