//! The teaching side of iil: the daemon's protocol, a person's keys, the person model of the
//! scripted teachers, and the MCAP log of a run.
//!
//! ```
//! use iil_envs::{Action, Key, Keys};
//! use iil_teach::person::{Person, PersonModel, Signal, View};
//!
//! // The `person` preset: p = 0.6, dead zone 0.1, 10% errors, 10 steps of reaction delay.
//! let mut person = Person::new(PersonModel::person(), 0);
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

pub mod keys;
pub mod log;
pub mod person;
pub mod protocol;
pub mod records;
