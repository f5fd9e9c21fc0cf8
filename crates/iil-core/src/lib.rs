//! Networks and interactive imitation learning algorithms.
