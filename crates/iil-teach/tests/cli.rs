//! The `iil-teach` binary: `inspect` and `recover`, their exit statuses and errors, `--help`,
//! broken pipes.

mod common;

use std::{
    path::{Path, PathBuf},
    process::{Command, Output, Stdio},
};

use iil_teach::log::{ChunkPolicy, RunLog};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_iil-teach"))
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A finished log and a copy cut at 70% of its length, in a directory of their own.
fn logs(name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("cli")
        .join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let complete = dir.join("complete.mcap");
    let mut log = RunLog::create(&complete, &common::info(), ChunkPolicy::default()).unwrap();
    common::write_run(&mut log, 3, 4, 100, |_, _| {}).unwrap();
    log.finish().unwrap();
    let bytes = std::fs::read(&complete).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 7 / 10]).unwrap();
    (dir, complete, cut)
}

/// A copy of `complete` with a byte flipped inside chunk 2's compressed records.
fn damaged_copy(dir: &Path, complete: &Path) -> PathBuf {
    let mut bytes = std::fs::read(complete).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let chunk = &summary.chunk_indexes[2];
    let at = chunk.chunk_start_offset + chunk.chunk_length - chunk.compressed_size / 2;
    bytes[at as usize] ^= 0x55;
    let damaged = dir.join("damaged.mcap");
    std::fs::write(&damaged, bytes).unwrap();
    damaged
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn inspect_prints_the_summary_of_finished_and_cut_logs() {
    let (_, complete, cut) = logs("inspect");
    let out = run(&["inspect", path(&complete)]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(stdout.contains("file:         complete"), "{stdout}");
    assert!(
        stdout.contains("/iil/transition") && stdout.contains("400 messages"),
        "{stdout}"
    );
    assert!(
        stdout.contains("run cartpole-dcoach-s0:") && stdout.contains("episodes:       train 4")
    );

    let out = run(&["inspect", "--json", path(&cut)]);
    assert_eq!(out.status.code(), Some(4), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["complete"], false);
    let steps = json["channels"]["/iil/transition"].as_u64().unwrap();
    assert!(steps > 0 && steps < 400, "{steps}");
}

#[test]
fn recover_writes_a_finished_file_and_refuses_to_overwrite() {
    let (dir, _, cut) = logs("recover");
    let out_file = dir.join("recovered.mcap");
    let _ = std::fs::remove_file(&out_file);
    let out = run(&["recover", path(&cut), path(&out_file)]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("recovered") && stdout.contains("stopped early"),
        "{stdout}"
    );
    let bytes = std::fs::read(&out_file).unwrap();
    assert!(
        mcap::Summary::read(&bytes).unwrap().is_some(),
        "the output has a summary"
    );

    let again = run(&["recover", path(&cut), path(&out_file)]);
    assert_eq!(again.status.code(), Some(1));
    let stderr = text(&again.stderr);
    assert!(
        stderr.starts_with("iil-teach: ") && stderr.contains("--force"),
        "{stderr}"
    );
    assert!(
        run(&["recover", "--force", path(&cut), path(&out_file)])
            .status
            .success()
    );
    let same = run(&["recover", "--force", path(&cut), path(&cut)]);
    assert!(text(&same.stderr).contains("the output is the input file"));
}

#[test]
fn inspect_exits_3_for_a_damaged_log_and_recover_names_the_damage() {
    let (dir, complete, _) = logs("damaged");
    let damaged = damaged_copy(&dir, &complete);
    let out = run(&["inspect", path(&damaged)]);
    assert_eq!(out.status.code(), Some(3), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("file:         complete")
            && stdout.contains("damaged:      chunk 2 at bytes"),
        "{stdout}"
    );
    let json: serde_json::Value =
        serde_json::from_slice(&run(&["inspect", "--json", path(&damaged)]).stdout).unwrap();
    assert_eq!(json["damaged"][0]["record"], "chunk 2");

    let recovered = dir.join("recovered.mcap");
    let out = run(&["recover", "--force", path(&damaged), path(&recovered)]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stderr = text(&out.stderr);
    assert!(
        stderr.starts_with("iil-teach: skipped damaged chunk 2 at bytes"),
        "{stderr}"
    );
    assert!(text(&out.stdout).contains("skipped 1 damaged records"));
    let out = run(&["inspect", path(&recovered)]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stdout));
}

#[test]
fn errors_name_the_file_and_exit_non_zero() {
    let out = run(&["inspect", "/nonexistent/run.mcap"]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("/nonexistent/run.mcap") && stderr.contains("No such file"),
        "{stderr}"
    );
    let (dir, _, _) = logs("errors");
    let junk = dir.join("junk.mcap");
    for bytes in [&b"this is not an mcap file at all"[..], b""] {
        std::fs::write(&junk, bytes).unwrap();
        let out = run(&["inspect", path(&junk)]);
        assert_eq!(out.status.code(), Some(1));
        let stderr = text(&out.stderr);
        assert!(
            stderr.contains("junk.mcap") && stderr.contains("not an MCAP file"),
            "{stderr}"
        );
    }
}

#[test]
fn help_describes_every_subcommand_and_argument() {
    let out = run(&["--help"]);
    let help = text(&out.stdout);
    assert!(
        help.contains("inspect") && help.contains("recover"),
        "{help}"
    );
    let inspect = text(&run(&["inspect", "--help"]).stdout);
    for word in [
        "no footer",
        "--json",
        "<FILE>",
        "Exit status",
        "3 damaged",
        "4 the file",
    ] {
        assert!(inspect.contains(word), "{word} missing from:\n{inspect}");
    }
    let recover = text(&run(&["recover", "--help"]).stdout);
    for word in ["<IN>", "<OUT>", "--force", "intact chunk", "damaged chunk"] {
        assert!(recover.contains(word), "{word} missing from:\n{recover}");
    }
}

#[test]
fn a_closed_stdout_is_not_an_error() {
    let (_, complete, _) = logs("pipe");
    let mut child = bin()
        .args(["inspect", "--json", path(&complete)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(out.stderr.is_empty(), "{}", text(&out.stderr));
}
