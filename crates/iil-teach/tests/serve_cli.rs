//! The `serve` and `teacher` binaries: SIGTERM mid-episode leaves a clean log with every
//! transition; the external teacher over the socket; `--help` is complete.

mod support;

use std::path::Path;
use std::process::{Child, Command, Stdio};

use iil_teach::protocol::DaemonMessage;
use iil_teach::records::Phase;
use support::{Client, attachments, dir, transitions};

const BIN: &str = env!("CARGO_BIN_EXE_iil-teach");

fn serve(args: &[&str], out: &Path, socket: &Path) -> Child {
    Command::new(BIN)
        .arg("serve")
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--socket")
        .arg(socket)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn sigterm_mid_episode_finishes_the_step_and_closes_the_log_cleanly() {
    let out = dir("sigterm");
    let socket = out.join("s.sock");
    let mut child = serve(&["--episodes", "3", "--name", "term"], &out, &socket);
    let mut c = Client::connect(&socket);
    let mut executed = 0;
    loop {
        let o = c.next_observation(&mut executed).unwrap();
        if o.phase == Phase::Train && o.step == 5 {
            // The daemon waits for this step's answer; the signal comes instead.
            // SAFETY: kill sends a signal to the child we spawned.
            assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
            break;
        }
        c.send(format!(r#"{{"type":"step","step":{}}}"#, o.step).as_bytes());
    }
    let mut ended = None;
    while let Some(m) = c.recv() {
        match m {
            DaemonMessage::Executed(_) => executed += 1,
            DaemonMessage::EpisodeEnd(e) => ended = Some(e),
            _ => {}
        }
    }
    let status = child.wait().unwrap();
    assert!(status.success(), "{status}");
    assert!(!socket.exists(), "the socket was not removed");
    let ended = ended.expect("the cut episode's summary");
    assert_eq!(
        (ended.phase, ended.episode, ended.length),
        (Phase::Train, 0, 6)
    );
    let path = out.join("term.mcap");
    let (steps, end) = transitions(&path);
    assert!(end.complete, "{end:?}");
    assert_eq!(steps.len() as u64, executed);
    assert_eq!(steps.len(), 6);
    assert_eq!(attachments(&path), ["agent.safetensors"]);
    // The official reader opens it too (summary section, footer).
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let stats = summary.stats.expect("statistics");
    assert!(stats.message_count >= 7, "{stats:?}");
}

#[test]
fn the_external_teacher_teaches_through_the_socket() {
    let out = dir("teacher-cli");
    let socket = out.join("t.sock");
    let args = support::TWO_EPISODES;
    let mut daemon = serve(&args, &out.join("served"), &socket);
    support::wait_for(&socket);
    let teacher = Command::new(BIN)
        .arg("teacher")
        .args(args)
        .arg("--connect")
        .arg(&socket)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&teacher.stdout);
    assert!(
        teacher.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&teacher.stderr)
    );
    assert!(
        text.contains("action_corrector: answered") && text.contains("5 episodes"),
        "{text}"
    );
    assert!(daemon.wait().unwrap().success());
    let ran = Command::new(BIN)
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(out.join("ran"))
        .output()
        .unwrap();
    assert!(ran.status.success());
    let name = "CartPole-v0-d-coach-action_corrector-oracle-s0.mcap";
    let (served, _) = transitions(&out.join("served").join(name));
    let (ran, _) = transitions(&out.join("ran").join(name));
    assert_eq!(served.len(), ran.len());
    for (s, r) in served.iter().zip(&ran) {
        assert_eq!(
            (s.phase, s.episode, s.step, &s.executed),
            (r.phase, r.episode, r.step, &r.executed)
        );
    }
}

#[test]
fn help_lists_every_option_of_serve_and_teacher() {
    let help = |cmd: &str| {
        let o = Command::new(BIN)
            .args([cmd, "--help"].into_iter().filter(|a| !a.is_empty()))
            .output()
            .unwrap();
        assert!(o.status.success());
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let serve = help("serve");
    for flag in [
        "--socket",
        "--hz",
        "--resume",
        "--config",
        "--env",
        "--algo",
        "--teacher",
        "--seed",
        "--out",
        "0600",
        "SIGTERM",
    ] {
        assert!(
            serve.contains(flag),
            "{flag} missing from serve --help:\n{serve}"
        );
    }
    let teacher = help("teacher");
    for flag in ["--connect", "--teacher", "--preset", "--seed"] {
        assert!(
            teacher.contains(flag),
            "{flag} missing from teacher --help:\n{teacher}"
        );
    }
    let top = help("");
    assert!(top.contains("serve") && top.contains("teacher"), "{top}");
}

/// The log times of a log's transitions, in file order.
fn transition_times(path: &Path) -> Vec<u64> {
    let records = support::topic::<serde_json::Value>(path, "/iil/transition");
    records.into_iter().map(|(time, _)| time).collect()
}

/// The reply of the kind `pick` accepts, skipping other messages.
fn reply<T>(c: &mut Client, pick: impl Fn(DaemonMessage) -> Option<T>) -> T {
    loop {
        match c.recv() {
            Some(DaemonMessage::Error(e)) => panic!("error reply: {e}"),
            Some(m) => {
                if let Some(t) = pick(m) {
                    return t;
                }
            }
            None => panic!("the daemon closed the connection"),
        }
    }
}

fn status(c: &mut Client) -> iil_teach::protocol::StatusReply {
    c.send(br#"{"type":"status"}"#);
    reply(c, |m| match m {
        DaemonMessage::Status(s) => Some(s),
        _ => None,
    })
}

#[test]
fn an_acknowledged_checkpoint_survives_sigkill_and_resume_continues_its_counters() {
    let out = dir("checkpoint-kill");
    let socket = out.join("k.sock");
    let mut child = serve(&["--episodes", "2", "--name", "ck"], &out, &socket);
    let mut c = Client::connect(&socket);
    let mut executed = 0;
    // Steps 0-4 of the first training episode, corrected at steps 1 and 3.
    loop {
        let o = c.next_observation(&mut executed).unwrap();
        if o.step == 5 {
            break;
        }
        let answer = match o.step {
            1 | 3 => format!(r#"{{"type":"feedback","step":{},"h":[1]}}"#, o.step),
            _ => format!(r#"{{"type":"step","step":{}}}"#, o.step),
        };
        c.send(answer.as_bytes());
    }
    // Pause after step 5, then checkpoint: the reply comes once it is in the file.
    c.send(br#"{"type":"pause"}"#);
    c.send(br#"{"type":"step","step":5}"#);
    let before = status(&mut c);
    assert!(before.paused);
    assert_eq!((before.global_step, before.feedback_count), (6, 2));
    c.send(br#"{"type":"checkpoint"}"#);
    let saved = reply(&mut c, |m| match m {
        DaemonMessage::Checkpointed(k) => Some(k),
        _ => None,
    });
    assert_eq!((saved.global_step, saved.feedback_count), (6, 2));
    // SAFETY: kill sends a signal to the child we spawned.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGKILL) }, 0);
    child.wait().unwrap();

    let path = out.join("ck.mcap");
    let checkpoint = iil_teach::daemon::read_checkpoint(&path).unwrap();
    assert_eq!(
        (
            checkpoint.progress.global_steps,
            checkpoint.progress.feedback_count
        ),
        (6, 2)
    );
    let last_before = *transition_times(&path).last().unwrap();

    let resume = path.to_str().unwrap();
    // The killed daemon's socket file is left behind: the resumed one listens elsewhere.
    let socket = out.join("k2.sock");
    let mut child = serve(
        &["--episodes", "2", "--name", "ck", "--resume", resume],
        &out,
        &socket,
    );
    let mut c = Client::connect(&socket);
    let o = c.next_observation(&mut executed).unwrap();
    let after = status(&mut c);
    assert_eq!((after.global_step, after.feedback_count), (6, 2));
    c.send(format!(r#"{{"type":"step","step":{}}}"#, o.step).as_bytes());
    c.step_to_the_end();
    assert!(child.wait().unwrap().success());
    let resumed = transition_times(&out.join("ck-resumed-6.mcap"));
    // CartPole's control period is 20 ms: the resumed log goes on one step later.
    assert_eq!(resumed[0], last_before + 20_000_000);
}

#[test]
fn a_taken_socket_path_is_one_clear_error_before_anything_is_served() {
    let out = dir("taken-socket");
    let socket = out.join("taken.sock");
    std::fs::write(&socket, b"").unwrap();
    let o = serve(&[], &out, &socket).wait_with_output().unwrap();
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    let want = format!(
        "iil-teach: binding {}: a file is there: another daemon serves it, or it is stale (remove it)\n",
        socket.display()
    );
    assert_eq!(stderr, want);
    assert!(socket.exists(), "the file at the path was removed");
}

#[test]
fn a_second_served_run_of_the_same_name_keeps_the_first_log() {
    let out = dir("served-again");
    let socket = out.join("s.sock");
    let args = [&support::ONE_EPISODE_EACH[..], &["--name", "again"]].concat();
    let serve_once = || {
        let daemon = serve(&args, &out, &socket);
        Client::connect(&socket).step_to_the_end();
        let o = daemon.wait_with_output().unwrap();
        assert!(o.status.success());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let first = serve_once();
    let log = out.join("again.mcap");
    assert!(
        first.contains(&format!("again on {}", socket.display())),
        "{first}"
    );
    let bytes = std::fs::read(&log).unwrap();
    let second = serve_once();
    assert_eq!(std::fs::read(&log).unwrap(), bytes, "the first log changed");
    let moved = out.join("again-1.mcap");
    let note = format!(
        "{} exists (an earlier run's log, kept); this run logs to {}",
        log.display(),
        moved.display()
    );
    assert!(second.contains(&note), "{second}");
    assert!(transitions(&moved).1.complete);
}
