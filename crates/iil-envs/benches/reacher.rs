//! Steps per second of `Reacher-v5` with random actions (compare with Gymnasium's MuJoCo
//! `Reacher-v5` through `benchmarks/`).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use iil_envs::{Action, Options, make};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

fn reacher_steps(c: &mut Criterion) {
    let mut env = make("Reacher-v5", &Options::new()).unwrap();
    env.reset(Some(0), None).unwrap();
    let mut rng = Pcg64::seed_from_u64(0);
    let mut group = c.benchmark_group("Reacher-v5");
    group.throughput(Throughput::Elements(1));
    group.bench_function("step (random actions)", |b| {
        b.iter(|| {
            let a = Action::Continuous(vec![
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ]);
            let step = env.step(&a).unwrap();
            if step.done() {
                env.reset(None, None).unwrap();
            }
        })
    });
    group.finish();
}

criterion_group!(benches, reacher_steps);
criterion_main!(benches);
