//! The spatial soft-argmax (Levine et al. 2016, "deep spatial autoencoders"): each channel of
//! an HWC feature map becomes a keypoint, the expected (x, y) under the softmax of that
//! channel over the map's pixels. Where flatten + dense must learn each place of a feature
//! separately, this codes the place itself, two values per channel, on the grid of
//! [`coordinate`] ([−1, 1] along each axis). Temperature 1 and no parameters, as robomimic's
//! default; the convolution before it sets the sharpness through its weights.

use super::conv::ImageShape;
use super::coord_channels::coordinate;
use super::simd::multiversion;

/// The layer and the softmax weights of its last forward pass (what the backward pass needs).
#[derive(Clone, Debug)]
pub(crate) struct SoftArgmax {
    pub input: ImageShape,
    /// `batch × height × width × channels`, each channel's weights summing to 1 per sample.
    weights: Vec<f32>,
    /// One sample's per-channel values: `4 × channels` (the forward pass: maximum, sum, x, y;
    /// the backward pass: the keypoint gradient's x and y and their product with the keypoint).
    scratch: Vec<f32>,
}

impl SoftArgmax {
    pub fn new(input: ImageShape) -> Self {
        SoftArgmax {
            input,
            weights: Vec::new(),
            scratch: Vec::new(),
        }
    }

    /// Values per sample coming out: `(x, y)` for every channel, `[x0, y0, x1, y1, …]`.
    pub fn output_len(input: ImageShape) -> usize {
        2 * input.channels
    }

    /// `out[2c], out[2c + 1] = Σ_p softmax_p(x[·][c]) · (x_p, y_p)` per sample.
    pub fn forward(&mut self, x: &[f32], out: &mut [f32], batch: usize) {
        let (shape, c) = (self.input, self.input.channels);
        self.weights.resize(batch * shape.len(), 0.0);
        self.scratch.resize(4 * c, 0.0);
        let samples = x.chunks_exact(shape.len()).zip(out.chunks_exact_mut(2 * c));
        for ((image, keypoints), weights) in samples.zip(self.weights.chunks_exact_mut(shape.len()))
        {
            forward_sample(shape, image, weights, &mut self.scratch, keypoints);
        }
    }

    /// `dL/dx_p = w_p · (gx · (x_p − X) + gy · (y_p − Y))` per channel, with `(X, Y)` the
    /// keypoint (`output`) and `w` the softmax weights of the forward pass.
    pub fn backward(&mut self, output: &[f32], grad_output: &[f32], grad_input: &mut [f32]) {
        let (shape, c) = (self.input, self.input.channels);
        self.scratch.resize(4 * c, 0.0);
        let samples = grad_input
            .chunks_exact_mut(shape.len())
            .zip(self.weights.chunks_exact(shape.len()))
            .zip(
                output
                    .chunks_exact(2 * c)
                    .zip(grad_output.chunks_exact(2 * c)),
            );
        for ((grad, weights), (keypoints, grad_keypoints)) in samples {
            let (gx, rest) = self.scratch.split_at_mut(c);
            let (gy, rest) = rest.split_at_mut(c);
            let offset = &mut rest[..c];
            let points = keypoints
                .chunks_exact(2)
                .zip(grad_keypoints.chunks_exact(2));
            for (k, (point, dpoint)) in points.enumerate() {
                (gx[k], gy[k]) = (dpoint[0], dpoint[1]);
                offset[k] = dpoint[0] * point[0] + dpoint[1] * point[1];
            }
            backward_sample(shape, weights, gx, gy, offset, grad);
        }
    }
}

multiversion! {
    /// One sample's softmax weights (into `weights`) and keypoints (into `keypoints`); the
    /// loops run along the channels of a pixel, contiguous in HWC, so that they vectorise.
    fn forward_sample(
        shape: ImageShape,
        image: &[f32],
        weights: &mut [f32],
        scratch: &mut [f32],
        keypoints: &mut [f32],
    ) {
        let c = shape.channels;
        let (peak, rest) = scratch.split_at_mut(c);
        let (sum, rest) = rest.split_at_mut(c);
        let (kx, ky) = rest.split_at_mut(c);
        // The maximum first, so that no exponential overflows.
        peak.fill(f32::NEG_INFINITY);
        for pixel in image.chunks_exact(c) {
            for (m, &v) in peak.iter_mut().zip(pixel) {
                *m = m.max(v);
            }
        }
        sum.fill(0.0);
        for (pixel, w) in image.chunks_exact(c).zip(weights.chunks_exact_mut(c)) {
            for (((w, &v), &m), s) in w.iter_mut().zip(pixel).zip(peak.iter()).zip(sum.iter_mut()) {
                *w = exp_nonpositive(v - m);
                *s += *w;
            }
        }
        for s in sum.iter_mut() {
            *s = 1.0 / *s;
        }
        kx.fill(0.0);
        ky.fill(0.0);
        for (p, w) in weights.chunks_exact_mut(c).enumerate() {
            let (px, py) = pixel_coordinates(shape, p);
            let channels = w.iter_mut().zip(sum.iter()).zip(kx.iter_mut().zip(ky.iter_mut()));
            for ((w, &inv), (x, y)) in channels {
                *w *= inv;
                *x += *w * px;
                *y += *w * py;
            }
        }
        for ((point, &x), &y) in keypoints.chunks_exact_mut(2).zip(kx.iter()).zip(ky.iter()) {
            (point[0], point[1]) = (x, y);
        }
    }
}

multiversion! {
    /// One sample's input gradient `w · (gx · x_p + gy · y_p − offset)`, `offset` being
    /// `gx · X + gy · Y` per channel.
    fn backward_sample(
        shape: ImageShape,
        weights: &[f32],
        gx: &[f32],
        gy: &[f32],
        offset: &[f32],
        grad: &mut [f32],
    ) {
        let c = shape.channels;
        for (p, (g, w)) in grad.chunks_exact_mut(c).zip(weights.chunks_exact(c)).enumerate() {
            let (px, py) = pixel_coordinates(shape, p);
            let channels = g.iter_mut().zip(w).zip(gx.iter().zip(gy).zip(offset));
            for ((g, &w), ((&gx, &gy), &o)) in channels {
                *g = w * (gx * px + gy * py - o);
            }
        }
    }
}

/// e^x for x ≤ 0 (Cephes' `expf`: 2^n times a degree-6 polynomial on the remainder, within
/// 2 ulp), in plain multiplies and adds so that it vectorises and gives the same bits in
/// every instruction set's copy. Below −87 it returns e^−87 (≈ 1.6e-38, still a normal float:
/// subnormal weights would be slow, and a softmax weight that small is 0 to the sum).
#[inline(always)]
fn exp_nonpositive(x: f32) -> f32 {
    let x = x.max(-87.0);
    let n = (x * std::f32::consts::LOG2_E + 0.5).floor();
    // ln 2 in two parts (Cody–Waite): the leading bits exact, so that n · LN2_HIGH is exact.
    const LN2_HIGH: f32 = 355.0 / 512.0;
    const LN2_LOW: f32 = -2.121_944_4e-4;
    let r = x - n * LN2_HIGH - n * LN2_LOW;
    let z = r * r;
    let p = ((((1.987_569_1e-4 * r + 1.398_199_9e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r
        + 0.166_666_65)
        * r
        + 0.5;
    let two_n = f32::from_bits(((n as i32 + 127) as u32) << 23);
    (p * z + r + 1.0) * two_n
}

/// The (x, y) coordinates of pixel `p` (row-major) of an image of `shape`.
#[inline(always)]
fn pixel_coordinates(shape: ImageShape, p: usize) -> (f32, f32) {
    (
        coordinate(p % shape.width, shape.width),
        coordinate(p / shape.width, shape.height),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The polynomial against the library's e^x over [−87, 0].
    #[test]
    fn the_exponential_is_within_two_ulp() {
        for i in 0..=87_000 {
            let x = -(i as f32) / 1000.0;
            let (got, want) = (exp_nonpositive(x), x.exp());
            let ulp = (got.to_bits() as i64 - want.to_bits() as i64).abs();
            assert!(ulp <= 2, "e^{x}: {got} against {want}, {ulp} ulp");
        }
        assert_eq!(exp_nonpositive(-1000.0), exp_nonpositive(-87.0));
    }

    /// A channel with one pixel far above the others puts its keypoint on that pixel; a flat
    /// channel puts it at the centre.
    #[test]
    fn a_peak_is_found_and_a_flat_map_is_centred() {
        let shape = ImageShape {
            height: 4,
            width: 5,
            channels: 2,
        };
        let mut x = vec![0.0; shape.len()];
        x[(5 + 3) * 2] = 40.0; // channel 0 peaks at row 1, column 3
        let mut layer = SoftArgmax::new(shape);
        let mut out = [0.0; 4];
        layer.forward(&x, &mut out, 1);
        let (px, py) = (0.5, -1.0 / 3.0);
        assert!(
            (out[0] - px).abs() < 1e-6 && (out[1] - py).abs() < 1e-6,
            "{out:?}"
        );
        assert!(out[2].abs() < 1e-6 && out[3].abs() < 1e-6, "{out:?}");
    }
}
