//! Steps per second of every registered env under a seeded random policy (resets included
//! when an episode ends): `cargo bench -p iil-envs --bench env_steps`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use iil_envs::{Options, REGISTRY, make, sample_action};
use rand::SeedableRng;
use rand_pcg::Pcg64;

fn env_steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("env_steps");
    group.throughput(Throughput::Elements(1));
    for registration in REGISTRY {
        let mut env = make(registration.id, &Options::new()).expect("a registered id");
        let space = env.spec().action_space.clone();
        let mut rng = Pcg64::seed_from_u64(0);
        env.reset(Some(0), None).expect("reset");
        group.bench_function(registration.id, |b| {
            b.iter(|| {
                let action = sample_action(&space, &mut rng).expect("an action space");
                let step = env.step(&action).expect("a valid action");
                if step.done() {
                    env.reset(None, None).expect("reset");
                }
                step.reward
            })
        });
    }
    group.finish();
}

criterion_group!(benches, env_steps);
criterion_main!(benches);
