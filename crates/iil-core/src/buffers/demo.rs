//! `DemoBuffer`: the (state, label) pairs the policy is trained on; FIFO with capacity K.

use rand::RngExt;
use rand_pcg::Pcg64;

use super::{ring::Ring, sample_indices};

/// Pairs (o_t, a_label) of Table 3.1 / the demo buffer D of Table 4.1. Labels are stored as
/// policy target vectors (one-hot for discrete actions). Each pair also carries a group, a
/// label of the situation it came from that the caller chooses (the loop: KukaReach's target
/// position), for [`sample_balanced_into`](DemoBuffer::sample_balanced_into).
#[derive(Clone, Debug, PartialEq)]
pub struct DemoBuffer {
    states: Ring,
    labels: Ring,
    /// One value per pair, the group as f32 (exact: groups are `u16`).
    groups: Ring,
    indices: Vec<usize>,
    /// The pairs' indices ordered by (group, index), and each group's `(start, len)` in it,
    /// rebuilt at a balanced draw after a push (`stale`).
    by_group: Vec<usize>,
    spans: Vec<(usize, usize)>,
    stale: bool,
    /// One group's draw.
    within: Vec<usize>,
}

impl DemoBuffer {
    /// An empty buffer of `capacity` pairs of `state_dim` and `label_dim` values.
    pub fn new(state_dim: usize, label_dim: usize, capacity: usize) -> Self {
        DemoBuffer {
            states: Ring::new(state_dim, capacity),
            labels: Ring::new(label_dim, capacity),
            groups: Ring::new(1, capacity),
            indices: Vec::new(),
            by_group: Vec::new(),
            spans: Vec::new(),
            stale: true,
            within: Vec::new(),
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

    /// Appends a pair of `group`; the oldest goes out when the buffer holds K pairs.
    pub fn push(&mut self, state: &[f32], label: &[f32], group: u16) {
        self.states.push(state);
        self.labels.push(label);
        self.groups.push(&[f32::from(group)]);
        self.stale = true;
    }

    /// The `i`-th pair, oldest first.
    pub fn get(&self, i: usize) -> (&[f32], &[f32]) {
        (self.states.row(i), self.labels.row(i))
    }

    /// The group of the `i`-th pair, oldest first.
    pub fn group(&self, i: usize) -> u16 {
        self.groups.row(i)[0] as u16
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
        self.copy_drawn(states, labels);
    }

    /// Draws `n` pairs balanced over the groups in D into `states` and `labels`: each of the
    /// G groups gets ⌊n / G⌋ of the draws, and the n mod G left over go to as many groups in
    /// turn from a random one; within a group the pairs are drawn as
    /// [`sample_into`](DemoBuffer::sample_into) draws them from all of D (without replacement
    /// while the group holds enough). A group of few pairs is thus seen as often as a large
    /// one. With a single group it is a uniform draw. The buffer must not be empty.
    pub fn sample_balanced_into(
        &mut self,
        rng: &mut Pcg64,
        n: usize,
        states: &mut [f32],
        labels: &mut [f32],
    ) {
        if self.stale {
            self.group_pairs();
        }
        let (order, spans) = (&self.by_group, &self.spans);
        let g = spans.len();
        let first = rng.random_range(0..g);
        self.indices.clear();
        for (j, &(start, len)) in spans.iter().enumerate() {
            let extra = (j + g - first) % g < n % g;
            sample_indices(rng, len, n / g + usize::from(extra), &mut self.within);
            self.indices
                .extend(self.within.iter().map(|&k| order[start + k]));
        }
        self.copy_drawn(states, labels);
    }

    /// Orders the pairs by group (`by_group`, `spans`).
    fn group_pairs(&mut self) {
        let groups = &self.groups;
        let group = |i: usize| groups.row(i)[0] as u16;
        self.by_group.clear();
        self.by_group.extend(0..groups.len());
        self.by_group.sort_unstable_by_key(|&i| (group(i), i));
        self.spans.clear();
        for (at, &i) in self.by_group.iter().enumerate() {
            match self.spans.last_mut() {
                Some((_, len)) if group(self.by_group[at - 1]) == group(i) => *len += 1,
                _ => self.spans.push((at, 1)),
            }
        }
        self.stale = false;
    }

    /// The pairs of `self.indices`, in order, into `states` and `labels`.
    fn copy_drawn(&self, states: &mut [f32], labels: &mut [f32]) {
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

    /// The pairs' groups, oldest first, as f32 (for checkpoints).
    pub fn groups_to_flat(&self) -> Vec<f32> {
        self.groups.to_flat()
    }

    /// Appends flat rows of states and labels, oldest first, with their `groups` (as
    /// [`Self::groups_to_flat`] wrote them; `None`: every pair in group 0) — the inverse of
    /// [`Self::to_flat`].
    pub fn extend_flat(&mut self, states: &[f32], labels: &[f32], groups: Option<&[f32]>) {
        let (sw, lw) = (self.states.width(), self.labels.width());
        let pairs = states.chunks_exact(sw).zip(labels.chunks_exact(lw));
        for (i, (s, l)) in pairs.enumerate() {
            self.push(s, l, groups.map_or(0, |g| g[i] as u16));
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
            b.push(&[i as f32], &[10.0 * i as f32], 0);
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
            b.push(&[i as f32, -(i as f32)], &[2.0 * i as f32], 0);
        }
        let mut rng = Pcg64::seed_from_u64(1);
        let (mut s, mut l) = (vec![0.0; 16], vec![0.0; 8]);
        b.sample_into(&mut rng, 8, &mut s, &mut l);
        for k in 0..8 {
            assert_eq!(s[2 * k + 1], -s[2 * k]);
            assert_eq!(l[k], 2.0 * s[2 * k]);
        }
    }

    /// Three groups of 1, 5 and 40 pairs: 30 draws take 10 of each, the small group's one
    /// pair with replacement; with 31 draws one group, from a random start, gets an eleventh.
    #[test]
    fn balanced_draws_take_every_group_alike() {
        let mut b = DemoBuffer::new(1, 1, 100);
        for i in 0..46u16 {
            let group = match i {
                0 => 7,
                1..=5 => 2,
                _ => 0,
            };
            b.push(&[f32::from(i)], &[f32::from(group)], group);
        }
        let mut rng = Pcg64::seed_from_u64(4);
        for n in [30, 31] {
            let (mut s, mut l) = (vec![0.0; n], vec![0.0; n]);
            for _ in 0..50 {
                b.sample_balanced_into(&mut rng, n, &mut s, &mut l);
                let count = |g: f32| l.iter().filter(|&&x| x == g).count();
                let counts = [count(0.0), count(2.0), count(7.0)];
                assert_eq!(counts.iter().sum::<usize>(), n);
                assert!(counts.iter().all(|&c| c == 10 || c == n - 20), "{counts:?}");
                for (&state, &label) in s.iter().zip(&l) {
                    assert_eq!(
                        f32::from(b.group(state as usize)),
                        label,
                        "pairs stay together"
                    );
                }
            }
        }
        // The pairs within the large group are distinct (without replacement).
        let (mut s, mut l) = (vec![0.0; 30], vec![0.0; 30]);
        b.sample_balanced_into(&mut rng, 30, &mut s, &mut l);
        let mut large: Vec<u32> = (0..30)
            .filter(|&k| l[k] == 0.0)
            .map(|k| s[k] as u32)
            .collect();
        large.sort_unstable();
        large.dedup();
        assert_eq!(large.len(), 10);
    }

    /// A pair pushed out of a full buffer takes its group with it.
    #[test]
    fn groups_follow_their_pairs_out() {
        let mut b = DemoBuffer::new(1, 1, 2);
        b.push(&[0.0], &[0.0], 3);
        b.push(&[1.0], &[0.0], 3);
        b.push(&[2.0], &[0.0], 1);
        assert_eq!((b.group(0), b.group(1)), (3, 1));
        let mut rng = Pcg64::seed_from_u64(0);
        let (mut s, mut l) = (vec![0.0; 2], vec![0.0; 2]);
        b.sample_balanced_into(&mut rng, 2, &mut s, &mut l);
        s.sort_by(f32::total_cmp);
        assert_eq!(s, [1.0, 2.0]);
    }
}
