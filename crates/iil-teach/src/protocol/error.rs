//! The error reply: what the daemon answers to every line it cannot use.

use std::fmt;

use serde::{Deserialize, Serialize};

/// Why a line was refused. Every code is documented with an example in `docs/protocol.md`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// The line is longer than [`MAX_LINE_BYTES`](super::MAX_LINE_BYTES).
    LineTooLong,
    /// The line is not valid UTF-8.
    InvalidUtf8,
    /// The line is not one JSON object (syntax error, empty line, an array, ...).
    BadJson,
    /// The object has no string field `"type"`.
    MissingType,
    /// `"type"` names no message of the protocol.
    UnknownType,
    /// A field is missing, unknown, or of the wrong type.
    BadField,
    /// A number is NaN or infinite (or too large for its type).
    NotFinite,
    /// A vector has the wrong number of components.
    WrongLength,
    /// A value is outside its range (a correction beyond ±1, a discrete correction or action
    /// that is no action index, an intervention outside the action box).
    OutOfRange,
    /// A step number that is not the current step.
    WrongStep,
    /// A valid message the session cannot take now (`step` with the realtime clock, a
    /// `feedback` when the algorithm takes interventions, ...).
    NotAllowed,
    /// `hello` asked for a protocol version the daemon does not speak.
    ProtocolVersion,
    /// Another teacher is already connected.
    Busy,
}

impl ErrorCode {
    /// The wire name (`"line_too_long"`, ...).
    pub fn name(self) -> String {
        match serde_json::to_value(self) {
            Ok(serde_json::Value::String(name)) => name,
            _ => format!("{self:?}"),
        }
    }
}

/// `{"type":"error","code":...,"message":...,"line":N}`. `line` is the 1-based number of the
/// refused input line; it is absent for errors that concern no line (`busy`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErrorReply {
    /// What kind of problem.
    pub code: ErrorCode,
    /// What was wrong, naming the bad value or field.
    pub message: String,
    /// The 1-based number of the refused line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line: Option<u64>,
}

impl ErrorReply {
    /// A reply about no line (`busy`, a client's own refusal).
    pub fn new(code: ErrorCode, message: impl Into<String>) -> Self {
        ErrorReply {
            code,
            message: message.into(),
            line: None,
        }
    }

    /// An error about input line `line`.
    pub fn at(line: u64, code: ErrorCode, message: impl Into<String>) -> Self {
        ErrorReply {
            code,
            message: message.into(),
            line: Some(line),
        }
    }
}

impl fmt::Display for ErrorReply {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "line {line}: {}: {}", self.code.name(), self.message),
            None => write!(f, "{}: {}", self.code.name(), self.message),
        }
    }
}

impl std::error::Error for ErrorReply {}
