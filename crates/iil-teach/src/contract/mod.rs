//! The teaching contract: what the loop, its teacher and its observers agree on. A
//! [`Teacher`] sees a [`TeacherView`] and answers with feedback; every [`Observer`] (the log,
//! the relay to a remote teacher, a progress display, the teacher itself) is told each
//! [`SessionEvent`] and may answer with [`Requests`]; errors are named by who failed. This
//! module imports nothing of the crate above the typed records and the person model.

mod error;
mod event;
mod teacher;

pub use error::{ConfigError, LogError, RunError, TeacherError};
pub use event::{Frame, Observer, Record, Requests, SessionEvent, StepIndex};
pub use teacher::{Teacher, TeacherView};
