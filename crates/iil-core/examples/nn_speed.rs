//! Times the network workloads of `benches/nn.rs` and prints one JSON object of medians in
//! microseconds (read by `benchmarks/torch_nn.py`, which puts PyTorch beside them):
//! `wall_us` (elapsed time) and `cpu_us` (this thread's CPU time, `CLOCK_THREAD_CPUTIME_ID`),
//! which is what matters on a machine shared with other jobs.
//!
//! `cargo run --release -p iil-core --example nn_speed`

use std::time::Instant;

#[path = "../benches/support/cpu_time.rs"]
mod cpu_time;
use cpu_time::thread_cpu_ns;
#[path = "../benches/support/workloads.rs"]
mod workloads;
use workloads::{CnnWorkload, LayerWorkload, MlpWorkload};

/// Median over `rounds` of the mean (wall, on-CPU) time of `iters` calls, in microseconds.
fn time_us(rounds: usize, iters: usize, mut f: impl FnMut()) -> (f64, f64) {
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    for _ in 0..rounds {
        let (start, start_cpu) = (Instant::now(), thread_cpu_ns());
        for _ in 0..iters {
            f();
        }
        wall.push(start.elapsed().as_secs_f64() * 1e6 / iters as f64);
        cpu.push((thread_cpu_ns() - start_cpu) as f64 * 1e-3 / iters as f64);
    }
    (median(&mut wall), median(&mut cpu))
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn main() {
    let mut mlp = MlpWorkload::warmed_up();
    let mut cnn = CnnWorkload::warmed_up();
    let (mut soft_argmax, mut coords) = (
        LayerWorkload::soft_argmax(),
        LayerWorkload::coord_channels(),
    );
    let timings = [
        ("mlp_forward_1", time_us(21, 20000, || mlp.forward_1())),
        (
            "mlp_adam_fit_1",
            time_us(21, 10000, || {
                let _ = mlp.fit_1();
            }),
        ),
        (
            "mlp_adam_fit_32",
            time_us(21, 5000, || {
                let _ = mlp.fit_32();
            }),
        ),
        (
            "dcoach_feedback_step",
            time_us(21, 5000, || {
                let _ = mlp.feedback_step();
            }),
        ),
        ("cnn_forward_1", time_us(11, 200, || cnn.forward_1())),
        (
            "cnn_adam_train_step_32",
            time_us(7, 10, || {
                let _ = cnn.train_step_32();
            }),
        ),
        (
            "soft_argmax_fwd_bwd_32",
            time_us(11, 200, || soft_argmax.forward_backward_32()),
        ),
        (
            "coord_channels_fwd_bwd_32",
            time_us(11, 200, || coords.forward_backward_32()),
        ),
    ];
    let wall: serde_json::Map<_, _> = timings
        .iter()
        .map(|(name, (wall, _))| (name.to_string(), (*wall).into()))
        .collect();
    let cpu: serde_json::Map<_, _> = timings
        .iter()
        .map(|(name, (_, cpu))| (name.to_string(), (*cpu).into()))
        .collect();
    println!("{}", serde_json::json!({ "wall_us": wall, "cpu_us": cpu }));
}
