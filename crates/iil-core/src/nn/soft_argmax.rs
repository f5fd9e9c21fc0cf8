//! The spatial soft-argmax (Levine et al. 2016, "deep spatial autoencoders"): each channel of
//! an HWC feature map becomes a keypoint, the expected (x, y) under the softmax of that
//! channel over the map's pixels. Where flatten + dense must learn each place of a feature
//! separately, this codes the place itself, two values per channel, on the grid of
//! [`coordinate`] ([−1, 1] along each axis). Temperature 1 and no parameters, as robomimic's
//! default; the convolution before it sets the sharpness through its weights.

use super::conv::ImageShape;
use super::coord_channels::coordinate;

/// The layer and the softmax weights of its last forward pass (what the backward pass needs).
#[derive(Clone, Debug)]
pub(crate) struct SoftArgmax {
    pub input: ImageShape,
    /// `batch × height × width × channels`, each channel's weights summing to 1 per sample.
    weights: Vec<f32>,
    /// One sample's per-channel maximum and then sum of exponentials.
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
        self.scratch.resize(c, 0.0);
        let samples = x.chunks_exact(shape.len()).zip(out.chunks_exact_mut(2 * c));
        for ((image, keypoints), weights) in samples.zip(self.weights.chunks_exact_mut(shape.len()))
        {
            // The maximum first, so that no exponential overflows.
            let peak = &mut self.scratch;
            peak.fill(f32::NEG_INFINITY);
            for pixel in image.chunks_exact(c) {
                for (m, &v) in peak.iter_mut().zip(pixel) {
                    *m = m.max(v);
                }
            }
            for (pixel, w) in image.chunks_exact(c).zip(weights.chunks_exact_mut(c)) {
                for ((w, &v), &m) in w.iter_mut().zip(pixel).zip(peak.iter()) {
                    *w = (v - m).exp();
                }
            }
            let sum = peak;
            sum.fill(0.0);
            for w in weights.chunks_exact(c) {
                for (s, &e) in sum.iter_mut().zip(w) {
                    *s += e;
                }
            }
            for s in sum.iter_mut() {
                *s = 1.0 / *s;
            }
            keypoints.fill(0.0);
            for (p, w) in weights.chunks_exact_mut(c).enumerate() {
                let (px, py) = pixel_coordinates(shape, p);
                for ((w, &inv), point) in w
                    .iter_mut()
                    .zip(sum.iter())
                    .zip(keypoints.chunks_exact_mut(2))
                {
                    *w *= inv;
                    point[0] += *w * px;
                    point[1] += *w * py;
                }
            }
        }
    }

    /// `dL/dx_p = w_p · (gx · (x_p − X) + gy · (y_p − Y))` per channel, with `(X, Y)` the
    /// keypoint (`output`) and `w` the softmax weights of the forward pass.
    pub fn backward(&self, output: &[f32], grad_output: &[f32], grad_input: &mut [f32]) {
        let (shape, c) = (self.input, self.input.channels);
        let samples = grad_input
            .chunks_exact_mut(shape.len())
            .zip(self.weights.chunks_exact(shape.len()))
            .zip(
                output
                    .chunks_exact(2 * c)
                    .zip(grad_output.chunks_exact(2 * c)),
            );
        for ((grad, weights), (keypoints, grad_keypoints)) in samples {
            let pixels = grad.chunks_exact_mut(c).zip(weights.chunks_exact(c));
            for (p, (g, w)) in pixels.enumerate() {
                let (px, py) = pixel_coordinates(shape, p);
                let channels = g.iter_mut().zip(w).zip(keypoints.chunks_exact(2));
                for (((g, &w), point), dpoint) in channels.zip(grad_keypoints.chunks_exact(2)) {
                    *g = w * (dpoint[0] * (px - point[0]) + dpoint[1] * (py - point[1]));
                }
            }
        }
    }
}

/// The (x, y) coordinates of pixel `p` (row-major) of an image of `shape`.
fn pixel_coordinates(shape: ImageShape, p: usize) -> (f32, f32) {
    (
        coordinate(p % shape.width, shape.width),
        coordinate(p / shape.width, shape.height),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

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
