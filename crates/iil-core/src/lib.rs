//! Networks and interactive imitation learning algorithms.

pub mod nn;
