//! Steps per second of registered envs under a seeded random policy, one JSON line per id.
//!
//! ```text
//! cargo run --release -p iil-envs --example env_speed -- [--ids A,B] [--seconds S] [--steps N]
//! ```
//!
//! `--ids` defaults to every registered id; each id runs for `--seconds` (default 2) of wall
//! time, or exactly `--steps` steps when given. Episodes are reset when they end; resets are
//! included in the time. Output: `{"id": ..., "steps": ..., "seconds": ..., "steps_per_second": ...}`.

use std::{process::ExitCode, time::Instant};

use iil_envs::{Env, EnvError, Options, make, sample_action};
use rand::SeedableRng;
use rand_pcg::Pcg64;

/// How long to run each env.
enum Budget {
    Seconds(f64),
    Steps(u64),
}

struct Args {
    ids: Vec<String>,
    budget: Budget,
}

fn parse_args() -> Result<Args, String> {
    let mut ids: Vec<String> = iil_envs::ids().map(String::from).collect();
    let mut budget = Budget::Seconds(2.0);
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut value = || args.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--ids" => ids = value()?.split(',').map(String::from).collect(),
            "--seconds" => {
                let v = value()?;
                budget = Budget::Seconds(v.parse().map_err(|e| format!("--seconds {v}: {e}"))?);
            }
            "--steps" => {
                let v = value()?;
                budget = Budget::Steps(v.parse().map_err(|e| format!("--steps {v}: {e}"))?);
            }
            other => {
                return Err(format!(
                    "unknown argument {other}; use --ids, --seconds, --steps"
                ));
            }
        }
    }
    Ok(Args { ids, budget })
}

/// Runs `env` with random actions until the budget is spent; returns (steps, seconds).
fn measure(env: &mut dyn Env, budget: &Budget) -> Result<(u64, f64), EnvError> {
    let mut rng = Pcg64::seed_from_u64(0);
    let action_space = env.spec().action_space.clone();
    env.reset(Some(0), None)?;
    let start = Instant::now();
    let mut steps = 0u64;
    loop {
        let done = match budget {
            Budget::Steps(n) => steps >= *n,
            // Checking the clock every 256 steps keeps it out of the measurement.
            Budget::Seconds(s) => steps.is_multiple_of(256) && start.elapsed().as_secs_f64() >= *s,
        };
        if done {
            break;
        }
        let action = sample_action(&action_space, &mut rng).expect("action spaces hold actions");
        if env.step(&action)?.done() {
            env.reset(None, None)?;
        }
        steps += 1;
    }
    Ok((steps, start.elapsed().as_secs_f64()))
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("env_speed: {e}");
            return ExitCode::FAILURE;
        }
    };
    for id in &args.ids {
        let result =
            make(id, &Options::new()).and_then(|mut env| measure(env.as_mut(), &args.budget));
        match result {
            Ok((steps, seconds)) => println!(
                "{}",
                serde_json::json!({
                    "id": id,
                    "steps": steps,
                    "seconds": seconds,
                    "steps_per_second": steps as f64 / seconds,
                })
            ),
            Err(e) => {
                eprintln!("env_speed: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}
