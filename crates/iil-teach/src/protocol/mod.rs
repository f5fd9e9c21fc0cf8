//! The daemon's NDJSON protocol (`docs/protocol.md`): one JSON object per line, each with a
//! `"type"`. Teachers send [`TeacherMessage`]s, the daemon sends [`DaemonMessage`]s. Every line
//! the daemon cannot use is answered with one [`ErrorReply`] and reading goes on.
//!
//! ```
//! use iil_envs::Space;
//! use iil_teach::protocol::{Clock, ErrorCode, Expect, FeedbackSpace, Inbox, TeacherMessage};
//!
//! let feedback = FeedbackSpace::Action { names: vec!["force".into()] };
//! let action_space = Space::uniform_box(1, -1.0, 1.0);
//! let expect = Expect { step: Some(7), feedback: &feedback, action_space: &action_space,
//!                       clock: Clock::Lockstep };
//! let input = "{\"type\":\"feedback\",\"step\":7,\"h\":[1]}\n{\"type\":\"feedback\",\"step\":6,\"h\":[1]}\n";
//! let mut inbox = Inbox::new(input.as_bytes());
//! assert_eq!(inbox.next(&expect).unwrap().unwrap(),
//!            Ok(TeacherMessage::Feedback { step: 7, h: vec![Some(1.0)] }));
//! let refused = inbox.next(&expect).unwrap().unwrap().unwrap_err();
//! assert_eq!((refused.code, refused.line), (ErrorCode::WrongStep, Some(2)));
//! ```

mod decode;
mod error;
mod lines;
mod message;

pub use decode::{Expect, Inbox, decode};
pub use error::{ErrorCode, ErrorReply};
pub use lines::LineReader;
pub use message::{
    CheckpointedMessage, Clock, DaemonMessage, ExecutedMessage, FeedbackSpace, FinishedMessage,
    ImageRef, KeyMeaning, LateMessage, ObsPayload, ObservationMessage, Ready, StatusReply,
    TeacherMessage,
};

/// The protocol version this crate speaks (`hello`'s and `ready`'s `"protocol"`).
pub const PROTOCOL_VERSION: u32 = 1;

/// The longest line accepted, in bytes without the newline: 64 KiB.
pub const MAX_LINE_BYTES: usize = 64 * 1024;
