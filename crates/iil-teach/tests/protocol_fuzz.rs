//! Fuzzing the protocol: thousands of malformed lines, mixed with valid ones, in one stream.
//! Every malformed line gets exactly one error reply naming its line, with the expected code;
//! every valid line is taken; the session's step advances only on valid answers. The same
//! lines against the live daemon (`serve` over stdin/stdout): each gets its error reply, the
//! daemon keeps running, and the log holds exactly the steps taken.

use iil_envs::Space;
use iil_teach::protocol::{
    Clock, ErrorCode, Expect, FeedbackSpace, Inbox, MAX_LINE_BYTES, TeacherMessage,
};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// What a generated line should produce.
#[derive(Clone, Debug, PartialEq)]
enum Want {
    Valid,
    Refused(&'static [ErrorCode]),
}

const CATEGORIES: [&str; 12] = [
    "valid",
    "truncated json",
    "garbage",
    "unknown type",
    "bad field",
    "wrong length",
    "not finite",
    "out of range",
    "wrong step",
    "oversize",
    "invalid utf-8",
    "not allowed",
];

fn feedback_line(step: u64, h: &[String]) -> String {
    format!(
        r#"{{"type":"feedback","step":{step},"h":[{}]}}"#,
        h.join(",")
    )
}

fn signs(rng: &mut Pcg64Mcg, n: usize) -> Vec<String> {
    (0..n)
        .map(|_| ["-1", "0", "1", "0.25", "null"][rng.random_range(0..5)].to_string())
        .collect()
}

/// One line of category `c` for the session at `step` (feedback of 2 components, lockstep).
fn line_of(rng: &mut Pcg64Mcg, c: usize, step: u64) -> (Vec<u8>, Want) {
    use ErrorCode::*;
    let valid = |rng: &mut Pcg64Mcg| match rng.random_range(0..4) {
        0 => feedback_line(step, &signs(rng, 2)),
        1 => format!(r#"{{"type":"step","step":{step}}}"#),
        2 => r#"{"type":"key","key":"fine_left","event":"release"}"#.to_string(),
        _ => r#"{"type":"status"}"#.to_string(),
    };
    let (text, want): (String, Want) = match CATEGORIES[c] {
        "valid" => (valid(rng), Want::Valid),
        "truncated json" => {
            let full = valid(rng);
            let cut = rng.random_range(0..full.len());
            (full[..cut].to_string(), Want::Refused(&[BadJson]))
        }
        "garbage" => {
            let n = rng.random_range(1..60);
            let s: String = (0..n)
                .map(|_| rng.random_range(0x20u8..0x7f) as char)
                .collect();
            (s, Want::Refused(&[BadJson, NotFinite, MissingType]))
        }
        "unknown type" => {
            let name: String = (0..rng.random_range(1..12))
                .map(|_| rng.random_range(b'a'..=b'z') as char)
                .collect();
            let line = format!(r#"{{"type":"x{name}","step":{step}}}"#);
            (line, Want::Refused(&[UnknownType]))
        }
        "bad field" => {
            let line = match rng.random_range(0..5) {
                0 => format!(r#"{{"type":"feedback","step":{step}}}"#),
                1 => format!(r#"{{"type":"feedback","step":{step},"h":[1,0],"extra":1}}"#),
                2 => format!(r#"{{"type":"feedback","step":"{step}","h":[1,0]}}"#),
                3 => r#"{"type":"key","key":"jump","event":"press"}"#.to_string(),
                _ => r#"{"type":"pause","for":3}"#.to_string(),
            };
            (line, Want::Refused(&[BadField]))
        }
        "wrong length" => {
            let n = [0, 1, 3, 4, 17][rng.random_range(0..5)];
            (
                feedback_line(step, &signs(rng, n)),
                Want::Refused(&[WrongLength]),
            )
        }
        "not finite" => {
            let mut h = signs(rng, 2);
            let bad = [
                "NaN",
                "-NaN",
                "Infinity",
                "-Infinity",
                "1e39",
                "-3.5e38",
                "1e400",
            ];
            h[rng.random_range(0..2)] = bad[rng.random_range(0..bad.len())].to_string();
            (feedback_line(step, &h), Want::Refused(&[NotFinite]))
        }
        "out of range" => {
            let mut h = signs(rng, 2);
            h[rng.random_range(0..2)] = format!(
                "{}",
                rng.random_range(1.001f32..1e6) * [-1.0, 1.0][rng.random_range(0..2)]
            );
            (feedback_line(step, &h), Want::Refused(&[OutOfRange]))
        }
        "wrong step" => {
            let other = loop {
                let s = rng.random_range(0..step + 50);
                if s != step {
                    break s;
                }
            };
            let line = if rng.random_bool(0.5) {
                feedback_line(other, &signs(rng, 2))
            } else {
                format!(r#"{{"type":"step","step":{other}}}"#)
            };
            (line, Want::Refused(&[WrongStep]))
        }
        "oversize" => {
            let pad = MAX_LINE_BYTES + rng.random_range(0..2000);
            let line = format!(r#"{{"type":"status","pad":"{}"}}"#, "p".repeat(pad));
            (line, Want::Refused(&[LineTooLong]))
        }
        "invalid utf-8" => {
            let mut bytes = valid(rng).into_bytes();
            let at = rng.random_range(0..=bytes.len());
            let bad = [0xff, 0xfe, 0x80, 0xc0, 0xbf][rng.random_range(0..5)];
            bytes.insert(at, bad);
            return (bytes, Want::Refused(&[InvalidUtf8]));
        }
        "not allowed" => {
            let line = format!(r#"{{"type":"intervene","step":{step},"action":[0.5,0.5]}}"#);
            (line, Want::Refused(&[NotAllowed]))
        }
        other => unreachable!("category {other}"),
    };
    (text.into_bytes(), want)
}

#[test]
fn thousands_of_malformed_lines_each_get_one_error_and_parsing_goes_on() {
    let mut rng = Pcg64Mcg::seed_from_u64(2026);
    let lines = 12_000;
    let feedback = FeedbackSpace::Action {
        names: vec!["a".into(), "b".into()],
    };
    let space = Space::uniform_box(2, -1.0, 1.0);
    // Generate against the step the session will be at when it reads each line.
    let mut step = 0u64;
    let mut input = Vec::new();
    let mut wants = Vec::new();
    for _ in 0..lines {
        let c = if rng.random_bool(0.3) {
            0
        } else {
            rng.random_range(1..CATEGORIES.len())
        };
        let (bytes, want) = line_of(&mut rng, c, step);
        let advances = want == Want::Valid && {
            let text = String::from_utf8_lossy(&bytes);
            text.contains(r#""type":"feedback""#) || text.contains(r#""type":"step""#)
        };
        step += advances as u64;
        input.extend_from_slice(&bytes);
        input.push(b'\n');
        wants.push((c, want));
    }

    let mut inbox = Inbox::new(input.as_slice());
    let mut step = 0u64;
    let mut replies = vec![0usize; CATEGORIES.len()];
    let mut count = vec![0usize; CATEGORIES.len()];
    let mut n = 0usize;
    loop {
        let e = Expect {
            step: Some(step),
            feedback: &feedback,
            action_space: &space,
            clock: Clock::Lockstep,
        };
        let Some(result) = inbox.next(&e).unwrap() else {
            break;
        };
        let (c, want) = &wants[n];
        n += 1;
        count[*c] += 1;
        match (result, want) {
            (Ok(m), Want::Valid) => {
                if matches!(
                    m,
                    TeacherMessage::Feedback { .. } | TeacherMessage::Step { .. }
                ) {
                    step += 1;
                }
            }
            (Err(reply), Want::Refused(codes)) => {
                assert!(
                    codes.contains(&reply.code),
                    "line {n} ({}): got {reply}",
                    CATEGORIES[*c]
                );
                assert_eq!(reply.line, Some(n as u64));
                assert!(!reply.message.is_empty());
                replies[*c] += 1;
            }
            (got, want) => panic!(
                "line {n} ({}): got {got:?}, wanted {want:?}",
                CATEGORIES[*c]
            ),
        }
    }
    assert_eq!(n, lines, "one result per line");
    for (c, name) in CATEGORIES.iter().enumerate().skip(1) {
        assert!(count[c] > 300, "{name}: only {} lines", count[c]);
        assert_eq!(replies[c], count[c], "{name}");
    }
    let malformed: usize = replies.iter().sum();
    println!(
        "fuzz: {lines} lines, {malformed} malformed, each answered with one error; {} valid",
        count[0]
    );
    for (c, name) in CATEGORIES.iter().enumerate() {
        println!("  {name:<15} {:>5}", count[c]);
    }
}

#[test]
fn the_live_daemon_answers_every_malformed_line_and_loses_no_step() {
    use iil_teach::log::{Item, scan};
    use iil_teach::protocol::DaemonMessage;
    use std::collections::VecDeque;
    use std::io::{BufRead, BufReader, Write};
    use std::process::{Command, Stdio};

    let out = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("live-fuzz");
    let _ = std::fs::remove_dir_all(&out);
    // Reacher-v5 with D-COACH: feedback of 2 components, as the generator writes.
    let mut child = Command::new(env!("CARGO_BIN_EXE_iil-teach"))
        .args([
            "serve",
            "--env",
            "Reacher-v5",
            "--episodes",
            "2",
            "--eval-episodes",
            "1",
        ])
        .args(["--test-episodes", "1", "--name", "fuzzed", "--out"])
        .arg(&out)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let stdout = BufReader::new(child.stdout.take().unwrap());
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    let mut expected: VecDeque<(u64, usize, &'static [ErrorCode])> = VecDeque::new();
    let (mut sent, mut bad, mut errors, mut observations, mut executed) = (0u64, 0, 0, 0u64, 0u64);
    for line in stdout.lines() {
        let line = line.unwrap();
        match serde_json::from_str::<DaemonMessage>(&line).unwrap() {
            DaemonMessage::Observation(o) => {
                observations += 1;
                let mut batch = Vec::new();
                for _ in 0..rng.random_range(0..16) {
                    let c = rng.random_range(1..CATEGORIES.len());
                    let (bytes, Want::Refused(codes)) = line_of(&mut rng, c, o.step) else {
                        unreachable!("categories 1.. are refused")
                    };
                    sent += 1;
                    bad += 1;
                    expected.push_back((sent, c, codes));
                    batch.extend_from_slice(&bytes);
                    batch.push(b'\n');
                }
                sent += 1;
                batch.extend_from_slice(
                    format!(r#"{{"type":"step","step":{}}}"#, o.step).as_bytes(),
                );
                batch.push(b'\n');
                stdin.write_all(&batch).unwrap();
                stdin.flush().unwrap();
            }
            DaemonMessage::Executed(_) => executed += 1,
            DaemonMessage::Error(e) => {
                let (n, c, codes) = expected.pop_front().expect("an error for a valid line");
                assert_eq!(e.line, Some(n), "{e}");
                assert!(codes.contains(&e.code), "line {n} ({}): {e}", CATEGORIES[c]);
                errors += 1;
            }
            _ => {}
        }
    }
    assert!(child.wait().unwrap().success());
    assert!(expected.is_empty(), "{} lines got no reply", expected.len());
    assert_eq!(errors, bad);
    assert!(bad > 1500, "only {bad} malformed lines");
    assert_eq!(executed, observations);
    let mut logged = 0u64;
    let file = std::fs::File::open(out.join("fuzzed.mcap")).unwrap();
    let end = scan(BufReader::new(file), |item| {
        if let Item::Message(m) = item {
            logged += u64::from(m.channel.topic == "/iil/transition");
        }
        Ok(())
    })
    .unwrap();
    assert!(end.complete);
    assert_eq!(
        logged, observations,
        "every step taken is logged, nothing else"
    );
    println!("live fuzz: {bad} malformed lines answered, {observations} steps logged");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, failure_persistence: None, ..ProptestConfig::default() })]

    /// Any bytes at all: one result per line, never a panic, and the line numbers count up.
    #[test]
    fn arbitrary_bytes_yield_one_result_per_line(lines in prop::collection::vec(prop::collection::vec(any::<u8>().prop_filter("no newline", |b| *b != b'\n'), 0..200), 1..20)) {
        let feedback = FeedbackSpace::State { features: vec!["x".into()] };
        let space = Space::Discrete { n: 2 };
        let e = Expect { step: Some(0), feedback: &feedback, action_space: &space, clock: Clock::Lockstep };
        let input: Vec<u8> = lines.iter().flat_map(|l| l.iter().copied().chain([b'\n'])).collect();
        let mut inbox = Inbox::new(input.as_slice());
        let mut n = 0u64;
        while let Some(result) = inbox.next(&e).unwrap() {
            n += 1;
            let bytes = &lines[n as usize - 1];
            let stripped = bytes.strip_suffix(b"\r").unwrap_or(bytes);
            match result {
                Err(reply) => {
                    prop_assert_eq!(reply.line, Some(n));
                    if std::str::from_utf8(stripped).is_err() {
                        prop_assert_eq!(reply.code, ErrorCode::InvalidUtf8);
                    }
                }
                Ok(_) => prop_assert!(std::str::from_utf8(stripped).is_ok()),
            }
        }
        prop_assert_eq!(n as usize, lines.len());
    }

    /// Feedback with arbitrary f32 components: refused exactly when non-finite, of the wrong
    /// length, or outside [-1, 1], with that code.
    #[test]
    fn feedback_values_are_checked(h in prop::collection::vec(any::<f32>(), 0..5)) {
        let feedback = FeedbackSpace::Action { names: vec!["a".into(), "b".into()] };
        let space = Space::uniform_box(2, -1.0, 1.0);
        let e = Expect { step: Some(9), feedback: &feedback, action_space: &space, clock: Clock::Lockstep };
        let text: Vec<String> = h.iter().map(|x| format!("{x:?}")).collect();
        let line = feedback_line(9, &text);
        let got = iil_teach::protocol::decode(1, &line, &e).map_err(|r| r.code);
        let want = if h.iter().any(|x| !x.is_finite()) {
            Err(ErrorCode::NotFinite)
        } else if h.len() != 2 {
            Err(ErrorCode::WrongLength)
        } else if h.iter().any(|x| x.abs() > 1.0) {
            Err(ErrorCode::OutOfRange)
        } else {
            Ok(TeacherMessage::Feedback { step: 9, h: h.iter().map(|&x| Some(x)).collect() })
        };
        prop_assert_eq!(got, want, "{}", line);
    }

    /// Every message a client can build is accepted as it serializes, whatever its values.
    #[test]
    fn serialized_messages_decode_to_themselves(
        step in any::<u64>(),
        h in prop::collection::vec(prop::option::of(-1.0f32..=1.0), 2),
        client in any::<String>(),
        kind in 0..4usize,
    ) {
        let feedback = FeedbackSpace::State { features: vec!["a".into(), "b".into()] };
        let space = Space::uniform_box(2, -1.0, 1.0);
        let e = Expect { step: Some(step), feedback: &feedback, action_space: &space, clock: Clock::Lockstep };
        let message = match kind {
            0 => TeacherMessage::Feedback { step, h },
            1 => TeacherMessage::Step { step },
            2 => TeacherMessage::Hello {
                protocol: 1,
                client: Some(client),
                scenes: false,
                wait_for_start: false,
            },
            _ => TeacherMessage::Checkpoint {},
        };
        let line = serde_json::to_string(&message).unwrap();
        prop_assert_eq!(iil_teach::protocol::decode(1, &line, &e), Ok(message));
    }
}
