//! Lander speed under Gymnasium's heuristic: flight, touchdown and the multibody legs standing
//! in contact until the rest rule ends the episode (resets included):
//! `cargo bench -p iil-envs --bench lander`. The random policy is in `env_steps`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use iil_envs::{Env, LanderOptions, LunarLander};

fn expert_steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("lander_expert");
    group.throughput(Throughput::Elements(1));
    for (id, continuous) in [
        ("LunarLander-v3", false),
        ("LunarLanderContinuous-v3", true),
    ] {
        let mut env =
            LunarLander::new(continuous, LanderOptions::default()).expect("default options");
        env.reset(Some(0), None).expect("reset");
        group.bench_function(id, |b| {
            b.iter(|| {
                let action = env.expert();
                let step = env.step(&action).expect("the expert's action");
                if step.done() {
                    env.reset(None, None).expect("reset");
                }
                step.reward
            })
        });
    }
    group.finish();
}

criterion_group!(benches, expert_steps);
criterion_main!(benches);
