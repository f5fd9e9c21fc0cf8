//! `docs/protocol.md` shows what the code does: every example parses, every refused line gets
//! exactly the documented reply, and every message type and error code is documented.

use std::collections::BTreeSet;

use iil_envs::Space;
use iil_teach::protocol::{
    Clock, DaemonMessage, ErrorCode, ErrorReply, Expect, FeedbackSpace, TeacherMessage, decode,
};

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
    for line in blocks(&doc, "json daemon").concat() {
        let message: DaemonMessage =
            serde_json::from_str(&line).unwrap_or_else(|e| panic!("{line}\n  {e}"));
        let canonical = serde_json::to_string(&message).unwrap();
        assert_eq!(canonical, line, "not in canonical form");
        seen.insert(kind(&line));
    }
    let all = [
        "ready",
        "observation",
        "executed",
        "episode_end",
        "evaluation",
        "error",
        "status",
    ];
    assert_eq!(seen, all.iter().map(|s| s.to_string()).collect());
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
