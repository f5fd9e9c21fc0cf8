//! Renders KukaReach frames and prints the rate as JSON, with the cached background of fixed
//! bodies (as the env renders) and in one pass (every collider every frame);
//! `benchmarks/kuka_render.py` runs it next to PyBullet's TinyRenderer.
//!
//! `cargo run --release -p iil-envs --example kuka_render -- [--frames N] [--size S] [--png PATH]`

use std::time::Instant;

use iil_envs::kuka::{KukaReach, KukaReachOptions};
use iil_envs::{Env, write_png};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut frames = 2000usize;
    let mut size = 64usize;
    let mut png = None;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--frames" => frames = value()?.parse()?,
            "--size" => size = value()?.parse()?,
            "--png" => png = Some(value()?),
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let options = KukaReachOptions {
        width: size,
        height: size,
        ..KukaReachOptions::default()
    };
    let mut env = KukaReach::new(false, options)?;
    env.reset(Some(0), Some(&serde_json::from_str(r#"{"target": 3}"#)?))?;
    for _ in 0..5 {
        let action = env.expert();
        env.step(&action)?;
    }
    let start = Instant::now();
    let mut checksum = 0u64;
    for _ in 0..frames {
        checksum += env.render().rgb.iter().map(|&b| b as u64).sum::<u64>();
    }
    let seconds = start.elapsed().as_secs_f64();
    let start = Instant::now();
    for _ in 0..frames {
        checksum += env
            .render_one_pass()
            .rgb
            .iter()
            .map(|&b| b as u64)
            .sum::<u64>();
    }
    let seconds_one_pass = start.elapsed().as_secs_f64();
    if let Some(path) = png {
        write_png(&env.render(), path.as_ref())?;
    }
    println!(
        "{}",
        serde_json::json!({
            "renderer": "iil ray caster",
            "width": size,
            "height": size,
            "frames": frames,
            "seconds": seconds,
            "frames_per_second": frames as f64 / seconds,
            "frames_per_second_one_pass": frames as f64 / seconds_one_pass,
            "checksum": checksum,
        })
    );
    Ok(())
}
