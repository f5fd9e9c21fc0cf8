//! The daemon in-process: a session taught over the Unix socket by the external scripted
//! teacher logs what the in-process run logs; the socket is private and takes one teacher;
//! the control messages; resume from a checkpoint; the realtime clock with keys.

mod support;

use std::os::unix::fs::PermissionsExt;
use std::os::unix::net::UnixStream;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use iil_teach::algorithm::AlgorithmName;
use iil_teach::daemon::{self, ServeOptions, Transport};
use iil_teach::log::{Item, scan};
use iil_teach::protocol::{Clock, DaemonMessage, ErrorCode};
use iil_teach::records::{FeedbackSource, Phase};
use iil_teach::run_config::ResolvedRun;
use iil_teach::session::Session;
use iil_teach::teacher::TeacherKind;
use support::{Client, attachments, dir, resolve, serve, transitions, wait_for};

/// Every record of a log in file order, as comparable text: header, channels, messages (topic,
/// sequence, times, JSON), metadata and attachments.
fn records(bytes: &[u8]) -> Vec<String> {
    let mut out = Vec::new();
    scan(bytes, |item| {
        out.push(match item {
            Item::Message(m) => format!(
                "{} #{} @{}/{} {}",
                m.channel.topic,
                m.sequence,
                m.log_time,
                m.publish_time,
                String::from_utf8_lossy(&m.data)
            ),
            Item::Metadata(m) => format!("metadata {} {:?}", m.name, m.metadata),
            Item::Attachment(a) => format!("attachment {} {:?}", a.name, a.data),
            Item::Header(h) => format!("header {} {}", h.profile, h.library),
            Item::Channel(c) => format!("channel {} {}", c.id, c.topic),
            Item::ChunkEnd => "chunk end".into(),
        });
        Ok(())
    })
    .unwrap();
    out
}

/// The two teaching set-ups every pair is served with: the pair's teacher answering on time
/// (no credit), and the `person` preset, 10 steps late, with the matching credit delay and a
/// window (its answers after each training episode's end are credited into the episode).
const CREDIT: [(&str, &str); 2] = [
    ("", ""),
    (
        "credit_delay = 10\ncredit_window = 2\n",
        "preset = \"person\"\n",
    ),
];

#[test]
fn lockstep_logs_through_the_daemon_equal_the_in_process_runs() {
    let out = dir("identical");
    let mut compared = 0;
    let (mut late, mut reacting_late) = (0, 0);
    for (credit, preset) in CREDIT {
        for env in ["CartPole-v0", "Reacher-v5"] {
            for &algorithm in AlgorithmName::ALL {
                for teacher in algorithm.teachers() {
                    if teacher == TeacherKind::NaiveKeyboard && env == "CartPole-v0" {
                        continue;
                    }
                    let toml = format!(
                        "{credit}{}{preset}",
                        support::pair_toml(env, algorithm, teacher)
                    );
                    let what = format!("{env}, {algorithm}, {teacher}, {credit:?}");
                    let (a, mut b) = served_and_in_process(&resolve(&toml, &out), &out, &what);
                    // The served log also names its client (checked by inspect).
                    let client = b.iter().position(|r| r.starts_with("metadata iil.client"));
                    b.remove(client.unwrap_or_else(|| panic!("{what}: no client")));
                    assert_eq!(a.len(), b.len(), "{what}");
                    let mut with_feedback = 0;
                    for (a, b) in a.iter().zip(&b) {
                        // The one documented difference: who sent the feedback.
                        let b = b.replace(r#""source":"protocol""#, r#""source":"scripted""#);
                        assert_eq!(*a, b, "{what}");
                        with_feedback += usize::from(a.contains(r#""source":"scripted""#));
                    }
                    assert!(with_feedback > 0, "{what}: no feedback was compared");
                    if !preset.is_empty() && LATE_TEACHERS.contains(&teacher) {
                        reacting_late += 1;
                        late += usize::from(feedback_after_an_end(&a) > 0);
                    }
                    compared += 1;
                }
            }
        }
    }
    assert_eq!(compared, 26);
    // Every late-reacting teacher gave some of its feedback after an episode's end.
    assert_eq!((late, reacting_late), (4, 4));
}

/// The scripted teachers whose person model still answers after an episode's end.
const LATE_TEACHERS: [TeacherKind; 2] = [TeacherKind::ActionCorrector, TeacherKind::StateCorrector];

/// The records of `run` taught in-process and through the daemon by the external scripted
/// teacher (lockstep).
fn served_and_in_process(run: &ResolvedRun, out: &Path, what: &str) -> (Vec<String>, Vec<String>) {
    let (_, in_process) = Session::scripted(run.clone(), Vec::new(), &run.log_path)
        .unwrap()
        .run()
        .unwrap();
    let socket = out.join("teach.sock");
    let daemon = serve(run.clone(), &socket, Clock::Lockstep, None);
    wait_for(&socket);
    let stream = UnixStream::connect(&socket).unwrap();
    let taught = daemon::teach(run, stream.try_clone().unwrap(), stream)
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(taught.errors.is_empty(), "{what}: {:?}", taught.errors);
    let served = daemon.join().unwrap().unwrap().log_path;
    assert!(!socket.exists(), "{what}: the socket was not removed");
    let clients = iil_teach::log::inspect(&served).unwrap().clients;
    let named = format!("iil-teach teacher ({}, preset ", run.teacher_kind);
    assert!(
        clients.len() == 1 && clients[0].0.starts_with(&named) && clients[0].1 == "1",
        "{what}: inspect shows {clients:?}"
    );
    (
        records(&in_process),
        records(&std::fs::read(&served).unwrap()),
    )
}

/// Feedback events of a log's records that no transition carries: those given at the ticks
/// after a training episode's end.
fn feedback_after_an_end(records: &[String]) -> usize {
    let count = |prefix: &str, has: &str| {
        records
            .iter()
            .filter(|r| r.starts_with(prefix) && r.contains(has))
            .count()
    };
    let events =
        count("/iil/feedback ", r#""correction""#) + count("/iil/feedback ", r#""intervention""#);
    events - count("/iil/transition ", r#""source":"scripted""#)
}

fn cartpole(out: &Path, extra: &str) -> ResolvedRun {
    resolve(
        &format!("episodes = 2\neval_episodes = 1\ntest_episodes = 1\n{extra}"),
        out,
    )
}

#[test]
fn the_socket_is_private_takes_one_teacher_and_is_removed_on_exit() {
    let out = dir("socket");
    let socket = out.join("s.sock");
    let run = cartpole(&out, "");
    let path = run.log_path.clone();
    let daemon = serve(run, &socket, Clock::Lockstep, None);
    wait_for(&socket);
    let mode = std::fs::metadata(&socket).unwrap().permissions().mode();
    assert_eq!(mode & 0o777, 0o600, "mode {mode:o}");
    let mut first = Client::connect(&socket);
    assert!(matches!(first.recv(), Some(DaemonMessage::Ready(_))));
    let mut second = Client::connect(&socket);
    match second.recv() {
        Some(DaemonMessage::Error(e)) => {
            assert_eq!((e.code, e.line), (ErrorCode::Busy, None));
        }
        other => panic!("the second client got {other:?}"),
    }
    assert!(second.recv().is_none(), "the second client was not closed");
    let executed = first.step_to_the_end();
    daemon.join().unwrap().unwrap();
    assert!(!socket.exists());
    let (steps, end) = transitions(&path);
    assert!(end.complete);
    assert_eq!(steps.len() as u64, executed);
}

/// Reads until a message matching `want` comes; panics on an error reply.
fn until(client: &mut Client, want: impl Fn(&DaemonMessage) -> bool) -> DaemonMessage {
    loop {
        match client.recv() {
            Some(DaemonMessage::Error(e)) => panic!("error reply: {e}"),
            Some(m) if want(&m) => return m,
            Some(_) => {}
            None => panic!("the daemon closed the connection"),
        }
    }
}

fn observation(client: &mut Client) -> iil_teach::protocol::ObservationMessage {
    match until(client, |m| matches!(m, DaemonMessage::Observation(_))) {
        DaemonMessage::Observation(o) => o,
        _ => unreachable!(),
    }
}

#[test]
fn control_messages_status_pause_checkpoint_reset_and_shutdown() {
    let out = dir("control");
    let socket = out.join("c.sock");
    let run = cartpole(&out, "");
    let path = run.log_path.clone();
    let daemon = serve(run, &socket, Clock::Lockstep, None);
    let mut c = Client::connect(&socket);

    let o = observation(&mut c);
    assert_eq!((o.phase, o.episode, o.step), (Phase::Train, 0, 0));
    c.send(br#"{"type":"status"}"#);
    let DaemonMessage::Status(s) = until(&mut c, |m| matches!(m, DaemonMessage::Status(_))) else {
        unreachable!()
    };
    assert_eq!(
        (s.phase, s.episode, s.step, s.global_step, s.paused),
        (Phase::Train, 0, 0, 0, false)
    );
    c.send(br#"{"type":"step","step":0}"#);

    // Pause: the step finishes, then nothing until resume; status and checkpoint meanwhile.
    observation(&mut c);
    c.send(br#"{"type":"pause"}"#);
    c.send(br#"{"type":"step","step":1}"#);
    until(
        &mut c,
        |m| matches!(m, DaemonMessage::Executed(e) if e.step == 1),
    );
    assert!(
        c.recv_within(Duration::from_millis(300)).is_none(),
        "a paused daemon went on"
    );
    c.send(br#"{"type":"status"}"#);
    let DaemonMessage::Status(s) = until(&mut c, |m| matches!(m, DaemonMessage::Status(_))) else {
        unreachable!()
    };
    assert!(s.paused && s.global_step == 2, "{s:?}");
    c.send(br#"{"type":"checkpoint"}"#);
    c.send(br#"{"type":"resume"}"#);

    // Reset: the episode ends after step 2.
    let o = observation(&mut c);
    assert_eq!(o.step, 2);
    c.send(br#"{"type":"reset"}"#);
    let DaemonMessage::EpisodeEnd(e) = until(&mut c, |m| matches!(m, DaemonMessage::EpisodeEnd(_)))
    else {
        unreachable!()
    };
    assert_eq!((e.phase, e.episode, e.length), (Phase::Train, 0, 3));

    // No teacher in the evaluation: feedback is refused, the session goes on.
    let o = observation(&mut c);
    assert_eq!(o.phase, Phase::Eval);
    c.send(format!(r#"{{"type":"feedback","step":{},"h":[1]}}"#, o.step).as_bytes());
    match c.recv() {
        Some(DaemonMessage::Error(e)) => {
            assert_eq!((e.code, e.line), (ErrorCode::NotAllowed, Some(9)))
        }
        other => panic!("{other:?}"),
    }
    c.send(format!(r#"{{"type":"step","step":{}}}"#, o.step).as_bytes());
    let mut executed = 3; // train steps 0, 1, 2
    loop {
        let o = c.next_observation(&mut executed).unwrap();
        if o.phase == Phase::Train {
            break;
        }
        c.send(format!(r#"{{"type":"step","step":{}}}"#, o.step).as_bytes());
    }
    // Shutdown at the second training episode's first step: it finishes, the log closes.
    c.send(br#"{"type":"shutdown"}"#);
    while let Some(m) = c.recv() {
        executed += u64::from(matches!(m, DaemonMessage::Executed(_)));
    }
    let summary = daemon.join().unwrap().unwrap();
    assert_eq!(summary.training.len(), 1);
    let (steps, end) = transitions(&path);
    assert!(end.complete);
    assert_eq!(steps.len() as u64, executed);
    assert_eq!(
        steps.last().map(|t| (t.phase, t.episode, t.step)),
        Some((Phase::Train, 1, 0))
    );
    assert_eq!(
        attachments(&path),
        [
            "checkpoint.safetensors",
            "checkpoint.progress.json",
            "agent.safetensors"
        ]
    );
}

#[test]
fn a_resumed_session_continues_from_the_last_checkpoint_into_a_new_log() {
    let out = dir("resume");
    let socket = out.join("r.sock");
    let run = resolve("episodes = 3\neval_episodes = 1\ntest_episodes = 1\n", &out);
    let path = run.log_path.clone();
    let daemon = serve(run.clone(), &socket, Clock::Lockstep, None);
    // Step through training episode 0 and its evaluation; checkpoint at episode 1's start.
    Client::connect(&socket).checkpoint_at_train_episode(1);
    let first = daemon.join().unwrap().unwrap();
    assert_eq!(first.training.len(), 1);
    let checkpoint = daemon::read_checkpoint(&path).unwrap();
    assert_eq!(checkpoint.progress.episodes[Phase::Train as usize], 2);

    // A different config is refused, naming the key.
    let other = resolve(
        "episodes = 3\neval_episodes = 1\ntest_episodes = 1\nseed = 4\n",
        &out,
    );
    let e = daemon::serve(
        other,
        &ServeOptions {
            transport: Transport::Socket(out.join("never.sock")),
            clock: Clock::Lockstep,
            resume: Some(path.clone()),
            watch: Vec::new(),
        },
        Arc::new(AtomicBool::new(false)),
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("`name`") || e.to_string().contains("`seed`"),
        "{e}"
    );

    let daemon = serve(run.clone(), &socket, Clock::Lockstep, Some(path.clone()));
    let executed = Client::connect(&socket).step_to_the_end();
    let resumed = daemon.join().unwrap().unwrap();
    let new_path = daemon::resumed_path(&run, &checkpoint.progress);
    assert_eq!(resumed.log_path, new_path);
    assert_ne!(new_path, path);
    // The finished episode's record is kept; the cut episode 1 counts as done; episode 2 runs.
    assert_eq!(resumed.training.len(), 2);
    assert_eq!(resumed.training[0], first.training[0]);
    assert_eq!(resumed.training[1].episode, 3);
    let (steps, end) = transitions(&new_path);
    assert!(end.complete);
    assert_eq!(steps.len() as u64, executed);
    let train: Vec<u64> = steps
        .iter()
        .filter(|t| t.phase == Phase::Train)
        .map(|t| t.episode)
        .collect();
    assert!(
        !train.is_empty() && train.iter().all(|&e| e == 2),
        "{train:?}"
    );
    assert!(
        steps
            .iter()
            .filter(|t| t.phase == Phase::Eval)
            .all(|t| t.episode == 1)
    );
}

#[test]
fn resume_loads_the_agent_state_and_the_counters() {
    let out = dir("resume-state");
    let run = resolve("episodes = 3\neval_episodes = 1\ntest_episodes = 0\n", &out);
    let path = run.log_path.clone();
    let mut a = Session::scripted(run.clone(), Vec::new(), &path).unwrap();
    a.train_episode().unwrap();
    let progress = a.progress();
    let state = a.agent().save().unwrap();
    let mut b = Session::scripted(run, Vec::new(), &path).unwrap();
    assert_ne!(b.agent().save().unwrap(), state);
    b.resume(&progress, &state).unwrap();
    assert_eq!(b.agent().save().unwrap(), state);
    assert_eq!(b.progress(), progress);
    assert_eq!(b.train_episodes_started(), 1);
}

#[test]
fn the_realtime_clock_ticks_applies_keys_and_logs_its_jitter() {
    let out = dir("realtime");
    let socket = out.join("t.sock");
    let run = cartpole(&out, "");
    let path = run.log_path.clone();
    let begin = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    let daemon = serve(run, &socket, Clock::Realtime { hz: 50.0 }, None);
    let mut c = Client::connect(&socket);
    let mut n = 0;
    let mut refused = 0;
    while let Some(m) = c.recv() {
        match m {
            DaemonMessage::Observation(o) if o.phase == Phase::Train && o.episode == 0 => {
                n += 1;
                match n {
                    2 => c.send(br#"{"type":"key","key":"left","event":"press"}"#),
                    3 => c.send(format!(r#"{{"type":"step","step":{}}}"#, o.step).as_bytes()),
                    5 => c.send(br#"{"type":"key","key":"left","event":"release"}"#),
                    _ => {}
                }
            }
            DaemonMessage::Error(e) => {
                assert_eq!(e.code, ErrorCode::NotAllowed, "{e}");
                refused += 1;
            }
            _ => {}
        }
    }
    daemon.join().unwrap().unwrap();
    assert_eq!(refused, 1, "`step` is refused with the realtime clock");
    let (steps, end) = transitions(&path);
    assert!(end.complete);
    let keyed = steps
        .iter()
        .filter(|t| {
            t.feedback.as_ref().is_some_and(|f| {
                matches!(
                    f,
                    iil_teach::records::AppliedFeedback::ActionCorrection {
                        source: FeedbackSource::Keyboard,
                        ..
                    }
                )
            })
        })
        .count();
    assert!(keyed >= 2, "{keyed} steps had the held key's feedback");

    // Log times are wall time, a tick apart; every episode's jitter is logged.
    let mut times = Vec::new();
    let mut clocks = Vec::new();
    let (mut key_events, mut applied) = (0, 0);
    scan(std::fs::File::open(&path).unwrap(), |item| {
        match item {
            Item::Message(m) if m.channel.topic == "/iil/transition" => times.push(m.log_time),
            Item::Message(m) if m.channel.topic == "/iil/feedback" => {
                let text = String::from_utf8_lossy(&m.data).to_string();
                assert!(text.contains(r#""source":"keyboard""#), "{text}");
                key_events += usize::from(text.contains(r#""kind":"key""#));
                applied += usize::from(!text.contains(r#""kind":"key""#));
            }
            Item::Metadata(m) if m.name == "iil.clock" => clocks.push(m.metadata),
            _ => {}
        }
        Ok(())
    })
    .unwrap();
    assert!(
        times[0] >= begin,
        "log time {} is not wall time (≥ {begin})",
        times[0]
    );
    // Training steps are paced at the clock; evaluation and test steps run as fast as the
    // machine goes (no one watches them).
    let spans = |phase: Phase| -> Vec<u64> {
        let mut spans: Vec<u64> = steps
            .windows(2)
            .zip(times.windows(2))
            .filter(|(s, _)| s[0].phase == phase && s[1].phase == phase)
            .filter(|(s, _)| s[0].episode == s[1].episode)
            .map(|(_, t)| t[1] - t[0])
            .collect();
        spans.sort_unstable();
        spans
    };
    let median = |s: &[u64]| s[s.len() / 2];
    let train = spans(Phase::Train);
    assert!(
        (15_000_000..30_000_000).contains(&median(&train)),
        "median training tick {} ns",
        median(&train)
    );
    let eval = spans(Phase::Eval);
    assert!(
        median(&eval) < 5_000_000,
        "evaluation steps are not paced: median {} ns",
        median(&eval)
    );
    assert_eq!(key_events, 2, "the press and the release on /iil/feedback");
    assert_eq!(
        applied, keyed,
        "one feedback event per step the key corrected"
    );
    assert_eq!(
        clocks.len(),
        5,
        "2 training, 2 evaluation and 1 test episode"
    );
    let ticks: u64 = clocks
        .iter()
        .map(|c| c["ticks"].parse::<u64>().unwrap())
        .sum();
    let paced = steps.iter().filter(|t| t.phase == Phase::Train).count();
    assert_eq!(ticks, paced as u64, "one tick per training step");
    for c in &clocks {
        let p = |k: &str| c[k].parse::<u64>().unwrap();
        assert!(
            p("jitter_p50_ns") <= p("jitter_p99_ns") && p("jitter_p99_ns") <= p("jitter_max_ns")
        );
        assert_eq!(c["hz"], "50");
    }
}

#[test]
fn a_persons_client_starts_episodes_watches_phases_and_sees_scenes() {
    let out = dir("person-client");
    let socket = out.join("p.sock");
    let run = cartpole(&out, "");
    let path = run.log_path.clone();
    let daemon = serve(run, &socket, Clock::Realtime { hz: 100.0 }, None);
    let mut c = Client::connect(&socket);
    c.send(br#"{"type":"hello","protocol":1,"client":"t","scenes":true,"wait_for_start":true}"#);
    c.send(br#"{"type":"watch","phases":["eval"]}"#);
    let (mut waits, mut finished) = (Vec::new(), None);
    let mut scenes = std::collections::BTreeMap::<Phase, (usize, usize)>::new();
    let mut first_after_wait = None;
    while let Some(m) = c.recv() {
        match m {
            DaemonMessage::Waiting { episode } => {
                waits.push(episode);
                // Held until the start: nothing is executed meanwhile.
                let held = c.recv_within(Duration::from_millis(150));
                assert!(held.is_none(), "the daemon went on while waiting: {held:?}");
                c.send(br#"{"type":"resume"}"#);
                first_after_wait = Some(episode);
            }
            DaemonMessage::Observation(o) => {
                let seen = scenes.entry(o.phase).or_default();
                seen.0 += 1;
                seen.1 += usize::from(o.scene.is_some());
            }
            DaemonMessage::Executed(e) if first_after_wait.take().is_some() => {
                assert_eq!(
                    (e.phase, e.step),
                    (Phase::Train, 0),
                    "the waiting step runs first"
                );
            }
            DaemonMessage::Finished(f) => finished = Some(f),
            _ => {}
        }
    }
    daemon.join().unwrap().unwrap();
    assert_eq!(waits, [0, 1], "one start per training episode");
    // Scenes come with the paced phases: training and the watched evaluations, not the tests.
    let (train, eval, test) = (
        scenes[&Phase::Train],
        scenes[&Phase::Eval],
        scenes[&Phase::Test],
    );
    assert_eq!(train.0, train.1, "every training observation has its scene");
    assert_eq!(eval.0, eval.1, "the watched evaluation's too");
    assert_eq!(test.1, 0, "the unwatched test episode's none");
    let finished = finished.expect("`finished` before the connection closes");
    assert_eq!((finished.episodes, finished.test_returns.len()), (2, 1));
    // The watched evaluation steps were paced at the clock, the test steps not.
    let (steps, _) = transitions(&path);
    let times = support::topic::<serde_json::Value>(&path, "/iil/transition");
    let span = |phase: Phase| {
        let at: Vec<u64> = steps
            .iter()
            .zip(&times)
            .filter(|(s, _)| s.phase == phase && s.episode == 0)
            .map(|(_, (t, _))| *t)
            .collect();
        (at[at.len() - 1] - at[0]) / (at.len() as u64 - 1).max(1)
    };
    assert!(
        span(Phase::Eval) >= 8_000_000,
        "eval paced: {} ns a step",
        span(Phase::Eval)
    );
    assert!(
        span(Phase::Test) < 4_000_000,
        "test unpaced: {} ns a step",
        span(Phase::Test)
    );
}
