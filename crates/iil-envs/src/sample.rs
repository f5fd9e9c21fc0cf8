//! Random members of a space, for random policies (benchmarks, baselines, tests).

use rand::{Rng, RngExt};

use crate::{Action, Space};

/// A uniformly random action of `space`: any index of a `Discrete`, and each component of a
/// `Box` uniform in its bounds (clipped to [−1, 1] where a bound is infinite). `None` for an
/// image space, which holds no actions.
pub fn sample_action(space: &Space, rng: &mut impl Rng) -> Option<Action> {
    match space {
        Space::Discrete { n } => Some(Action::Discrete(rng.random_range(0..*n))),
        Space::Box { low, high } => Some(Action::Continuous(
            low.iter()
                .zip(high)
                .map(|(&l, &h)| {
                    let (l, h) = (l.max(-1.0), h.min(1.0));
                    l + (h - l) * rng.random::<f32>()
                })
                .collect(),
        )),
        Space::Image { .. } => None,
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_pcg::Pcg64;

    use super::*;

    #[test]
    fn samples_lie_in_the_space_and_cover_it() {
        let mut rng = Pcg64::seed_from_u64(1);
        let discrete = Space::Discrete { n: 3 };
        let mut seen = [false; 3];
        for _ in 0..100 {
            let a = sample_action(&discrete, &mut rng).unwrap();
            discrete.check_action("T", &a).unwrap();
            if let Action::Discrete(i) = a {
                seen[i] = true;
            }
        }
        assert_eq!(seen, [true; 3]);
        let bounded = Space::Box {
            low: vec![-2.0, f32::NEG_INFINITY],
            high: vec![0.5, f32::INFINITY],
        };
        for _ in 0..100 {
            let Some(Action::Continuous(a)) = sample_action(&bounded, &mut rng) else {
                panic!("a box gives continuous actions");
            };
            assert!(
                (-2.0..=0.5).contains(&a[0]) && (-1.0..=1.0).contains(&a[1]),
                "{a:?}"
            );
        }
        assert_eq!(
            sample_action(
                &Space::Image {
                    height: 2,
                    width: 2
                },
                &mut rng
            ),
            None
        );
    }
}
