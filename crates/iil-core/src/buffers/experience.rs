//! `ExperienceBuffer`: transitions (s, a, s') for the forward dynamics model; FIFO.

use super::ring::Ring;

/// The exp-buffer E of Table 4.1. Actions are stored as network vectors (one-hot if discrete).
#[derive(Clone, Debug, PartialEq)]
pub struct ExperienceBuffer {
    states: Ring,
    actions: Ring,
    next_states: Ring,
}

impl ExperienceBuffer {
    /// An empty buffer of `capacity` transitions.
    pub fn new(state_dim: usize, action_dim: usize, capacity: usize) -> Self {
        ExperienceBuffer {
            states: Ring::new(state_dim, capacity),
            actions: Ring::new(action_dim, capacity),
            next_states: Ring::new(state_dim, capacity),
        }
    }

    /// Number of transitions held.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// True when no transition is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Appends (s, a, s'); the oldest goes out when full.
    pub fn push(&mut self, state: &[f32], action: &[f32], next_state: &[f32]) {
        self.states.push(state);
        self.actions.push(action);
        self.next_states.push(next_state);
    }

    /// The `i`-th transition (s, a, s'), oldest first.
    pub fn get(&self, i: usize) -> (&[f32], &[f32], &[f32]) {
        (
            self.states.row(i),
            self.actions.row(i),
            self.next_states.row(i),
        )
    }

    /// `(state_dim, action_dim)`.
    pub fn widths(&self) -> (usize, usize) {
        (self.states.width(), self.actions.width())
    }

    /// All s, a and s', oldest first, flat (for checkpoints).
    pub fn to_flat(&self) -> [Vec<f32>; 3] {
        [
            self.states.to_flat(),
            self.actions.to_flat(),
            self.next_states.to_flat(),
        ]
    }

    /// Appends flat rows (inverse of [`Self::to_flat`]).
    pub fn extend_flat(&mut self, states: &[f32], actions: &[f32], next_states: &[f32]) {
        let (sw, aw) = self.widths();
        for ((s, a), n) in states
            .chunks_exact(sw)
            .zip(actions.chunks_exact(aw))
            .zip(next_states.chunks_exact(sw))
        {
            self.push(s, a, n);
        }
    }
}
