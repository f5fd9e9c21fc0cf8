//! CoordConv's coordinate channels (Liu et al. 2018): two channels appended to every pixel of
//! an HWC image, its column and its row mapped onto [−1, 1]. A convolution is translation
//! equivariant and cannot tell on its own where in the image a feature is; with these channels
//! its filters see the place, which is what a reaching policy must code.

use super::conv::ImageShape;

/// The `i`-th of `n` evenly spaced coordinates from −1 to 1 (`numpy.linspace(-1, 1, n)`; 0
/// for a single one). [`super::soft_argmax`] measures keypoints on the same grid.
pub(crate) fn coordinate(i: usize, n: usize) -> f32 {
    if n <= 1 {
        0.0
    } else {
        -1.0 + 2.0 * i as f32 / (n - 1) as f32
    }
}

/// The output shape: the input's with two more channels.
pub(crate) fn output_shape(input: ImageShape) -> ImageShape {
    ImageShape {
        channels: input.channels + 2,
        ..input
    }
}

/// Every pixel's channels, then its x (column) and y (row) coordinate; both sides are
/// `batch × len`.
pub(crate) fn forward(input: ImageShape, x: &[f32], out: &mut [f32]) {
    let c = input.channels;
    let rows = x.chunks_exact(input.width * c);
    let out_rows = out.chunks_exact_mut(input.width * (c + 2));
    for (r, (src, dst)) in rows.zip(out_rows).enumerate() {
        let y = coordinate(r % input.height, input.height);
        let pixels = src.chunks_exact(c).zip(dst.chunks_exact_mut(c + 2));
        for (column, (src, dst)) in pixels.enumerate() {
            // An element loop, not `copy_from_slice`: a call to memcpy per pixel of 3
            // channels costs more than the copy.
            for (d, &v) in dst.iter_mut().zip(src) {
                *d = v;
            }
            dst[c] = coordinate(column, input.width);
            dst[c + 1] = y;
        }
    }
}

/// The coordinates are constants: the input's gradient is the output's without them.
pub(crate) fn backward(input: ImageShape, grad_output: &[f32], grad_input: &mut [f32]) {
    let c = input.channels;
    let pixels = grad_output
        .chunks_exact(c + 2)
        .zip(grad_input.chunks_exact_mut(c));
    for (src, dst) in pixels {
        for (d, &v) in dst.iter_mut().zip(src) {
            *d = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_pixel_gets_its_column_and_row() {
        let shape = ImageShape {
            height: 2,
            width: 3,
            channels: 1,
        };
        let x: Vec<f32> = (0..2 * shape.len()).map(|v| v as f32).collect();
        let mut out = vec![0.0; 2 * output_shape(shape).len()];
        forward(shape, &x, &mut out);
        let image = [
            0.0, -1.0, -1.0, 1.0, 0.0, -1.0, 2.0, 1.0, -1.0, //
            3.0, -1.0, 1.0, 4.0, 0.0, 1.0, 5.0, 1.0, 1.0,
        ];
        assert_eq!(out[..18], image);
        assert_eq!(
            out[18..21],
            [6.0, -1.0, -1.0],
            "the second image starts again at (−1, −1)"
        );
    }
}
