//! `iil-teach run` and `iil-teach experiment`: output, logs, flags over the config, errors.

mod support;

use std::path::PathBuf;
use std::process::Command;

use support::{iil_teach, text};

fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("run_cli")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn run_prints_a_line_per_episode_a_summary_and_the_log_path() {
    let out = dir("run");
    let o = iil_teach(&[
        "run",
        "--episodes",
        "3",
        "--test-episodes",
        "2",
        "--seed",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{stdout}\n{}", text(&o.stderr));
    let log = out.join("CartPole-v0-d-coach-action_corrector-oracle-s2.mcap");
    assert!(log.exists(), "{stdout}");
    assert!(stdout.contains(&log.display().to_string()), "{stdout}");
    for needle in [
        "eval mean",
        "feedback",
        "solved at",
        "final eval mean",
        "test mean",
    ] {
        assert!(stdout.contains(needle), "{needle:?} missing:\n{stdout}");
    }
    let episode_lines = stdout
        .lines()
        .filter(|l| l.trim_start().starts_with(['1', '2', '3']) && l.contains('%'))
        .count();
    assert_eq!(episode_lines, 3, "{stdout}");
    let inspect = text(&iil_teach(&["inspect", log.to_str().unwrap()]).stdout);
    assert!(inspect.contains("train 3, eval 27, test 2"), "{inspect}");
}

#[test]
fn flags_override_the_config_file() {
    let out = dir("override");
    let config = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/experiments/cartpole_tips.toml"
    );
    let o = iil_teach(&[
        "run",
        "--config",
        config,
        "--episodes",
        "1",
        "--test-episodes",
        "0",
        "--preset",
        "person",
        "--name",
        "short",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(
        stdout.contains("tips on CartPole-v0 taught by state_corrector"),
        "{stdout}"
    );
    assert!(out.join("short.mcap").exists());
}

#[test]
fn bad_configs_and_flags_are_errors_naming_the_key() {
    let bad = dir("bad");
    std::fs::create_dir_all(&bad).unwrap();
    let path = bad.join("typo.toml");
    std::fs::write(
        &path,
        "episodes = 3\n[teacher]\npreset = \"oracle\"\ndeadzone = 0.1\n",
    )
    .unwrap();
    let o = iil_teach(&["run", "--config", path.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("deadzone"), "{}", text(&o.stderr));
    let o = iil_teach(&["run", "--algo", "tips", "--teacher", "action_corrector"]);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("teacher.kind"),
        "{}",
        text(&o.stderr)
    );
    let o = iil_teach(&["run", "--algo", "sarsa"]);
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("sarsa"), "{}", text(&o.stderr));
}

#[test]
fn help_lists_every_option() {
    let help = text(&iil_teach(&["run", "--help"]).stdout);
    for flag in [
        "--config",
        "--env",
        "--algo",
        "--teacher",
        "--preset",
        "--episodes",
        "--eval-episodes",
        "--test-episodes",
        "--seed",
        "--out",
        "--name",
    ] {
        assert!(
            help.contains(flag),
            "{flag} missing from run --help:\n{help}"
        );
    }
    let help = text(&iil_teach(&["experiment", "--help"]).stdout);
    assert!(
        help.contains("--seeds") && help.contains("--jobs"),
        "{help}"
    );
}

#[test]
fn experiment_runs_every_seed_with_its_own_log() {
    let out = dir("experiment");
    let config = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/experiments/cartpole_dcoach.toml"
    );
    let o = iil_teach(&[
        "experiment",
        config,
        "--seeds",
        "3",
        "--jobs",
        "2",
        "--episodes",
        "4",
        "--test-episodes",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{stdout}\n{}", text(&o.stderr));
    for seed in 0..3 {
        let log = out.join(format!(
            "CartPole-v0-d-coach-action_corrector-oracle-s{seed}.mcap"
        ));
        assert!(log.exists(), "no log for seed {seed}:\n{stdout}");
        assert!(stdout.contains(&format!("seed {seed:>3}:")), "{stdout}");
    }
    assert!(stdout.contains("solved at median"), "{stdout}");
    assert!(stdout.contains("of 3 runs"), "{stdout}");
}

/// Runs `args` (into `--out out`) twice and checks that the second log got a free name, said
/// on stderr, while the first file is as the first run left it.
fn a_second_run_keeps_the_first_log(args: &[&str], out: &std::path::Path, name: &str) {
    let args = [args, &["--out", out.to_str().unwrap()]].concat();
    let first = iil_teach(&args);
    assert!(first.status.success(), "{}", text(&first.stderr));
    let log = out.join(format!("{name}.mcap"));
    let bytes = std::fs::read(&log).unwrap();
    let second = iil_teach(&args);
    let (stdout, stderr) = (text(&second.stdout), text(&second.stderr));
    assert!(second.status.success(), "{stderr}");
    let moved = out.join(format!("{name}-1.mcap"));
    assert_eq!(std::fs::read(&log).unwrap(), bytes, "the first log changed");
    assert!(moved.exists(), "{stdout}\n{stderr}");
    let note = format!(
        "{} exists (an earlier run's log, kept); this run logs to {}",
        log.display(),
        moved.display()
    );
    assert!(stderr.contains(&note), "{stderr}");
    assert!(stdout.contains(&moved.display().to_string()), "{stdout}");
}

#[test]
fn a_run_of_the_same_name_never_overwrites_a_log() {
    let short = support::ONE_EPISODE_EACH;
    let run = [&["run", "--name", "again"][..], &short].concat();
    a_second_run_keeps_the_first_log(&run, &dir("again-run"), "again");
    let config = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/experiments/cartpole_dcoach.toml"
    );
    let experiment = [&["experiment", config, "--seeds", "1"][..], &short].concat();
    a_second_run_keeps_the_first_log(
        &experiment,
        &dir("again-experiment"),
        "CartPole-v0-d-coach-action_corrector-oracle-s0",
    );
}

#[test]
fn a_shipped_config_runs_by_name_outside_the_repository() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/experiments/cartpole_tips.toml"
    );
    // The same run from two directories outside the repository (its log names `runs/`).
    let logs: Vec<Vec<u8>> = [("by-file", file), ("by-name", "cartpole_tips")]
        .into_iter()
        .map(|(cwd, config)| {
            let cwd = dir(cwd);
            std::fs::create_dir_all(&cwd).unwrap();
            let args = [
                &["run", "--config", config, "--name", "x"][..],
                &support::ONE_EPISODE_EACH,
            ]
            .concat();
            let o = Command::new(env!("CARGO_BIN_EXE_iil-teach"))
                .args(args)
                .current_dir(&cwd)
                .output()
                .unwrap();
            assert!(o.status.success(), "{}", text(&o.stderr));
            std::fs::read(cwd.join("runs/x.mcap")).unwrap()
        })
        .collect();
    assert!(
        logs[0] == logs[1],
        "the shipped config's log differs from the file's"
    );
    let o = iil_teach(&["run", "--config", "cartpole_tipz"]);
    let stderr = text(&o.stderr);
    assert!(!o.status.success());
    assert!(
        stderr.contains("cartpole_tipz") && stderr.contains("cartpole_dcoach, cartpole_direct"),
        "{stderr}"
    );
}

#[test]
fn configs_lists_the_shipped_configs_and_prints_one() {
    let o = iil_teach(&["configs"]);
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(
        stdout.lines().count(),
        iil_teach::configs::SHIPPED.len(),
        "{stdout}"
    );
    assert!(
        stdout
            .lines()
            .any(|l| l.split_whitespace().collect::<Vec<_>>()
                == [
                    "cartpole_tips",
                    "CartPole-v0",
                    "tips",
                    "state_corrector",
                    "50",
                    "episodes"
                ]),
        "{stdout}"
    );
    let o = iil_teach(&["configs", "cartpole_tips"]);
    assert_eq!(
        text(&o.stdout),
        include_str!("../../../data/experiments/cartpole_tips.toml")
    );
    let o = iil_teach(&["configs", "nope"]);
    assert!(!o.status.success() && text(&o.stderr).contains("cartpole_dcoach"));
}
