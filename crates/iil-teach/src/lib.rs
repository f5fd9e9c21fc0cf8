#![warn(missing_docs)]
//! The teaching side of iil: the daemon's protocol ([`protocol`], `docs/protocol.md`), a
//! person's keys ([`keys`]), the person model of the scripted teachers ([`person`]), the typed
//! records of a session ([`records`]), the MCAP log of a run ([`log`], `docs/mcap.md`), videos
//! of its episodes replayed from it ([`replay`]) and the run configs shipped by name
//! ([`configs`]).
//! The binary `iil-teach` is a thin layer over this library.
//!
//! ```
//! use iil_teach::person::{Person, PersonModel, Signal, View};
//!
//! // The `person` preset: p = 0.6, dead zone 0.1, 10% errors, 10 steps of reaction delay.
//! let mut person = Person::new(PersonModel::person(), 0).unwrap();
//! let mut given = 0;
//! for t in 0..1000 {
//!     // The expert's action minus the agent's: the teacher would press "right".
//!     if let Some(Signal::Signs(h)) = person.decide(t, View::Difference(vec![0.5])) {
//!         assert!(h == [1.0] || h == [-1.0]);
//!         given += 1;
//!     }
//! }
//! assert!(given > 500 && given < 700, "{given}");
//! ```

pub mod algorithm;
pub mod configs;
#[cfg(feature = "cli")]
pub mod connection;
pub mod contract;
pub mod convert;
pub mod credit;
pub mod daemon;
pub mod keys;
pub mod log;
pub mod person;
pub mod presets;
pub mod protocol;
pub mod records;
pub mod replay;
pub mod results;
pub mod run_config;
pub mod session;
pub mod teacher;
#[cfg(feature = "cli")]
pub mod tui;
#[cfg(feature = "cli")]
pub mod web;
