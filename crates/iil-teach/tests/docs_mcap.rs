//! `docs/mcap.md` shows what a real log holds. Each JSON example's info string names its record
//! and the session it was taken from (`json <record> <env> <algorithm> [served|keys]`); the
//! test writes a short log of that session and checks the example against the first record of
//! that name in it that agrees on the example's discriminating fields (phase, feedback kind,
//! …): the same field names at every level, the same JSON types, the same array lengths, the
//! same enum strings, and, for a transition, the rules the doc's text states. The examples'
//! schemas are checked by `tests/python/test_log_schemas.py`.

mod support;

use std::collections::BTreeMap;

use iil_teach::log::{Item, scan};
use iil_teach::protocol::{Clock, DaemonMessage};
use iil_teach::records::Phase;
use iil_teach::session::Session;
use serde_json::Value;
use support::{Client, dir, resolve, serve};

fn doc() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/mcap.md");
    std::fs::read_to_string(path).expect("docs/mcap.md")
}

/// How the session of an example was taught (the last word of its info string).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Mode {
    /// In-process with the algorithm's scripted teacher (`iil-teach run`).
    InProcess,
    /// Through the daemon in lockstep, a client stepping without feedback that checkpoints at
    /// the second training episode's first step and then shuts the session down.
    Served,
    /// Through the daemon at 50 Hz, a client introducing itself as `iil-teach tui` that holds
    /// Left from its second to its fifth observation and then shuts the session down.
    Keys,
}

/// The session an example names.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct SessionName {
    env: String,
    algorithm: String,
    mode: Mode,
}

/// One example of the doc.
#[derive(Clone)]
struct Example {
    /// The record's name in the log: a topic, a metadata record or an attachment.
    record: String,
    session: SessionName,
    value: Value,
}

/// Every fenced block of `doc` whose info string starts with `json `: (info string, the
/// block's lines joined, one JSON value wrapped over lines).
fn json_blocks(doc: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut open: Option<(String, Vec<&str>)> = None;
    for line in doc.lines().map(str::trim) {
        match (&mut open, line.strip_prefix("```")) {
            (None, Some(info)) if info.starts_with("json ") => {
                open = Some((info.to_string(), Vec::new()))
            }
            (Some(_), Some(_)) => {
                let (info, lines) = open.take().unwrap();
                out.push((info, lines.join(" ")));
            }
            (Some((_, lines)), None) => lines.push(line),
            _ => {}
        }
    }
    assert!(open.is_none(), "unclosed block");
    out
}

/// The example of a block: its info string `json <record> <env> <algorithm> [served|keys]`
/// and its text.
fn example(info: &str, text: &str) -> Example {
    let words: Vec<&str> = info.split_whitespace().collect();
    assert!(
        (4..=5).contains(&words.len()),
        "`{info}`: not `json <record> <env> <algorithm> [served|keys]`"
    );
    let mode = match words.get(4).copied() {
        None => Mode::InProcess,
        Some("served") => Mode::Served,
        Some("keys") => Mode::Keys,
        Some(other) => panic!("`{info}`: unknown session {other:?}"),
    };
    let value = serde_json::from_str(text)
        .unwrap_or_else(|e| panic!("`{info}` is not one JSON value: {e}\n{text}"));
    Example {
        record: words[1].to_string(),
        session: SessionName {
            env: words[2].to_string(),
            algorithm: words[3].to_string(),
            mode,
        },
        value,
    }
}

/// The config of every example's session: the defaults for `env` and `algorithm` (9
/// evaluation episodes after each training episode), with a short training and test phase.
fn session_toml(session: &SessionName) -> String {
    format!(
        "env = \"{}\"\nepisodes = 2\ntest_episodes = 1\n[algorithm]\nname = \"{}\"\n",
        session.env, session.algorithm
    )
}

/// The log of `session`, written now.
fn log_of(session: &SessionName) -> Vec<u8> {
    let name = format!("docs-mcap-{}-{}", session.env, session.algorithm);
    let out = dir(&format!("{name}-{:?}", session.mode));
    let run = resolve(&session_toml(session), &out);
    let path = run.log_path.clone();
    let socket = out.join("teach.sock");
    let (clock, client): (Clock, fn(&mut Client)) = match session.mode {
        Mode::InProcess => {
            let (_, bytes) = Session::scripted(run, Vec::new(), &path)
                .unwrap()
                .run()
                .unwrap();
            return bytes;
        }
        Mode::Served => (Clock::Lockstep, checkpoint_at_the_second_episode),
        Mode::Keys => (Clock::Realtime { hz: 50.0 }, hold_left),
    };
    let daemon = serve(run, &socket, clock, None);
    client(&mut Client::connect(&socket));
    daemon.join().unwrap().unwrap();
    std::fs::read(&path).unwrap()
}

/// Steps without feedback up to the second training episode's first step, checkpoints there
/// and shuts the session down.
fn checkpoint_at_the_second_episode(client: &mut Client) {
    let mut executed = 0;
    loop {
        let o = client.next_observation(&mut executed).unwrap();
        if (o.phase, o.episode, o.step) == (Phase::Train, 1, 0) {
            client.send(br#"{"type":"checkpoint"}"#);
            client.send(br#"{"type":"shutdown"}"#);
            break;
        }
        client.send(format!(r#"{{"type":"step","step":{}}}"#, o.step).as_bytes());
    }
    while client.recv().is_some() {}
}

/// Introduces itself as the terminal client, holds Left from the second to the fifth tick of
/// the first training episode and shuts the session down at its eighth.
fn hold_left(client: &mut Client) {
    client.send(br#"{"type":"hello","protocol":1,"client":"iil-teach tui"}"#);
    let mut ticks = 0;
    while let Some(m) = client.recv() {
        if let DaemonMessage::Observation(_) = m {
            ticks += 1;
            match ticks {
                2 => client.send(br#"{"type":"key","key":"left","event":"press"}"#),
                5 => client.send(br#"{"type":"key","key":"left","event":"release"}"#),
                8 => client.send(br#"{"type":"shutdown"}"#),
                _ => {}
            }
        }
    }
}

/// Every record of a log an example can show, in file order, named as the doc names it:
/// messages by topic, metadata records by name (their fields as a JSON object of strings),
/// JSON attachments by name.
fn records(bytes: &[u8]) -> Vec<(String, Value)> {
    let mut out = Vec::new();
    scan(bytes, |item| {
        match item {
            Item::Message(m) => out.push((
                m.channel.topic.clone(),
                serde_json::from_slice(&m.data).unwrap(),
            )),
            Item::Metadata(m) => out.push((m.name, serde_json::to_value(m.metadata).unwrap())),
            Item::Attachment(a) if a.media_type == "application/json" => {
                out.push((a.name.clone(), serde_json::from_slice(&a.data).unwrap()))
            }
            _ => {}
        }
        Ok(())
    })
    .unwrap();
    out
}

/// The fields (JSON pointers) on which a record of `record` must agree with an example to be
/// its counterpart: which kind of record of that name it shows.
fn discriminating(record: &str) -> &'static [&'static str] {
    match record {
        "/iil/transition" => &["/phase", "/feedback/kind"],
        "/iil/feedback" => &["/source", "/signal/kind", "/signal/event"],
        "/iil/episode" | "iil.clock" => &["/phase"],
        _ => &[],
    }
}

/// The first of `records` that is the counterpart of `example`.
fn counterpart<'a>(example: &Example, records: &'a [(String, Value)]) -> Option<&'a Value> {
    let agrees = |real: &Value| {
        discriminating(&example.record)
            .iter()
            .all(|p| real.pointer(p) == example.value.pointer(p))
    };
    records
        .iter()
        .find(|(name, real)| *name == example.record && agrees(real))
        .map(|(_, real)| real)
}

/// Fields whose strings are free (any run, any client name); every other string is an enum
/// value and must be the real one, unless both are numbers (a metadata record's fields).
const FREE_STRINGS: [&str; 2] = ["run", "client"];

/// Where a transition breaks the rules of the doc's text (for the examples' sessions, which
/// have no credit delay or window).
fn transition_rules(t: &Value) -> Vec<String> {
    let mut out = Vec::new();
    let mut rule = |holds: bool, what: &str| {
        if !holds {
            out.push(what.to_string());
        }
    };
    let discrete = t["proposed"].is_number();
    let action = |v: &Value| {
        if discrete {
            v.is_u64()
        } else {
            v.is_array() && v.as_array().map(Vec::len) == t["proposed"].as_array().map(Vec::len)
        }
    };
    rule(
        action(&t["proposed"]) && action(&t["executed"]),
        "actions are an index for a discrete space, an array for a box",
    );
    rule(
        t["expert"].is_null() || action(&t["expert"]),
        "`expert` is an action or null",
    );
    let feedback = &t["feedback"];
    rule(
        feedback.is_null() == t["label"].is_null()
            && feedback.is_null() == t["credited_steps"].is_null(),
        "`label` and `credited_steps` are null exactly without feedback",
    );
    if feedback.is_null() {
        return out;
    }
    let label = t["label"].as_array().cloned().unwrap_or_default();
    let label_action = if discrete {
        label.first().and_then(Value::as_f64).map(Value::from)
    } else {
        Some(Value::Array(label.clone()))
    };
    rule(
        label_action.is_some_and(|a| same_numbers(&a, &t["executed"])),
        "`executed` is `label`'s action when there is feedback",
    );
    rule(!discrete || label.len() == 1, "a discrete label is `[k]`");
    if feedback["kind"] == "action_correction" {
        let h = feedback["h"].as_array().cloned().unwrap_or_default();
        if discrete {
            rule(
                h.len() == 1 && same_numbers(&h[0], &label[0]),
                "a discrete correction's `h` is `[k]`, `label` `[k]`",
            );
        } else {
            rule(
                h.len() == label.len()
                    && h.iter()
                        .all(|c| c.is_null() || c.as_f64().is_some_and(|c| c.abs() <= 1.0)),
                "a box correction's `h` has a component in [−1, 1] or null per dimension",
            );
        }
    }
    rule(
        t["credited_steps"] == Value::from(vec![t["step"].clone()]),
        "`credited_steps` is `[step]` without a credit delay",
    );
    out
}

/// `a` and `b` are the same number, or arrays of the same numbers (f32 precision).
fn same_numbers(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Array(a), Value::Array(b)) => {
            a.len() == b.len() && a.iter().zip(b).all(|(a, b)| same_numbers(a, b))
        }
        _ => match (a.as_f64(), b.as_f64()) {
            (Some(a), Some(b)) => (a - b).abs() <= 1e-6 * a.abs().max(1.0),
            _ => false,
        },
    }
}

/// Where `example` disagrees with the log of its session: the differences, one per line.
fn check(example: &Example, records: &[(String, Value)]) -> Vec<String> {
    let Some(real) = counterpart(example, records) else {
        return vec![format!("the log has no such {} record", example.record)];
    };
    let mut out = Vec::new();
    support::shape::differences(&example.value, real, &FREE_STRINGS, "", &mut out);
    if example.record == "/iil/transition" {
        for broken in transition_rules(&example.value) {
            out.push(format!("the example breaks the rule: {broken}"));
        }
        for broken in transition_rules(real) {
            out.push(format!("the log breaks the doc's rule: {broken} ({real})"));
        }
    }
    out.into_iter()
        .map(|d| format!("{d}\n    the log's record: {real}"))
        .collect()
}

#[test]
fn every_example_of_docs_mcap_agrees_with_a_real_log_of_its_session() {
    let examples: Vec<Example> = json_blocks(&doc())
        .iter()
        .map(|(info, text)| example(info, text))
        .collect();
    let mut logs: BTreeMap<SessionName, Vec<(String, Value)>> = BTreeMap::new();
    let mut wrong = Vec::new();
    for example in &examples {
        let records = logs
            .entry(example.session.clone())
            .or_insert_with(|| records(&log_of(&example.session)));
        for difference in check(example, records) {
            wrong.push(format!(
                "{} of {:?}: {difference}",
                example.record, example.session
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    // Every record the doc describes has an example.
    let shown: Vec<&str> = examples.iter().map(|e| e.record.as_str()).collect();
    for record in [
        "/iil/transition",
        "/iil/feedback",
        "/iil/episode",
        "/iil/evaluation",
        "checkpoint.progress.json",
        "iil.clock",
        "iil.client",
    ] {
        assert!(shown.contains(&record), "no example of {record}");
    }
    a_wrong_example_is_found(&examples, &logs);
}

/// The check finds a discrete correction that is not an index, and a field left out.
fn a_wrong_example_is_found(
    examples: &[Example],
    logs: &BTreeMap<SessionName, Vec<(String, Value)>>,
) {
    let first = |record: &str| {
        let example = examples.iter().find(|e| e.record == record).unwrap();
        (example, &logs[&example.session])
    };
    let (transition, records) = first("/iil/transition");
    let mut wrong = transition.clone();
    wrong.value["feedback"]["h"] = serde_json::json!([0.5]);
    assert!(!check(&wrong, records).is_empty(), "h [0.5] was not found");
    let (client, records) = first("iil.client");
    let mut wrong = client.clone();
    wrong.value.as_object_mut().unwrap().remove("protocol");
    assert!(
        !check(&wrong, records).is_empty(),
        "a missing field was not found"
    );
}
