//! A writer killed with SIGKILL mid-run: `recover` keeps every chunk that was closed.

mod common;

use std::{
    io::{BufRead, BufReader, Write},
    path::{Path, PathBuf},
    process::{Command, Stdio},
};

use iil_teach::{
    log::{ChunkPolicy, RunLog, inspect, recover},
    records::Transition,
};

const CHILD_ENV: &str = "IIL_TEACH_CRASH_CHILD_LOG";

/// The child process of `sigkill_mid_write_loses_at_most_the_open_chunk`: writes a run that
/// never ends, reporting on stdout each episode whose chunk is on disk.
#[test]
#[ignore = "the child process of sigkill_mid_write_loses_at_most_the_open_chunk"]
fn crash_child_writer() {
    let path = PathBuf::from(std::env::var(CHILD_ENV).expect("run by the crash test"));
    let mut log = RunLog::create(&path, &common::info(), ChunkPolicy::default()).unwrap();
    let mut stdout = std::io::stdout();
    common::write_run(&mut log, 21, u64::MAX, 200, |episode, steps| {
        writeln!(stdout, "closed {episode} {steps}").unwrap();
        stdout.flush().unwrap();
    })
    .unwrap();
}

fn transitions(path: &Path) -> Vec<Transition> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == "/iil/transition")
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect()
}

#[test]
fn sigkill_mid_write_loses_at_most_the_open_chunk() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("crash");
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("killed.mcap");
    let out = dir.join("recovered.mcap");
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--ignored",
            "--exact",
            "crash_child_writer",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_ENV, &log)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let mut closed_steps = 0;
    let mut episodes = 0;
    while episodes < 5 {
        let line = lines.next().expect("the child ended early").unwrap();
        if let Some(rest) = line.strip_prefix("closed ") {
            closed_steps = rest.split(' ').nth(1).unwrap().parse::<u64>().unwrap();
            episodes += 1;
        }
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();

    let damaged = inspect(&log).unwrap();
    assert!(!damaged.complete, "a killed writer leaves no footer");
    let recovery = recover(&log, &out).unwrap();
    let got = transitions(&out);
    assert_eq!(damaged.channels["/iil/transition"], got.len() as u64);
    assert!(recovery.messages > 0);
    assert!(
        got.len() as u64 >= closed_steps,
        "{} < {closed_steps}",
        got.len()
    );
    // A contiguous prefix of the run: episodes of 200 steps, in order, nothing missing.
    for (i, t) in got.iter().enumerate() {
        assert_eq!((t.episode, t.step), (i as u64 / 200, i as u64 % 200));
    }
    assert!(inspect(&out).unwrap().complete);
}
