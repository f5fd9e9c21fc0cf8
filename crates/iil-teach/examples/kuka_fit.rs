//! How well KukaReach's camera image determines the expert's action, per target position: the
//! D-COACH CNN (the KukaReach-v0 preset's policy, N and Adam: `iil_teach::presets`) is fitted offline to the expert's
//! labels along noisy-expert episodes (30 % random actions), then scored on held-out episodes.
//! A target place whose held-out accuracy stays low while the training accuracy nears 1 is one
//! the image does not show well (scenario 6 in docs/results.md). The fitted policy then drives
//! 40 further episodes itself: successes per target, the test phase's measure.
//!
//! `cargo run --release -p iil-teach --example kuka_fit -- [--episodes 60] [--updates 3000]
//! [--camera-eye X,Y,Z] [--augment-shift K] [--seed 5]` (`--augment-shift`: the learner's
//! random shift of minibatch images by up to K pixels; `--seed`: the noisy actions and the
//! learner's PRNG).

use iil_core::{Action, ActionSpace, Mode, PolicyLearner};
use iil_envs::{Env, Observation, Options};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// One labelled frame: the image (scaled to [0, 1]), the expert's action, the target index.
type Sample = (Vec<f32>, usize, usize);

/// An image observation's pixels as the policy's input (RGB bytes scaled to [0, 1]).
fn pixels(obs: &Observation) -> Result<Vec<f32>, Box<dyn std::error::Error>> {
    let Observation::Image(image) = obs else {
        return Err("KukaReach-v0 gave a vector observation".into());
    };
    Ok(image.rgb.iter().map(|&b| f32::from(b) / 255.0).collect())
}

/// The frames of noisy-expert episodes with the given seeds.
fn collect(
    env: &mut dyn Env,
    seeds: std::ops::Range<u64>,
    rng: &mut Pcg64,
) -> Result<Vec<Sample>, Box<dyn std::error::Error>> {
    let mut out = Vec::new();
    for seed in seeds {
        let mut obs = env.reset(Some(seed), None)?;
        let target = env.state()[20] as usize;
        loop {
            let iil_envs::Action::Discrete(label) = env.expert() else {
                return Err("KukaReach-v0's expert gave a continuous action".into());
            };
            out.push((pixels(&obs)?, label, target));
            let action = if rng.random_range(0.0..1.0) < 0.3 {
                rng.random_range(0..6)
            } else {
                label
            };
            let step = env.step(&iil_envs::Action::Discrete(action))?;
            if step.done() {
                break;
            }
            obs = step.obs;
        }
    }
    Ok(out)
}

/// The fraction of `samples` per target whose label the policy's action matches.
fn accuracy(learner: &mut PolicyLearner, samples: &[Sample], rng: &mut Pcg64) -> [f64; 4] {
    let (mut hits, mut counts) = ([0usize; 4], [0usize; 4]);
    for (image, label, target) in samples {
        counts[*target] += 1;
        if learner.act(image, Mode::Eval, rng).ok() == Some(Action::Discrete(*label)) {
            hits[*target] += 1;
        }
    }
    std::array::from_fn(|t| hits[t] as f64 / counts[t].max(1) as f64)
}

/// Closed loop: the policy (`Mode::Eval`) drives episodes with the given seeds; successes and
/// episodes per target.
fn rollouts(
    env: &mut dyn Env,
    learner: &mut PolicyLearner,
    seeds: std::ops::Range<u64>,
    rng: &mut Pcg64,
) -> Result<[(usize, usize); 4], Box<dyn std::error::Error>> {
    let mut out = [(0usize, 0usize); 4];
    for seed in seeds {
        let mut obs = env.reset(Some(seed), None)?;
        let target = env.state()[20] as usize;
        loop {
            let Action::Discrete(a) = learner.act(&pixels(&obs)?, Mode::Eval, rng)? else {
                return Err("the policy gave a continuous action".into());
            };
            let step = env.step(&iil_envs::Action::Discrete(a))?;
            if step.done() {
                let success = step.info.iter().any(|&(k, v)| k == "success" && v > 0.5);
                out[target].0 += usize::from(success);
                out[target].1 += 1;
                break;
            }
            obs = step.obs;
        }
    }
    Ok(out)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (mut episodes, mut updates, mut eye) = (60u64, 3000usize, None::<String>);
    let (mut shift, mut seed) = (0usize, 5u64);
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--episodes" => episodes = value()?.parse()?,
            "--updates" => updates = value()?.parse()?,
            "--camera-eye" => eye = Some(value()?),
            "--augment-shift" => shift = value()?.parse()?,
            "--seed" => seed = value()?.parse()?,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let options: Options = match &eye {
        Some(xyz) => serde_json::from_str(&format!(r#"{{"camera_eye": [{xyz}]}}"#))
            .map_err(|e| format!("--camera-eye {xyz:?}: {e}"))?,
        None => Options::new(),
    };
    let mut env = iil_envs::make("KukaReach-v0", &options)?;
    let mut rng = Pcg64::seed_from_u64(seed);
    let train = collect(env.as_mut(), 0..episodes, &mut rng)?;
    let test = collect(env.as_mut(), 1000..1030, &mut rng)?;
    let mut cfg = iil_teach::presets::dcoach("KukaReach-v0")?.learner;
    cfg.augment_shift = shift;
    let space = ActionSpace::Discrete { n: 6 };
    cfg.validate("learner", &space)?;
    let mut learner = PolicyLearner::new(64 * 64 * 3, space, &cfg, &mut rng)?;
    for (image, label, _) in &train {
        learner.store(image, &Action::Discrete(*label))?;
    }
    println!(
        "camera_eye {}, shift {shift}, seed {seed}: {} training frames ({episodes} episodes), {} held-out (30 episodes)",
        eye.as_deref().unwrap_or("default"),
        train.len(),
        test.len()
    );
    let show = |a: [f64; 4]| a.map(|v| format!("{v:.2}")).join(" ");
    let mut done = 0;
    for upto in [updates / 2, updates] {
        let loss = learner.fit(upto - done, &mut rng).policy_loss;
        done = upto;
        let (fit, held_out) = (
            accuracy(&mut learner, &train, &mut rng),
            accuracy(&mut learner, &test, &mut rng),
        );
        println!(
            "{upto} updates (loss {:.4}): accuracy per target 0..3 training {} | held-out {}",
            loss.unwrap_or(f32::NAN),
            show(fit),
            show(held_out)
        );
    }
    let outcome = rollouts(env.as_mut(), &mut learner, 2000..2040, &mut rng)?;
    let shown = outcome.map(|(s, n)| format!("{s}/{n}")).join(" ");
    let places = outcome.iter().filter(|(s, n)| *s * 10 >= *n * 9).count();
    println!("closed loop, 40 episodes: successes per target 0..3 {shown} ({places} of 4 ≥ 90 %)");
    Ok(())
}
