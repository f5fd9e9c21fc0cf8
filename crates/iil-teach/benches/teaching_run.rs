//! A full CartPole-v0 D-COACH run as the README's `iil-teach run` does it: 50 training
//! episodes, each followed by 9 evaluation episodes, logged to MCAP in memory (goal < 1 s).

use criterion::{Criterion, criterion_group, criterion_main};
use iil_teach::run_config::RunConfig;
use iil_teach::session::Session;

fn full_run(c: &mut Criterion) {
    let config = RunConfig::from_toml("test_episodes = 0")
        .unwrap()
        .resolve()
        .unwrap();
    let mut group = c.benchmark_group("teaching_run");
    group.sample_size(10);
    group.bench_function("cartpole_dcoach_50x9_logged", |b| {
        b.iter(|| {
            let path = config.log_path.clone();
            let session = Session::scripted(config.clone(), Vec::new(), &path).unwrap();
            let (summary, bytes) = session.run().unwrap();
            assert!(summary.solved_at.is_some());
            bytes.len()
        })
    });
    group.finish();
}

criterion_group!(benches, full_run);
criterion_main!(benches);
