//! Turning one line into a [`TeacherMessage`] the session can use, or into the error reply
//! that names what is wrong with it.

use std::io::BufRead;

use iil_envs::{Action, Space};
use serde_json::Value;

use super::{
    Clock, ErrorCode, ErrorReply, FeedbackSpace, LineReader, PROTOCOL_VERSION, TeacherMessage,
};

/// What the session accepts right now: the state a line is checked against.
#[derive(Clone, Debug)]
pub struct Expect<'a> {
    /// The step awaiting the teacher's answer (`None`: no episode is running).
    pub step: Option<u64>,
    /// The running algorithm's feedback space.
    pub feedback: &'a FeedbackSpace,
    /// The env's action space (for `intervene`).
    pub action_space: &'a Space,
    /// The session's clock.
    pub clock: Clock,
}

/// Parses and checks one line (its 1-based number is `line`).
pub fn decode(line: u64, text: &str, expect: &Expect) -> Result<TeacherMessage, ErrorReply> {
    let message = parse(line, text)?;
    check(&message, expect).map_err(|(code, text)| ErrorReply::at(line, code, text))?;
    Ok(message)
}

/// Reads lines and decodes them: every line yields exactly one message or one error reply.
pub struct Inbox<R> {
    lines: LineReader<R>,
}

impl<R: BufRead> Inbox<R> {
    /// An inbox reading NDJSON lines from `input`.
    pub fn new(input: R) -> Self {
        Inbox {
            lines: LineReader::new(input),
        }
    }

    /// The next line's message or error; `Ok(None)` at the end of the input.
    pub fn next(
        &mut self,
        expect: &Expect,
    ) -> std::io::Result<Option<Result<TeacherMessage, ErrorReply>>> {
        Ok(self
            .lines
            .next_line()?
            .map(|(n, text)| text.and_then(|text| decode(n, text, expect))))
    }
}

fn parse(line: u64, text: &str) -> Result<TeacherMessage, ErrorReply> {
    match serde_json::from_str(text) {
        Ok(message) => Ok(message),
        Err(_) => Err(classify(line, text)),
    }
}

/// Why `text` is not a teacher message, from the outermost problem inwards.
fn classify(line: u64, text: &str) -> ErrorReply {
    let err = |code, message: String| ErrorReply::at(line, code, message);
    let value: Value = match serde_json::from_str(text) {
        Ok(value) => value,
        Err(e) if has_non_finite_literal(text) || is_out_of_range(&e) => {
            return err(
                ErrorCode::NotFinite,
                format!("NaN, infinite or too large number ({e}); JSON numbers must be finite"),
            );
        }
        Err(_) if text.trim().is_empty() => {
            return err(
                ErrorCode::BadJson,
                "empty line; expected a JSON object".into(),
            );
        }
        Err(e) => return err(ErrorCode::BadJson, format!("not valid JSON: {e}")),
    };
    let Value::Object(object) = &value else {
        return err(
            ErrorCode::BadJson,
            format!("expected a JSON object, got {}", kind(&value)),
        );
    };
    let kind = match object.get("type") {
        Some(Value::String(kind)) => kind.as_str(),
        Some(other) => {
            let message = format!("field \"type\" must be a string, got {other}");
            return err(ErrorCode::MissingType, message);
        }
        None => return err(ErrorCode::MissingType, "no field \"type\"".into()),
    };
    if !TeacherMessage::TYPES.contains(&kind) {
        let message = format!(
            "unknown message type {kind:?}; known types: {}",
            TeacherMessage::TYPES.join(", ")
        );
        return err(ErrorCode::UnknownType, message);
    }
    match serde_json::from_value::<TeacherMessage>(value.clone()) {
        Err(e) => err(ErrorCode::BadField, format!("{kind}: {e}")),
        // The first parse failed where a `Value` round trip succeeds: serde_json's own limits.
        Ok(_) => err(ErrorCode::BadJson, format!("{kind}: cannot be parsed")),
    }
}

fn kind(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// A bare (unquoted) `NaN`, `Infinity` or `inf` token, as other JSON writers emit for
/// non-finite numbers (with or without a sign).
fn has_non_finite_literal(text: &str) -> bool {
    let bytes = text.as_bytes();
    let (mut in_string, mut escaped) = (false, false);
    for (i, &b) in bytes.iter().enumerate() {
        if in_string {
            match (escaped, b) {
                (true, _) => escaped = false,
                (false, b'\\') => escaped = true,
                (false, b'"') => in_string = false,
                _ => {}
            }
            continue;
        }
        if b == b'"' {
            in_string = true;
            continue;
        }
        let rest = &bytes[i..];
        if ["NaN", "nan", "Infinity", "infinity", "inf"]
            .iter()
            .any(|l| rest.starts_with(l.as_bytes()))
        {
            return true;
        }
    }
    false
}

fn is_out_of_range(e: &serde_json::Error) -> bool {
    e.to_string().contains("number out of range")
}

type Refusal = (ErrorCode, String);

/// The session-dependent checks of a syntactically valid message.
fn check(message: &TeacherMessage, expect: &Expect) -> Result<(), Refusal> {
    if let Some(step) = message.step() {
        check_step(step, expect.step)?;
    }
    match message {
        TeacherMessage::Hello { protocol, .. } if *protocol != PROTOCOL_VERSION => Err((
            ErrorCode::ProtocolVersion,
            format!("protocol version {protocol} is not supported; this daemon speaks {PROTOCOL_VERSION}"),
        )),
        TeacherMessage::Feedback { h, .. } => check_h(h, expect.feedback),
        TeacherMessage::Intervene { action, .. } => match expect.feedback {
            FeedbackSpace::Intervention => check_action(action, expect.action_space),
            _ => Err((
                ErrorCode::NotAllowed,
                "intervene: the running algorithm takes corrections (`feedback`), not interventions".into(),
            )),
        },
        TeacherMessage::Step { .. } if expect.clock != Clock::Lockstep => Err((
            ErrorCode::NotAllowed,
            "step: only the lockstep clock waits for `step`; with the realtime clock send nothing".into(),
        )),
        _ => Ok(()),
    }
}

fn check_step(step: u64, current: Option<u64>) -> Result<(), Refusal> {
    match current {
        Some(current) if current == step => Ok(()),
        Some(current) => Err((
            ErrorCode::WrongStep,
            format!("step {step} is not the current step {current}"),
        )),
        None => Err((
            ErrorCode::WrongStep,
            format!("step {step}: no episode is running"),
        )),
    }
}

fn check_h(h: &[Option<f32>], space: &FeedbackSpace) -> Result<(), Refusal> {
    let names = match space {
        FeedbackSpace::Action { names } => names,
        FeedbackSpace::State { features } => features,
        FeedbackSpace::DiscreteAction { n } => return check_discrete_h(h, *n),
        FeedbackSpace::Intervention => {
            return Err((
                ErrorCode::NotAllowed,
                "feedback: the running algorithm takes interventions (`intervene`), not corrections".into(),
            ));
        }
    };
    if h.len() != names.len() {
        return Err((
            ErrorCode::WrongLength,
            format!(
                "h has {} components, expected {} ({})",
                h.len(),
                names.len(),
                names.join(", ")
            ),
        ));
    }
    check_finite("h", h.iter().flatten().copied())?;
    match h
        .iter()
        .zip(names)
        .find(|(x, _)| x.is_some_and(|x| x.abs() > 1.0))
    {
        Some((x, name)) => Err((
            ErrorCode::OutOfRange,
            format!("h[{name}] = {} is outside [-1, 1]", x.unwrap_or_default()),
        )),
        None => Ok(()),
    }
}

/// A discrete correction is `[k]`, one action index: a wrong count is `wrong_length`, a
/// component that is no index (`null`, a fraction, k ≥ n) `out_of_range`.
fn check_discrete_h(h: &[Option<f32>], n: usize) -> Result<(), Refusal> {
    let not_an_index = |shown: String| {
        let message = format!(
            "h = [{shown}] is not an action index of Discrete({n}); a discrete correction is [k] with k in 0..{n}"
        );
        Err((ErrorCode::OutOfRange, message))
    };
    let k = match h {
        [Some(k)] => *k,
        [None] => return not_an_index("null".into()),
        _ => {
            let message = format!(
                "h has {} components; a discrete correction is [k], one action index of Discrete({n})",
                h.len()
            );
            return Err((ErrorCode::WrongLength, message));
        }
    };
    check_finite("h", [k])?;
    if k.fract() != 0.0 || k < 0.0 || k >= n as f32 {
        return not_an_index(k.to_string());
    }
    Ok(())
}

fn check_action(action: &Action, space: &Space) -> Result<(), Refusal> {
    match (space, action) {
        (Space::Discrete { n }, Action::Discrete(k)) if k >= n => Err((
            ErrorCode::OutOfRange,
            format!("action {k} is not an action index of Discrete({n})"),
        )),
        (Space::Discrete { .. }, Action::Discrete(_)) => Ok(()),
        (Space::Box { low, .. }, Action::Continuous(a)) if a.len() != low.len() => Err((
            ErrorCode::WrongLength,
            format!("action has {} components, expected {}", a.len(), low.len()),
        )),
        (Space::Box { low, high }, Action::Continuous(a)) => {
            check_finite("action", a.iter().copied())?;
            check_in_box(a, low, high)
        }
        (space, action) => Err((
            ErrorCode::BadField,
            format!("action {action} does not fit the action space {space}"),
        )),
    }
}

/// An intervention is an action the env could be stepped with: each component in its box
/// (an action outside is refused, not clipped, so the log holds what the teacher sent).
fn check_in_box(a: &[f32], low: &[f32], high: &[f32]) -> Result<(), Refusal> {
    for (i, ((&x, &lo), &hi)) in a.iter().zip(low).zip(high).enumerate() {
        if !(lo..=hi).contains(&x) {
            return Err((
                ErrorCode::OutOfRange,
                format!("action[{i}] = {x} is outside the action box ([{lo}, {hi}] there)"),
            ));
        }
    }
    Ok(())
}

fn check_finite(field: &str, values: impl IntoIterator<Item = f32>) -> Result<(), Refusal> {
    match values.into_iter().enumerate().find(|(_, x)| !x.is_finite()) {
        Some((i, x)) => Err((
            ErrorCode::NotFinite,
            format!("{field}[{i}] = {x} is not finite (a number too large for f32?)"),
        )),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_literals_are_found_outside_strings_only() {
        assert!(has_non_finite_literal(r#"{"h":[NaN,0]}"#));
        assert!(has_non_finite_literal(r#"{"h":[-Infinity]}"#));
        assert!(has_non_finite_literal(r#"{"h":[1,inf]}"#));
        assert!(!has_non_finite_literal(r#"{"key":"info","x":"NaN"}"#));
        assert!(!has_non_finite_literal(r#"{"s":"a \" NaN"}"#));
        assert!(has_non_finite_literal(r#"{"s":"a \\", NaN]"#));
        assert!(!has_non_finite_literal(r#"{"type":"key","key":"inf"#));
    }
}
