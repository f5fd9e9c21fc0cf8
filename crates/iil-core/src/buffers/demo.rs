//! `DemoBuffer`: the (state, label) pairs the policy is trained on; FIFO with capacity K.

use rand_pcg::Pcg64;

use super::{ring::Ring, sample_indices};

/// Pairs (o_t, a_label) of Table 3.1 / the demo buffer D of Table 4.1. Labels are stored as
/// policy target vectors (one-hot for discrete actions).
#[derive(Clone, Debug, PartialEq)]
pub struct DemoBuffer {
    states: Ring,
    labels: Ring,
    indices: Vec<usize>,
}

impl DemoBuffer {
    /// An empty buffer of `capacity` pairs of `state_dim` and `label_dim` values.
    pub fn new(state_dim: usize, label_dim: usize, capacity: usize) -> Self {
        DemoBuffer {
            states: Ring::new(state_dim, capacity),
            labels: Ring::new(label_dim, capacity),
            indices: Vec::new(),
        }
    }

    /// Number of pairs held.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// True when no pair is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Appends a pair; the oldest goes out when the buffer holds K pairs.
    pub fn push(&mut self, state: &[f32], label: &[f32]) {
        self.states.push(state);
        self.labels.push(label);
    }

    /// The `i`-th pair, oldest first.
    pub fn get(&self, i: usize) -> (&[f32], &[f32]) {
        (self.states.row(i), self.labels.row(i))
    }

    /// Draws `n` pairs uniformly (see [`sample_indices`]) into `states` (`n × state_dim`) and
    /// `labels` (`n × label_dim`). The buffer must not be empty.
    pub fn sample_into(
        &mut self,
        rng: &mut Pcg64,
        n: usize,
        states: &mut [f32],
        labels: &mut [f32],
    ) {
        sample_indices(rng, self.len(), n, &mut self.indices);
        let (sw, lw) = (self.states.width(), self.labels.width());
        for (k, &i) in self.indices.iter().enumerate() {
            states[k * sw..(k + 1) * sw].copy_from_slice(self.states.row(i));
            labels[k * lw..(k + 1) * lw].copy_from_slice(self.labels.row(i));
        }
    }

    /// All states and all labels, oldest first, flat (for checkpoints and fitting).
    pub fn to_flat(&self) -> (Vec<f32>, Vec<f32>) {
        (self.states.to_flat(), self.labels.to_flat())
    }

    /// Appends flat rows of states and labels, oldest first (inverse of [`Self::to_flat`]).
    pub fn extend_flat(&mut self, states: &[f32], labels: &[f32]) {
        let (sw, lw) = (self.states.width(), self.labels.width());
        for (s, l) in states.chunks_exact(sw).zip(labels.chunks_exact(lw)) {
            self.push(s, l);
        }
    }

    /// `(state_dim, label_dim)`.
    pub fn widths(&self) -> (usize, usize) {
        (self.states.width(), self.labels.width())
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    #[test]
    fn fifo_drops_the_oldest() {
        let mut b = DemoBuffer::new(1, 1, 3);
        for i in 0..5 {
            b.push(&[i as f32], &[10.0 * i as f32]);
        }
        assert_eq!(b.len(), 3);
        assert_eq!(b.get(0), (&[2.0][..], &[20.0][..]));
        assert_eq!(b.get(2), (&[4.0][..], &[40.0][..]));
        let (s, l) = b.to_flat();
        assert_eq!((s, l), (vec![2.0, 3.0, 4.0], vec![20.0, 30.0, 40.0]));
    }

    #[test]
    fn samples_keep_pairs_together() {
        let mut b = DemoBuffer::new(2, 1, 100);
        for i in 0..50 {
            b.push(&[i as f32, -(i as f32)], &[2.0 * i as f32]);
        }
        let mut rng = Pcg64::seed_from_u64(1);
        let (mut s, mut l) = (vec![0.0; 16], vec![0.0; 8]);
        b.sample_into(&mut rng, 8, &mut s, &mut l);
        for k in 0..8 {
            assert_eq!(s[2 * k + 1], -s[2 * k]);
            assert_eq!(l[k], 2.0 * s[2 * k]);
        }
    }
}
