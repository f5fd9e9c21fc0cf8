//! Regression tests per scenario family of `docs/experiments.md` at reduced budgets
//! (`issues show 7`), on the real envs with the oracle teacher, from the scenario configs in
//! `data/experiments/`. Each bound is set from the full runs of `docs/results.md` with a margin.
//! Run in release (`cargo test -p iil-teach --release --test scenarios`). CartPole's is in
//! `learning.rs`.

use std::path::Path;

use iil_teach::log::inspect_reader;
use iil_teach::run_config::RunConfig;
use iil_teach::session::{RunSummary, Session};

/// `data/experiments/<name>` with `episodes`, `eval_episodes`, `test_episodes` and `seed` set.
fn config(name: &str, episodes: usize, eval: usize, tests: usize, seed: u64) -> RunConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/experiments")
        .join(name);
    let mut c = RunConfig::load(&path).unwrap();
    (c.episodes, c.eval_episodes, c.test_episodes, c.seed) = (episodes, eval, tests, seed);
    c
}

/// Runs `c` to the end; returns the summary and the log's bytes.
fn run(c: RunConfig) -> (RunSummary, Vec<u8>) {
    let run = c.resolve().unwrap();
    let path = run.log_path.clone();
    Session::scripted(run, Vec::new(), &path)
        .unwrap()
        .run()
        .unwrap()
}

/// The mean of the last `n` evaluation means.
fn last_evals(s: &RunSummary, n: usize) -> f64 {
    let tail = &s.training[s.training.len() - n..];
    tail.iter().map(|r| r.eval_mean).sum::<f64>() / n as f64
}

#[test]
fn lander_dcoach_evaluation_mean_passes_200_within_8_episodes() {
    // Scenario 4 (3 evaluations per episode): solved at episodes 4, 4, 6; 4 of 4 probe seeds
    // pass 200 by episode 6.
    let reached: Vec<Option<f64>> = (0..4)
        .map(|seed| {
            let (s, _) = run(config("lander_cont_dcoach.toml", 8, 3, 0, seed));
            s.training.iter().map(|r| r.eval_mean).find(|&m| m >= 200.0)
        })
        .collect();
    let n = reached.iter().flatten().count();
    assert!(
        n >= 3,
        "LunarLanderContinuous D-COACH reached an evaluation mean of 200 within 8 episodes in \
         {n} of 4 seeds: {reached:?}"
    );
}

#[test]
fn lander_tips_evaluation_mean_passes_200_within_10_episodes() {
    // Scenario 4 (9 evaluations per episode): probe seeds 0–5 solved at 6, 3, 6, 7, 6, –; with
    // the thesis' s_des = φ(s_t) + e·h (e 0.15, 1 update per event, dead zone 0) 0 of 4 seeds
    // passed 200 within 12 episodes (3 evaluations per episode).
    let reached: Vec<Option<u64>> = (0..4)
        .map(|seed| {
            run(config("lander_cont_tips.toml", 10, 9, 0, seed))
                .0
                .solved_at
        })
        .collect();
    let n = reached.iter().flatten().count();
    assert!(
        n >= 3,
        "LunarLanderContinuous TIPS reached an evaluation mean of 200 within 10 episodes in \
         {n} of 4 seeds: {reached:?}"
    );
}

#[test]
fn tips_beats_dcoach_with_the_naive_keys_on_the_hidden_goal_reacher() {
    // Scenario 3 (9 evaluations per episode): the mean of episodes 8–11's evaluation means is
    // −3.0 … −4.4 for TIPS, −71 … −105 for D-COACH with the naive keys, over seeds 0–4.
    for seed in 0..2 {
        let (tips, _) = run(config("reacher_tips.toml", 12, 3, 0, seed));
        let (dcoach, _) = run(config("reacher_dcoach_naive.toml", 12, 3, 0, seed));
        let (t, d) = (last_evals(&tips, 4), last_evals(&dcoach, 4));
        assert!(
            t > 0.1 * d && t > -6.0,
            "seed {seed}: TIPS {t:.1} is not ten times as good as D-COACH with naive keys {d:.1}, \
             or below -6"
        );
    }
}

#[test]
fn kuka_dcoach_overhead_reaches_every_position_in_nearly_every_test() {
    // Scenario 6 with issue 18's design (docs/results.md): seed 0 after 60 episodes succeeds in
    // 20 of 20 tests, every position in all of its; after 45, 17 of 20 (target 2: 5 of 8).
    // kuka_dcoach.toml, the design before it, fails this bound: 13 of 20 after 60 episodes,
    // target 3 in 1 of 5 and target 1 in 2 of 3.
    let (_, log) = run(config("kuka_dcoach_overhead.toml", 60, 1, 20, 0));
    let inspection = inspect_reader(log.as_slice()).unwrap();
    let run = inspection.runs.values().next().unwrap();
    let successes: u64 = run.test_targets.values().map(|o| o.successes).sum();
    let weak = run
        .test_targets
        .values()
        .filter(|o| 5 * o.successes < 4 * o.episodes)
        .count();
    assert!(
        run.test_targets.len() == 4 && weak == 0 && successes >= 18,
        "KukaReach D-COACH (overhead) after 60 episodes: {successes} of 20 tests, {weak} \
         positions below 80 %: {:?}",
        run.test_targets
    );
}
