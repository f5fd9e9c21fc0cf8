//! The moon's surface: 11 random chunks with the flat helipad in the middle, as Gymnasium's
//! `LunarLander.reset` draws it.

use rand::RngExt;
use rand_pcg::Pcg64;
use rapier2d::prelude::Vector;

use super::world::{H, W};

/// Number of terrain vertices (Gymnasium's `CHUNKS`).
pub(super) const CHUNKS: usize = 11;

/// The terrain polyline and the helipad it contains.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Terrain {
    /// The surface vertices, left to right, from x = 0 to x = W.
    pub points: [Vector; CHUNKS],
    /// The helipad spans `[helipad_x1, helipad_x2]`.
    pub helipad_x1: f32,
    pub helipad_x2: f32,
    /// Gymnasium's `helipad_y` (H/4), the reference height of the observation's y. The surface
    /// of the pad itself lies at 0.99·helipad_y (the smoothing's factor 0.33, kept as in
    /// Gymnasium).
    pub helipad_y: f32,
}

impl Terrain {
    /// Draws the 12 chunk heights uniformly in `[0, H/2)` (Gymnasium's first draws of an episode).
    pub fn random(rng: &mut Pcg64) -> Self {
        let mut heights = [0.0f32; CHUNKS + 1];
        for h in &mut heights {
            *h = rng.random_range(0.0..H / 2.0);
        }
        Self::from_heights(heights)
    }

    /// The terrain of given chunk heights: the five middle ones are set to the helipad's
    /// height, then each vertex is 0.33 × the sum of its height and its two neighbours'
    /// (the first vertex's left neighbour is the last height, as Python's `height[-1]`).
    pub fn from_heights(mut heights: [f32; CHUNKS + 1]) -> Self {
        let helipad_y = H / 4.0;
        for h in &mut heights[CHUNKS / 2 - 2..=CHUNKS / 2 + 2] {
            *h = helipad_y;
        }
        let chunk_x = |i: usize| W / (CHUNKS - 1) as f32 * i as f32;
        let points = std::array::from_fn(|i| {
            let left = heights[if i == 0 { CHUNKS } else { i - 1 }];
            Vector::new(chunk_x(i), 0.33 * (left + heights[i] + heights[i + 1]))
        });
        Terrain {
            points,
            helipad_x1: chunk_x(CHUNKS / 2 - 1),
            helipad_x2: chunk_x(CHUNKS / 2 + 1),
            helipad_y,
        }
    }

    /// A flat moon: every vertex at the helipad's surface height.
    #[cfg(test)]
    pub fn flat() -> Self {
        Self::from_heights([H / 4.0; CHUNKS + 1])
    }

    /// The surface height at `x` (linear between vertices).
    #[cfg(test)]
    pub fn height_at(&self, x: f32) -> f32 {
        let p = &self.points;
        let i = p.windows(2).position(|w| x <= w[1].x).unwrap_or(CHUNKS - 2);
        let t = ((x - p[i].x) / (p[i + 1].x - p[i].x)).clamp(0.0, 1.0);
        p[i].y + t * (p[i + 1].y - p[i].y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn helipad_is_flat_at_0_99_of_h_over_4_between_its_flags() {
        let mut rng = Pcg64::seed_from_u64(3);
        let t = Terrain::random(&mut rng);
        assert_eq!((t.helipad_x1, t.helipad_x2), (8.0, 12.0));
        for x in [8.0, 9.0, 10.0, 11.5, 12.0] {
            assert!((t.height_at(x) - 0.99 * H / 4.0).abs() < 1e-5, "{x}");
        }
        assert_eq!(t.points[0].x, 0.0);
        assert!((t.points[CHUNKS - 1].x - W).abs() < 1e-5);
        assert!(t.points.iter().all(|p| p.y >= 0.0 && p.y < 0.99 * H / 2.0));
    }
}
