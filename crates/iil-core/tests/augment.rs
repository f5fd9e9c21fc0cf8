//! `augment_shift`: minibatch images are randomly shifted, deterministically from the learner's
//! seeded PRNG; 0 leaves every update as it was.

use iil_core::config::{ImageEncoder, LearnerConfig};
use iil_core::nn::ConvSpec;
use iil_core::{Action, ActionSpace, PolicyLearner};
use rand::SeedableRng;
use rand_pcg::Pcg64;

/// An 8×8 RGB CNN learner with `shift`, fitted 20 minibatch updates on 16 one-hot pairs from
/// `seed`; its network's weights.
fn fitted(shift: usize, seed: u64) -> Vec<u8> {
    let mut cfg = LearnerConfig::new(&[8], 8);
    cfg.policy.image = Some(ImageEncoder::new(
        8,
        8,
        3,
        vec![ConvSpec {
            out_channels: 4,
            kernel: 3,
            stride: 2,
            padding: 1,
        }],
    ));
    cfg.augment_shift = shift;
    let space = ActionSpace::Discrete { n: 2 };
    cfg.validate("learner", &space).unwrap();
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut learner = PolicyLearner::new(8 * 8 * 3, space, &cfg, &mut rng).unwrap();
    for i in 0..16 {
        let image: Vec<f32> = (0..8 * 8 * 3)
            .map(|p| ((p * (i + 1)) % 7) as f32 / 7.0)
            .collect();
        learner.store(&image, &Action::Discrete(i % 2)).unwrap();
    }
    assert_eq!(learner.fit(20, &mut rng).batch, 20);
    learner.policy().network().to_safetensors()
}

#[test]
fn shifted_minibatches_are_seeded_and_change_the_updates() {
    assert_eq!(fitted(2, 3), fitted(2, 3), "same seed, same shifts");
    assert_ne!(
        fitted(2, 3),
        fitted(0, 3),
        "the shift changes what is learned"
    );
    assert_ne!(fitted(2, 3), fitted(2, 4));
    assert_eq!(fitted(0, 3), fitted(0, 3));
}
