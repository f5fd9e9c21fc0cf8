//! Random-shift image augmentation (DrQ: Kostrikov, Yarats & Fergus 2020, "Image augmentation
//! is all you need"): each image of a minibatch is padded by `k` pixels on every side with its
//! edge pixels replicated and cropped back to its size at a uniformly random offset — a shift
//! of the content by (dy, dx) ∈ [−k, k]², drawn afresh per image and per update, so that the
//! policy has to map nearby views of one scene to one action. In scenario 6 of
//! `docs/results.md` it lowered both the fit and the success of D-COACH's CNN, so it is off by
//! default (`LearnerConfig::augment_shift`).

use rand::RngExt;
use rand_pcg::Pcg64;

use crate::nn::ImageShape;

/// Writes into `dst` the image `src` (HWC, `shape`) padded by edge replication and cropped at
/// offset (k + dy, k + dx): `dst[y][x] = src[clamp(y + dy)][clamp(x + dx)]`, the row and column
/// clamped into the image. (0, 0) copies `src`; dx = 1 moves the content one column left.
pub fn shift_image(src: &[f32], dst: &mut [f32], shape: ImageShape, dy: isize, dx: isize) {
    let (h, w, c) = (shape.height, shape.width, shape.channels);
    let clamp = |v: isize, n: usize| v.clamp(0, n as isize - 1) as usize;
    for y in 0..h {
        let sy = clamp(y as isize + dy, h);
        for x in 0..w {
            let sx = clamp(x as isize + dx, w);
            let (d, s) = ((y * w + x) * c, (sy * w + sx) * c);
            dst[d..d + c].copy_from_slice(&src[s..s + c]);
        }
    }
}

/// Shifts every image of `batch` (rows of `shape.len()` values) in place by its own (dy, dx)
/// drawn uniformly from [−`max_shift`, `max_shift`]² (dy first) with `rng`; `scratch` holds
/// one image. Draws nothing when `max_shift` is 0.
pub fn random_shift_batch(
    batch: &mut [f32],
    shape: ImageShape,
    max_shift: usize,
    rng: &mut Pcg64,
    scratch: &mut Vec<f32>,
) {
    if max_shift == 0 {
        return;
    }
    let mut draw = || rng.random_range(0..=2 * max_shift) as isize - max_shift as isize;
    for image in batch.chunks_exact_mut(shape.len()) {
        let dy = draw();
        let dx = draw();
        scratch.clear();
        scratch.extend_from_slice(image);
        shift_image(scratch, image, shape, dy, dx);
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    const SHAPE: ImageShape = ImageShape {
        height: 4,
        width: 5,
        channels: 2,
    };

    /// Pixel (y, x) channel ch holds 100·y + 10·x + ch.
    fn ramp() -> Vec<f32> {
        (0..SHAPE.len())
            .map(|i| {
                let (p, ch) = (i / 2, i % 2);
                (100 * (p / 5) + 10 * (p % 5) + ch) as f32
            })
            .collect()
    }

    fn at(img: &[f32], y: usize, x: usize, ch: usize) -> f32 {
        img[(y * SHAPE.width + x) * SHAPE.channels + ch]
    }

    #[test]
    fn zero_shift_is_identity() {
        let src = ramp();
        let mut dst = vec![0.0; src.len()];
        shift_image(&src, &mut dst, SHAPE, 0, 0);
        assert_eq!(dst, src);
        let mut batch = [src.clone(), src.clone()].concat();
        let mut rng = Pcg64::seed_from_u64(1);
        let before = rng.clone();
        random_shift_batch(&mut batch, SHAPE, 0, &mut rng, &mut Vec::new());
        assert_eq!(batch, [src.clone(), src].concat());
        assert_eq!(rng, before, "shift 0 must draw nothing");
    }

    #[test]
    fn shift_moves_pixels_and_replicates_edges() {
        let src = ramp();
        let mut dst = vec![0.0; src.len()];
        shift_image(&src, &mut dst, SHAPE, 1, -2);
        for y in 0..4 {
            for x in 0..5usize {
                let (sy, sx) = ((y + 1).min(3), x.saturating_sub(2));
                for ch in 0..2 {
                    assert_eq!(at(&dst, y, x, ch), at(&src, sy, sx, ch), "({y}, {x}, {ch})");
                }
            }
        }
        // The content moved up one row and right two columns; the last row and the first
        // two columns repeat the edge.
        assert_eq!(at(&dst, 0, 2, 1), 101.0);
        assert_eq!(at(&dst, 3, 0, 0), 300.0);
        assert_eq!(at(&dst, 3, 4, 0), 320.0);
    }

    #[test]
    fn random_shift_is_seeded_and_bounded() {
        let src = ramp();
        let run = |seed| {
            let mut batch = [src.clone(), src.clone(), src.clone()].concat();
            let mut rng = Pcg64::seed_from_u64(seed);
            random_shift_batch(&mut batch, SHAPE, 1, &mut rng, &mut Vec::new());
            batch
        };
        assert_eq!(run(7), run(7));
        assert!(
            (0..20).any(|s| run(s) != run(7)),
            "the seed changes the shifts"
        );
        // Every result is one of the 9 shifts by at most one pixel.
        let candidates: Vec<Vec<f32>> = (-1..=1)
            .flat_map(|dy| (-1..=1).map(move |dx| (dy, dx)))
            .map(|(dy, dx)| {
                let mut d = vec![0.0; src.len()];
                shift_image(&src, &mut d, SHAPE, dy, dx);
                d
            })
            .collect();
        for image in run(3).chunks_exact(SHAPE.len()) {
            assert!(candidates.iter().any(|c| c == image), "{image:?}");
        }
    }
}
