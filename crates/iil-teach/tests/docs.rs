//! `docs/protocol.md` shows what the code does: every example parses, the daemon's examples
//! are what a real session of the env they name sends, every refused line gets exactly the
//! documented reply, and every message type and error code is documented.

mod support;

use std::collections::BTreeSet;

use iil_envs::Space;
use iil_teach::algorithm::AlgorithmName;
use iil_teach::daemon::wire;
use iil_teach::protocol::{
    Clock, DaemonMessage, ErrorCode, ErrorReply, Expect, FeedbackSpace, TeacherMessage, decode,
};
use iil_teach::run_config::ResolvedRun;

fn doc() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/protocol.md");
    std::fs::read_to_string(path).expect("docs/protocol.md")
}

/// The lines of every fenced block whose info string is `info`.
fn blocks(doc: &str, info: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut current: Option<Vec<String>> = None;
    for line in doc.lines() {
        match (&mut current, line.trim_start()) {
            (None, l) if l.starts_with("```") && l[3..].trim() == info => {
                current = Some(Vec::new())
            }
            (Some(_), l) if l.starts_with("```") => out.push(current.take().unwrap()),
            (Some(lines), l) if !l.is_empty() => lines.push(l.to_string()),
            _ => {}
        }
    }
    assert!(current.is_none(), "unclosed block");
    out
}

/// The session the examples are written for (the doc says so): LunarLanderContinuous with
/// D-COACH (action components a0, a1), lockstep, waiting for step 7.
fn session<'a>(feedback: &'a FeedbackSpace, space: &'a Space) -> Expect<'a> {
    Expect {
        step: Some(7),
        feedback,
        action_space: space,
        clock: Clock::Lockstep,
    }
}

fn kind(line: &str) -> String {
    let value: serde_json::Value = serde_json::from_str(line).unwrap();
    value["type"].as_str().unwrap().to_string()
}

#[test]
fn teacher_examples_are_accepted_and_cover_every_type() {
    let doc = doc();
    let feedback = FeedbackSpace::Action {
        names: vec!["a0".into(), "a1".into()],
    };
    let intervention = FeedbackSpace::Intervention;
    let space = Space::uniform_box(2, -1.0, 1.0);
    let mut seen = BTreeSet::new();
    for line in blocks(&doc, "json teacher").concat() {
        let expect = if kind(&line) == "intervene" {
            session(&intervention, &space)
        } else {
            session(&feedback, &space)
        };
        if let Err(e) = decode(1, &line, &expect) {
            panic!("{line}\n  refused: {e}");
        }
        seen.insert(kind(&line));
    }
    let all: BTreeSet<String> = TeacherMessage::TYPES
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(seen, all);
}

#[test]
fn daemon_examples_parse_exactly_and_cover_every_type() {
    let doc = doc();
    let mut seen = BTreeSet::new();
    for (_, lines) in daemon_blocks(&doc) {
        for line in lines {
            let message: DaemonMessage =
                serde_json::from_str(&line).unwrap_or_else(|e| panic!("{line}\n  {e}"));
            let canonical = serde_json::to_string(&message).unwrap();
            assert_eq!(canonical, line, "not in canonical form");
            seen.insert(kind(&line));
        }
    }
    let all = [
        "ready",
        "observation",
        "executed",
        "late",
        "episode_end",
        "evaluation",
        "checkpointed",
        "error",
        "status",
        "waiting",
        "finished",
    ];
    assert_eq!(seen, all.iter().map(|s| s.to_string()).collect());
}

/// Which session a daemon example is from: the env, the algorithm, and whether the client
/// introduced itself as a person's client does (`person`: `hello` with `scenes` and
/// `wait_for_start`).
type SessionKind = (String, AlgorithmName, bool);

/// The daemon's example blocks with the session each is from: ```` ```json daemon ENV
/// ALGORITHM [person] ````.
fn daemon_blocks(doc: &str) -> Vec<(SessionKind, Vec<String>)> {
    let mut infos: Vec<&str> = doc
        .lines()
        .filter(|l| l.starts_with("```json daemon"))
        .map(|l| l.trim_start_matches("```"))
        .collect();
    infos.sort();
    infos.dedup();
    let mut out = Vec::new();
    for info in infos {
        let line = info;
        let words: Vec<&str> = info.split_whitespace().collect();
        let (env, algorithm, person) = match words[..] {
            [_, _, env, algorithm] => (env, algorithm, false),
            [_, _, env, algorithm, "person"] => (env, algorithm, true),
            _ => panic!(
                "`{line}`: a daemon example names its session: ```json daemon ENV ALGORITHM [person]"
            ),
        };
        let algorithm = *AlgorithmName::ALL
            .iter()
            .find(|a| a.to_string() == algorithm)
            .unwrap_or_else(|| panic!("`{line}`: unknown algorithm {algorithm}"));
        let lines = blocks(doc, info).concat();
        out.push(((env.to_string(), algorithm, person), lines));
    }
    out
}

/// A session of `env` taught with `algorithm` (one training episode, 9 evaluations, one test
/// episode, 10 ticks of late credit), served over a socket to a client that answers every tick
/// with `step` and at the first observation asks for `status` and a `checkpoint` (a `person`'s
/// client first says `hello` with `scenes` and `wait_for_start`, and answers `waiting` with
/// `resume`): every message the daemon sent, and the run.
fn real_session(
    env: &str,
    algorithm: AlgorithmName,
    person: bool,
) -> (Vec<DaemonMessage>, ResolvedRun) {
    let out = support::dir(&format!("docs-{env}-{algorithm}-{person}"));
    let tips = match algorithm {
        AlgorithmName::Tips => "[algorithm.config.dynamics]\npretraining_steps = 60\n",
        _ => "",
    };
    let toml = format!(
        "env = \"{env}\"\nname = \"lander-dcoach-s0\"\nepisodes = 1\neval_episodes = 9\n\
         test_episodes = 1\ncredit_delay = 10\n[algorithm]\nname = \"{algorithm}\"\n{tips}"
    );
    let run = support::resolve(&toml, &out);
    let socket = out.join("d.sock");
    let daemon = support::serve(run.clone(), &socket, Clock::Lockstep, None);
    let mut client = support::Client::connect(&socket);
    if person {
        client.send(br#"{"type":"hello","protocol":1,"scenes":true,"wait_for_start":true}"#);
    }
    let mut messages = Vec::new();
    let mut asked = false;
    while let Some(m) = client.recv() {
        if matches!(m, DaemonMessage::Waiting { .. }) {
            client.send(br#"{"type":"resume"}"#);
        }
        let answer = match &m {
            DaemonMessage::Observation(o) => Some(o.step),
            DaemonMessage::Late(l) => Some(l.step),
            _ => None,
        };
        if let Some(step) = answer {
            if !std::mem::replace(&mut asked, true) {
                client.send(br#"{"type":"status"}"#);
                client.send(br#"{"type":"checkpoint"}"#);
            }
            client.send(format!(r#"{{"type":"step","step":{step}}}"#).as_bytes());
        }
        messages.push(m);
    }
    daemon.join().unwrap().unwrap();
    (messages, run)
}

/// Fields whose text is free in a daemon example: the run's name, an error's message.
const FREE_STRINGS: [&str; 2] = ["run", "message"];

#[test]
fn daemon_examples_are_what_a_real_session_of_their_env_sends() {
    let doc = doc();
    let mut wrong = Vec::new();
    for ((env, algorithm, person), lines) in daemon_blocks(&doc) {
        let (sent, run) = real_session(&env, algorithm, person);
        for line in lines {
            let example: DaemonMessage = serde_json::from_str(&line).unwrap();
            let real = match &example {
                // The first message, exactly (with the example's clock).
                DaemonMessage::Ready(r) => {
                    let built = iil_envs::make(&run.env, &run.env_options).unwrap();
                    Some(DaemonMessage::Ready(wire::ready(
                        &run,
                        built.as_ref(),
                        r.clock,
                    )))
                }
                // The decoder's replies are checked line by line below.
                DaemonMessage::Error(_) => continue,
                _ => sent.iter().find(|m| same_kind(m, &example)).cloned(),
            };
            let Some(real) = real else {
                wrong.push(format!("{env} {algorithm}: no message like {line}"));
                continue;
            };
            let (a, b) = (json(&example), json(&real));
            let mut differences = Vec::new();
            match example {
                DaemonMessage::Ready(_) if a != b => differences.push("not equal".to_string()),
                DaemonMessage::Ready(_) => {}
                _ => support::shape::differences(&a, &b, &FREE_STRINGS, "", &mut differences),
            }
            if !differences.is_empty() {
                let real = serde_json::to_string(&real).unwrap();
                wrong.push(format!(
                    "{env} {algorithm}: {differences:?}\n  documented: {line}\n  real:       {real}"
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

fn json(message: &DaemonMessage) -> serde_json::Value {
    serde_json::to_value(message).unwrap()
}

/// `real` is a message of `example`'s type and, where it has one, phase.
fn same_kind(real: &DaemonMessage, example: &DaemonMessage) -> bool {
    let (real, example) = (json(real), json(example));
    real["type"] == example["type"] && real["phase"] == example["phase"]
}

/// The refused-line blocks of the doc with the feedback space of the session each is for (the
/// doc says so): D-COACH on LunarLanderContinuous (`a0`, `a1`), D-COACH on LunarLander-v3
/// (Discrete(4)), HG-DAgger on LunarLanderContinuous.
fn refused_blocks() -> [(&'static str, FeedbackSpace); 3] {
    [
        (
            "ndjson refused",
            FeedbackSpace::Action {
                names: vec!["a0".into(), "a1".into()],
            },
        ),
        (
            "ndjson refused discrete_action",
            FeedbackSpace::DiscreteAction { n: 4 },
        ),
        ("ndjson refused intervention", FeedbackSpace::Intervention),
    ]
}

#[test]
fn refused_examples_get_exactly_the_documented_reply() {
    let doc = doc();
    let space = Space::uniform_box(2, -1.0, 1.0);
    let mut wrong = Vec::new();
    for (info, feedback) in refused_blocks() {
        let pairs = blocks(&doc, info).concat();
        assert!(pairs.len() >= 6 && pairs.len() % 2 == 0, "{info}");
        for pair in pairs.chunks(2) {
            let documented: DaemonMessage = serde_json::from_str(&pair[1]).unwrap();
            let DaemonMessage::Error(documented) = documented else {
                panic!("{} is not an error", pair[1])
            };
            let line = documented.line.unwrap();
            let got: ErrorReply = decode(line, &pair[0], &session(&feedback, &space)).unwrap_err();
            if got != documented {
                let actual = serde_json::to_string(&DaemonMessage::Error(got)).unwrap();
                wrong.push(format!(
                    "{info}: {}\n  documented: {}\n  actual:     {actual}",
                    pair[0], pair[1]
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn every_error_code_is_documented() {
    let doc = doc();
    let codes = [
        ErrorCode::LineTooLong,
        ErrorCode::InvalidUtf8,
        ErrorCode::BadJson,
        ErrorCode::MissingType,
        ErrorCode::UnknownType,
        ErrorCode::BadField,
        ErrorCode::NotFinite,
        ErrorCode::WrongLength,
        ErrorCode::OutOfRange,
        ErrorCode::WrongStep,
        ErrorCode::NotAllowed,
        ErrorCode::ProtocolVersion,
        ErrorCode::Busy,
    ];
    for code in codes {
        assert!(
            doc.contains(&format!("`{}`", code.name())),
            "{code:?} is not in the code table"
        );
    }
}
