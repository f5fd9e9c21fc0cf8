//! Runs every registered env with its expert and prints the returns.
//!
//! `cargo run --release -p iil-envs --example experts [EPISODES]` (default 20 episodes per env).

use iil_envs::{Env, Options};

fn episode_return(env: &mut dyn Env, seed: u64) -> Result<(f64, usize), iil_envs::EnvError> {
    env.reset(Some(seed), None)?;
    let (mut total, mut steps) = (0.0, 0);
    loop {
        let action = env.expert();
        let step = env.step(&action)?;
        total += step.reward;
        steps += 1;
        if step.done() {
            return Ok((total, steps));
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let episodes: u64 = match std::env::args().nth(1) {
        Some(text) => text
            .parse()
            .map_err(|e| format!("EPISODES {text:?}: {e}"))?,
        None => 20,
    };
    if episodes == 0 {
        return Err("EPISODES must be at least 1".into());
    }
    println!(
        "{:<28} {:>9} {:>9} {:>9} {:>9} {:>8}",
        "env", "mean", "min", "max", "solved", "steps"
    );
    for id in iil_envs::ids() {
        let mut env = iil_envs::make(id, &Options::new())?;
        let mut returns = Vec::new();
        let mut steps = 0;
        for seed in 0..episodes {
            let (r, n) = episode_return(env.as_mut(), seed)?;
            returns.push(r);
            steps += n;
        }
        let mean = returns.iter().sum::<f64>() / returns.len() as f64;
        let min = returns.iter().copied().fold(f64::INFINITY, f64::min);
        let max = returns.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let threshold = env.spec().solved_threshold;
        println!("{id:<28} {mean:>9.2} {min:>9.2} {max:>9.2} {threshold:>9.2} {steps:>8}");
    }
    Ok(())
}
