//! 2-D convolution on channels-last (HWC) images, as im2col followed by one GEMM.

use super::gemm::{Mat, gemm};
use super::init::Init;
use super::linear::sum_rows;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

/// The shape of one channels-last image: `height × width × channels`, stored row-major (HWC).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ImageShape {
    /// Rows.
    pub height: usize,
    /// Columns.
    pub width: usize,
    /// Channels per pixel.
    pub channels: usize,
}

impl ImageShape {
    /// Number of f32 values of one image.
    pub fn len(&self) -> usize {
        self.height * self.width * self.channels
    }

    /// Whether the image holds no value.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The geometry of a square convolution: kernel size, stride and zero padding on every side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct ConvGeometry {
    pub input: ImageShape,
    pub out_channels: usize,
    pub kernel: usize,
    pub stride: usize,
    pub padding: usize,
}

impl ConvGeometry {
    /// Output shape: `(n + 2·padding − kernel) / stride + 1` per spatial axis.
    /// The caller has checked that the kernel fits into the padded input.
    pub fn output(&self) -> ImageShape {
        let out = |n: usize| (n + 2 * self.padding - self.kernel) / self.stride + 1;
        ImageShape {
            height: out(self.input.height),
            width: out(self.input.width),
            channels: self.out_channels,
        }
    }

    /// Length of one im2col row: `kernel · kernel · in_channels`.
    fn patch_len(&self) -> usize {
        self.kernel * self.kernel * self.input.channels
    }
}

/// A convolution layer. `weight` is row-major `[out_channels, kernel, kernel, in_channels]`
/// (OHWI), so that it is the `out_channels × patch` matrix of the GEMM; `bias` is
/// `[out_channels]`. The output is again channels-last.
#[derive(Clone, Debug)]
pub(crate) struct Conv2d {
    pub geometry: ConvGeometry,
    pub weight: Vec<f32>,
    pub bias: Vec<f32>,
    pub grad_weight: Vec<f32>,
    pub grad_bias: Vec<f32>,
    /// im2col of the last forward input: `(batch · out_h · out_w) × patch`.
    cols: Vec<f32>,
    /// Gradient with respect to `cols`, before col2im.
    grad_cols: Vec<f32>,
}

impl Conv2d {
    /// A layer with weights drawn by `init` and zero biases.
    pub fn new(geometry: ConvGeometry, init: Init, rng: &mut Pcg64) -> Self {
        let k2 = geometry.kernel * geometry.kernel;
        let n = geometry.out_channels * geometry.patch_len();
        let mut weight = vec![0.0; n];
        init.fill(
            &mut weight,
            k2 * geometry.input.channels,
            k2 * geometry.out_channels,
            rng,
        );
        Conv2d {
            geometry,
            weight,
            bias: vec![0.0; geometry.out_channels],
            grad_weight: vec![0.0; n],
            grad_bias: vec![0.0; geometry.out_channels],
            cols: Vec::new(),
            grad_cols: Vec::new(),
        }
    }

    /// `output = im2col(input) · Wᵀ + b`; the result rows are output pixels, i.e. HWC.
    pub fn forward(&mut self, input: &[f32], output: &mut [f32], batch: usize) {
        let g = self.geometry;
        let pixels = batch * g.output().height * g.output().width;
        self.cols.resize(pixels * g.patch_len(), 0.0);
        for_each_patch_span(&g, batch, |col, img| match img {
            Some(src) => self.cols[col].copy_from_slice(&input[src]),
            None => self.cols[col].fill(0.0),
        });
        for row in output.chunks_exact_mut(g.out_channels) {
            row.copy_from_slice(&self.bias);
        }
        gemm(
            output,
            Mat::new(&self.cols, pixels, g.patch_len()),
            Mat::t(&self.weight, g.out_channels, g.patch_len()),
            1.0,
        );
    }

    /// Sets the parameter gradients and, if asked, the input gradient (GEMM, then col2im).
    pub fn backward(&mut self, grad_output: &[f32], grad_input: Option<&mut [f32]>, batch: usize) {
        let g = self.geometry;
        let pixels = batch * g.output().height * g.output().width;
        gemm(
            &mut self.grad_weight,
            Mat::t(grad_output, pixels, g.out_channels),
            Mat::new(&self.cols, pixels, g.patch_len()),
            0.0,
        );
        sum_rows(grad_output, g.out_channels, &mut self.grad_bias);
        let Some(grad_input) = grad_input else { return };
        self.grad_cols.resize(pixels * g.patch_len(), 0.0);
        gemm(
            &mut self.grad_cols,
            Mat::new(grad_output, pixels, g.out_channels),
            Mat::new(&self.weight, g.out_channels, g.patch_len()),
            0.0,
        );
        grad_input.fill(0.0);
        let grad_cols = &self.grad_cols;
        for_each_patch_span(&g, batch, |col, img| {
            if let Some(dst) = img {
                for (d, &s) in grad_input[dst].iter_mut().zip(&grad_cols[col]) {
                    *d += s;
                }
            }
        });
    }
}

type Span = std::ops::Range<usize>;

/// Visits the im2col matrix in contiguous spans: for each output pixel and kernel row, `f` gets
/// the span of the im2col buffer and either the span of the (batched HWC) input it copies or
/// `None` where the span lies in the zero padding.
fn for_each_patch_span(g: &ConvGeometry, batch: usize, mut f: impl FnMut(Span, Option<Span>)) {
    let ImageShape {
        height: h,
        width: w,
        channels: c,
    } = g.input;
    let out = g.output();
    let (k, s, p) = (g.kernel as isize, g.stride as isize, g.padding as isize);
    let row_len = g.kernel * c;
    let mut col = 0;
    for b in 0..batch {
        let image = b * h * w * c;
        for oy in 0..out.height as isize {
            for ox in 0..out.width as isize {
                let x0 = ox * s - p;
                // Kernel columns whose input column lies inside the image.
                let kx_lo = (-x0).clamp(0, k) as usize;
                let kx_hi = (w as isize - x0).clamp(0, k) as usize;
                for ky in 0..k {
                    let iy = oy * s + ky - p;
                    if iy < 0 || iy >= h as isize || kx_lo >= kx_hi {
                        f(col..col + row_len, None);
                    } else {
                        if kx_lo > 0 {
                            f(col..col + kx_lo * c, None);
                        }
                        let src = image + (iy as usize * w + (x0 + kx_lo as isize) as usize) * c;
                        let len = (kx_hi - kx_lo) * c;
                        f(col + kx_lo * c..col + kx_lo * c + len, Some(src..src + len));
                        if kx_hi < g.kernel {
                            f(col + kx_hi * c..col + row_len, None);
                        }
                    }
                    col += row_len;
                }
            }
        }
    }
}
