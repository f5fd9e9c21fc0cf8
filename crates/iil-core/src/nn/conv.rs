//! 2-D convolution on channels-last (HWC) images, as implicit GEMMs that read the im2col
//! matrix from the image in place ([`super::conv_kernels`]).

use super::conv_kernels::forward as forward_patches;
use super::conv_kernels::{Patches, grad_patches_add, grad_weight, isa_for};
use super::init::Init;
use super::panel_gemm::Isa;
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

    /// The input with its zero padding: `(height + 2·padding) × (width + 2·padding)`.
    fn padded(&self) -> ImageShape {
        ImageShape {
            height: self.input.height + 2 * self.padding,
            width: self.input.width + 2 * self.padding,
            channels: self.input.channels,
        }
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
    /// The weight transposed, `patch × out_channels` (what the forward kernel reads).
    weight_t: Vec<f32>,
    /// The weight gradient as the kernel sums it, `patch × out_channels`.
    grad_weight_t: Vec<f32>,
    /// The last forward input with its zero padding (empty without padding).
    padded: Vec<f32>,
    /// The gradient with respect to `padded`.
    grad_padded: Vec<f32>,
    /// Where each output pixel's patch starts in the (padded) batch, for the last batch size.
    bases: Vec<usize>,
    /// Each patch column's offset from its patch's start.
    offsets: Vec<usize>,
    /// The input gradient kernel's tile.
    scratch: Vec<f32>,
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
        let src = geometry.padded();
        let offsets = (0..geometry.kernel)
            .flat_map(|ky| (0..geometry.kernel * src.channels).map(move |j| (ky, j)))
            .map(|(ky, j)| ky * src.width * src.channels + j)
            .collect();
        Conv2d {
            geometry,
            weight,
            bias: vec![0.0; geometry.out_channels],
            grad_weight: vec![0.0; n],
            grad_bias: vec![0.0; geometry.out_channels],
            weight_t: vec![0.0; n],
            grad_weight_t: vec![0.0; n],
            padded: Vec::new(),
            grad_padded: Vec::new(),
            bases: Vec::new(),
            offsets,
            scratch: Vec::new(),
        }
    }

    /// `output = im2col(input) · Wᵀ + b`; the result rows are output pixels, i.e. HWC.
    pub fn forward(&mut self, input: &[f32], output: &mut [f32], batch: usize) {
        let g = self.geometry;
        self.set_batch(batch);
        if g.padding > 0 {
            pad(&g, &input[..batch * g.input.len()], &mut self.padded);
        }
        transpose(&self.weight, g.out_channels, &mut self.weight_t);
        let src = if g.padding > 0 { &self.padded } else { input };
        let patches = Patches {
            src,
            bases: &self.bases,
            offsets: &self.offsets,
        };
        let (isa, run) = (isa_for(g.out_channels), g.kernel * g.input.channels);
        forward_patches(isa, patches, run, &self.weight_t, &self.bias, output);
    }

    /// Sets the parameter gradients and, if asked, the input gradient. `input` is the last
    /// forward's.
    pub fn backward(
        &mut self,
        input: &[f32],
        grad_output: &[f32],
        grad_input: Option<&mut [f32]>,
        batch: usize,
    ) {
        let g = self.geometry;
        assert_eq!(
            self.bases.len(),
            batch * g.output().height * g.output().width
        );
        let src = if g.padding > 0 { &self.padded } else { input };
        let patches = Patches {
            src,
            bases: &self.bases,
            offsets: &self.offsets,
        };
        let (oc, run) = (g.out_channels, g.kernel * g.input.channels);
        let (gwt, gbias) = (&mut self.grad_weight_t, &mut self.grad_bias);
        grad_weight(isa_for(oc), patches, run, grad_output, oc, gwt, gbias);
        transpose(&self.grad_weight_t, g.patch_len(), &mut self.grad_weight);
        let Some(grad_input) = grad_input else { return };
        let isa = isa_for(g.patch_len());
        if g.padding == 0 {
            grad_input.fill(0.0);
            let w = &self.weight;
            grad_patches_add(
                isa,
                patches,
                grad_output,
                w,
                grad_input,
                run,
                &mut self.scratch,
            );
            return;
        }
        self.grad_padded.clear();
        self.grad_padded.resize(src.len(), 0.0);
        let (w, gp) = (&self.weight, &mut self.grad_padded);
        grad_patches_add(isa, patches, grad_output, w, gp, run, &mut self.scratch);
        crop(&g, &self.grad_padded, grad_input);
    }

    /// The patch starts of a batch of `batch` images (kept while the batch size stays).
    fn set_batch(&mut self, batch: usize) {
        let (g, out) = (self.geometry, self.geometry.output());
        if self.bases.len() == batch * out.height * out.width {
            return;
        }
        let src = g.padded();
        self.bases.clear();
        for b in 0..batch {
            for oy in 0..out.height {
                for ox in 0..out.width {
                    let (y, x) = (oy * g.stride, ox * g.stride);
                    self.bases
                        .push(b * src.len() + (y * src.width + x) * src.channels);
                }
            }
        }
    }
}

/// `rows × cols` row-major `a` into `cols × rows` row-major `t` (blocks of 16 × 16 in AVX-512
/// registers where both sides are multiples of 16: the weights of a convolution, transposed on
/// every forward and backward pass).
fn transpose(a: &[f32], rows: usize, t: &mut [f32]) {
    let cols = a.len() / rows;
    #[cfg(target_arch = "x86_64")]
    if rows.is_multiple_of(16) && cols.is_multiple_of(16) && Isa::detect() == Isa::Avx512 {
        assert!(t.len() >= a.len(), "transpose: t");
        // SAFETY: the CPU has AVX-512F; the blocks lie inside `a` and `t` (asserted sizes).
        unsafe { transpose_blocks(a, rows, cols, t) };
        return;
    }
    for (i, row) in a.chunks_exact(cols).enumerate() {
        for (j, &v) in row.iter().enumerate() {
            t[j * rows + i] = v;
        }
    }
}

/// [`transpose`] in blocks of 16 × 16: rows interleaved by pairs of values, of value pairs,
/// then of 128-bit lanes (twice).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn transpose_blocks(a: &[f32], rows: usize, cols: usize, t: &mut [f32]) {
    use std::arch::x86_64::*;
    let (pd, ps) = (_mm512_castps_pd, _mm512_castpd_ps);
    for i0 in (0..rows).step_by(16) {
        for j0 in (0..cols).step_by(16) {
            let mut r = [_mm512_setzero_ps(); 16];
            let mut u = [_mm512_setzero_ps(); 16];
            for (k, r) in r.iter_mut().enumerate() {
                // SAFETY: row i0 + k, columns j0..j0 + 16 of `a`.
                *r = unsafe { _mm512_loadu_ps(a.as_ptr().add((i0 + k) * cols + j0)) };
            }
            for k in 0..8 {
                u[2 * k] = _mm512_unpacklo_ps(r[2 * k], r[2 * k + 1]);
                u[2 * k + 1] = _mm512_unpackhi_ps(r[2 * k], r[2 * k + 1]);
            }
            for k in 0..4 {
                let (b, c, d, e) = (u[4 * k], u[4 * k + 1], u[4 * k + 2], u[4 * k + 3]);
                r[4 * k] = ps(_mm512_unpacklo_pd(pd(b), pd(d)));
                r[4 * k + 1] = ps(_mm512_unpackhi_pd(pd(b), pd(d)));
                r[4 * k + 2] = ps(_mm512_unpacklo_pd(pd(c), pd(e)));
                r[4 * k + 3] = ps(_mm512_unpackhi_pd(pd(c), pd(e)));
            }
            for h in 0..2 {
                for k in 0..4 {
                    let (b, c) = (r[8 * h + k], r[8 * h + k + 4]);
                    u[8 * h + k] = _mm512_shuffle_f32x4::<0x88>(b, c);
                    u[8 * h + k + 4] = _mm512_shuffle_f32x4::<0xdd>(b, c);
                }
            }
            for k in 0..8 {
                r[k] = _mm512_shuffle_f32x4::<0x88>(u[k], u[k + 8]);
                r[k + 8] = _mm512_shuffle_f32x4::<0xdd>(u[k], u[k + 8]);
            }
            for (k, r) in r.iter().enumerate() {
                // SAFETY: row j0 + k, columns i0..i0 + 16 of `t`.
                unsafe { _mm512_storeu_ps(t.as_mut_ptr().add((j0 + k) * rows + i0), *r) };
            }
        }
    }
}

/// The batch `input` with zero padding around each image, into `padded`.
fn pad(g: &ConvGeometry, input: &[f32], padded: &mut Vec<f32>) {
    let (src, c, p) = (g.padded(), g.input.channels, g.padding);
    let batch = input.len() / g.input.len();
    padded.clear();
    padded.resize(batch * src.len(), 0.0);
    let row = g.input.width * c;
    for (image, out) in input
        .chunks_exact(g.input.len())
        .zip(padded.chunks_exact_mut(src.len()))
    {
        for (y, line) in image.chunks_exact(row).enumerate() {
            let at = ((y + p) * src.width + p) * c;
            out[at..at + row].copy_from_slice(line);
        }
    }
}

/// The inside of the padded batch gradient `padded` (the input's own pixels), into `grad`.
fn crop(g: &ConvGeometry, padded: &[f32], grad: &mut [f32]) {
    let (src, c, p) = (g.padded(), g.input.channels, g.padding);
    let row = g.input.width * c;
    for (image, out) in padded
        .chunks_exact(src.len())
        .zip(grad.chunks_exact_mut(g.input.len()))
    {
        for (y, line) in out.chunks_exact_mut(row).enumerate() {
            let at = ((y + p) * src.width + p) * c;
            line.copy_from_slice(&image[at..at + row]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The blocked transpose gives the plain one's values.
    #[test]
    fn transposes_in_blocks_as_value_by_value() {
        for (rows, cols) in [(16, 192), (32, 288), (288, 32), (16, 16), (3, 5)] {
            let a: Vec<f32> = (0..rows * cols).map(|v| v as f32).collect();
            let mut t = vec![0.0; rows * cols];
            transpose(&a, rows, &mut t);
            for i in 0..rows {
                for j in 0..cols {
                    assert_eq!(t[j * rows + i], a[i * cols + j], "{rows}×{cols} ({i}, {j})");
                }
            }
        }
    }
}
