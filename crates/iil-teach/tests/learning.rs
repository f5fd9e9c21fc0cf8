//! Learning at reduced budgets on the real envs with the scripted teachers (`issues show 5`):
//! CartPole-v0 D-COACH and TIPS reach the 195 evaluation mean within 10 episodes in ≥ 5 of 6
//! seeds with the oracle teacher. Run in release (`cargo test --release`).

use iil_teach::run_config::RunConfig;
use iil_teach::session::{RunSummary, Session};

fn run(algorithm: &str, seed: u64, episodes: usize) -> RunSummary {
    let config = RunConfig::from_toml(&format!(
        "episodes = {episodes}\ntest_episodes = 0\nseed = {seed}\n[algorithm]\nname = \"{algorithm}\"\n"
    ))
    .unwrap()
    .resolve()
    .unwrap();
    let path = config.log_path.clone();
    let mut session = Session::scripted(config, std::io::sink(), &path).unwrap();
    session.pretrain().unwrap();
    for _ in 0..episodes {
        if session.train_episode().unwrap().eval_mean >= 195.0 {
            break;
        }
    }
    session.summary().clone()
}

fn solved_in_five_of_six(algorithm: &str) {
    let solved: Vec<Option<u64>> = (0..6)
        .map(|seed| run(algorithm, seed, 10).solved_at)
        .collect();
    eprintln!("{algorithm}: solved at {solved:?}");
    let n = solved.iter().filter(|s| s.is_some()).count();
    assert!(
        n >= 5,
        "{algorithm} solved CartPole-v0 within 10 episodes in {n} of 6 seeds: {solved:?}"
    );
}

#[test]
fn dcoach_solves_cartpole_within_10_episodes() {
    solved_in_five_of_six("d-coach");
}

#[test]
fn tips_solves_cartpole_within_10_episodes() {
    solved_in_five_of_six("tips");
}
