//! Uniform minibatch indices from one explicit PRNG.

use rand::RngExt;
use rand_pcg::Pcg64;

/// Fills `out` with `n` indices drawn uniformly from `0..len`: without replacement when
/// `n ≤ len` (Floyd's algorithm, as Python's `random.sample` in the thesis code), otherwise
/// with replacement. `len` must be ≥ 1. No allocation once `out` has grown to `n`.
pub fn sample_indices(rng: &mut Pcg64, len: usize, n: usize, out: &mut Vec<usize>) {
    out.clear();
    if n > len {
        out.extend((0..n).map(|_| rng.random_range(0..len)));
        return;
    }
    for j in len - n..len {
        let t = rng.random_range(0..=j);
        out.push(if out.contains(&t) { j } else { t });
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    #[test]
    fn distinct_in_range_and_uniform() {
        let mut rng = Pcg64::seed_from_u64(3);
        let mut idx = Vec::new();
        let mut counts = [0usize; 10];
        for _ in 0..20_000 {
            sample_indices(&mut rng, 10, 3, &mut idx);
            assert_eq!(idx.len(), 3);
            let mut sorted = idx.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), 3, "{idx:?} repeats");
            idx.iter().for_each(|&i| counts[i] += 1);
        }
        // Each index is drawn with probability 3/10: 6000 expected, σ ≈ 65.
        assert!(
            counts.iter().all(|&c| (5700..6300).contains(&c)),
            "{counts:?}"
        );
    }

    #[test]
    fn with_replacement_when_short() {
        let mut rng = Pcg64::seed_from_u64(3);
        let mut idx = Vec::new();
        sample_indices(&mut rng, 2, 5, &mut idx);
        assert_eq!(idx.len(), 5);
        assert!(idx.iter().all(|&i| i < 2));
    }
}
