//! The convolution's three products as implicit GEMMs: the im2col matrix is never written, a
//! kernel reads its entry (patch row `p`, column `k`) straight from the image as
//! `src[bases[p] + offsets[k]]` ([`Patches`]).
//!
//! - [`forward`]: `out[p][o] = bias[o] + Σ_k patch[p][k] · wt[k][o]` — a tile of pixels ×
//!   output channels stays in registers (AVX-512: 6 pixels × 32 channels or 12 × 16: one register for each pixel's patch);
//! - [`grad_weight`]: `gwt[k][o] = Σ_p patch[p][k] · grad_out[p][o]` — a tile of patch columns
//!   × output channels, the pixels summed in order, a chunk of pixels at a time (so that the
//!   chunk's image and gradient stay in the cache while every tile goes over them); the tiles
//!   of the first columns also sum the bias gradient `Σ_p grad_out[p][o]`;
//! - [`grad_patches_add`]: `src_grad[bases[p] + offsets[k]] += Σ_o grad_out[p][o] · w[o][k]`
//!   (the product, [`super::row_gemm`]'s tiles, and col2im in one pass, a few pixels at a
//!   time).
//!
//! Every sum runs in a fixed order (bias or zero, then `k`, `p` or `o` in turn, one fused
//! rounding each), the same in each instruction set's copy ([`super::lanes`]): the results
//! have the same bits on every CPU. The vectors run along output channels (or patch columns
//! for the input gradient), so the caller picks an [`Isa`] whose lanes divide them
//! ([`isa_for`]).

use super::lanes::Lanes;
#[cfg(target_arch = "x86_64")]
use super::lanes::{Ymm, Zmm};
use super::panel_gemm::Isa;
use super::row_gemm::{RowProduct, Strided, TILE_ROWS, tile_rows};

/// The im2col matrix of a batch, read in place: entry `(p, k)` is `src[bases[p] + offsets[k]]`.
#[derive(Clone, Copy)]
pub(crate) struct Patches<'a> {
    pub src: &'a [f32],
    /// The first value of each output pixel's patch.
    pub bases: &'a [usize],
    /// Each patch column's distance from its patch's first value.
    pub offsets: &'a [usize],
}

impl Patches<'_> {
    /// Panics unless every entry lies in `src` (what makes the kernels' reads sound).
    fn check(&self) {
        if let (Some(b), Some(o)) = (self.bases.iter().max(), self.offsets.iter().max()) {
            assert!(b + o < self.src.len(), "patches reach past the image");
        }
    }
}

/// The widest instruction set of this CPU whose lanes divide `n`.
pub(crate) fn isa_for(n: usize) -> Isa {
    let best = Isa::detect();
    #[cfg(target_arch = "x86_64")]
    {
        if best == Isa::Avx512 && n.is_multiple_of(16) {
            return Isa::Avx512;
        }
        if best != Isa::Portable && n.is_multiple_of(8) && std::is_x86_feature_detected!("avx2") {
            return Isa::Avx2;
        }
    }
    let _ = (best, n);
    Isa::Portable
}

/// `out[p][o] = bias[o] + Σ_k patch[p][k] · wt[k][o]` for every pixel `p` of `x` (row-major
/// `out`, `bias.len()` channels; `wt` is `k × channels`).
///
/// # Panics
/// If a slice is shorter than the shapes say, or `isa`'s lanes do not divide the channels.
pub(crate) fn forward(
    isa: Isa,
    x: Patches<'_>,
    run: usize,
    wt: &[f32],
    bias: &[f32],
    out: &mut [f32],
) {
    let (oc, k) = (bias.len(), x.offsets.len());
    assert!(oc.is_multiple_of(isa.lanes()), "forward: lanes");
    assert!(run > 0 && k.is_multiple_of(run), "forward: runs");
    assert!(wt.len() >= k * oc && out.len() >= x.bases.len() * oc);
    x.check();
    // SAFETY: the shapes are asserted above; each copy runs on a CPU with its features.
    unsafe {
        match isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => forward_avx512(x, run, wt, bias, out),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => forward_avx2(x, run, wt, bias, out),
            Isa::Portable => forward_by::<f32, 4, 4>(x, run, wt, bias, out),
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn forward_avx512(x: Patches<'_>, run: usize, wt: &[f32], bias: &[f32], out: &mut [f32]) {
    // SAFETY: forwarded.
    unsafe { forward_by::<Zmm, 12, 6>(x, run, wt, bias, out) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn forward_avx2(x: Patches<'_>, run: usize, wt: &[f32], bias: &[f32], out: &mut [f32]) {
    // SAFETY: forwarded.
    unsafe { forward_by::<Ymm, 6, 3>(x, run, wt, bias, out) }
}

/// Tiles of `R1` pixels × one vector of channels, or `R2` × two when the vectors pair up.
#[inline(always)]
unsafe fn forward_by<L: Lanes, const R1: usize, const R2: usize>(
    x: Patches<'_>,
    run: usize,
    wt: &[f32],
    bias: &[f32],
    out: &mut [f32],
) {
    // SAFETY: forwarded.
    unsafe {
        if (bias.len() / L::N).is_multiple_of(2) {
            forward_rows::<L, R2, 2>(x, run, wt, bias, out)
        } else {
            forward_rows::<L, R1, 1>(x, run, wt, bias, out)
        }
    }
}

#[inline(always)]
unsafe fn forward_rows<L: Lanes, const R: usize, const V: usize>(
    x: Patches<'_>,
    run: usize,
    wt: &[f32],
    bias: &[f32],
    out: &mut [f32],
) {
    let (rows, group) = (x.bases.len(), V * L::N);
    let mut p = 0;
    // SAFETY (all tiles): pixels p..p + R < rows, channel groups inside `bias`.
    while p + R <= rows {
        for g in (0..bias.len()).step_by(group) {
            unsafe { forward_tile::<L, R, V>(x, run, p, g, wt, bias, out) };
        }
        p += R;
    }
    for p in p..rows {
        for g in (0..bias.len()).step_by(group) {
            unsafe { forward_tile::<L, 1, V>(x, run, p, g, wt, bias, out) };
        }
    }
}

/// Pixels `p..p + R`, channels `g..g + V · L::N`.
// Index loops over the constant tile sizes keep the accumulators in registers.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
unsafe fn forward_tile<L: Lanes, const R: usize, const V: usize>(
    x: Patches<'_>,
    run: usize,
    p: usize,
    g: usize,
    wt: &[f32],
    bias: &[f32],
    out: &mut [f32],
) {
    let oc = bias.len();
    // SAFETY: the caller's bounds and `Patches::check` keep every address inside its slice.
    unsafe {
        let src = x.src.as_ptr();
        let mut base = [src; R];
        for r in 0..R {
            base[r] = src.add(*x.bases.get_unchecked(p + r));
        }
        let mut acc = [[L::splat(0.0); V]; R];
        for v in 0..V {
            let b = L::load(bias.as_ptr().add(g + v * L::N));
            for r in 0..R {
                acc[r][v] = b;
            }
        }
        let mut w_k = wt.as_ptr().add(g);
        for &off in x.offsets.iter().step_by(run) {
            let mut patch = base;
            for r in 0..R {
                patch[r] = base[r].add(off);
            }
            for j in 0..run {
                let mut w = [L::splat(0.0); V];
                for v in 0..V {
                    w[v] = L::load(w_k.add(v * L::N));
                }
                for r in 0..R {
                    let a = L::splat(*patch[r].add(j));
                    for v in 0..V {
                        acc[r][v] = L::mul_add(a, w[v], acc[r][v]);
                    }
                }
                w_k = w_k.add(oc);
            }
        }
        let y = out.as_mut_ptr().add(p * oc + g);
        for r in 0..R {
            for v in 0..V {
                acc[r][v].store(y.add(r * oc + v * L::N));
            }
        }
    }
}

/// Pixels per chunk of [`grad_weight`]: a chunk's patches and gradients stay in the cache.
const CHUNK_PIXELS: usize = 256;

/// `gwt[k][o] = Σ_p patch[p][k] · grad_out[p][o]` and the bias gradient
/// `gbias[o] = Σ_p grad_out[p][o]` (both overwritten, the pixels summed in order from zero;
/// `gwt` is `k × channels`, `grad_out` row-major with `channels` per pixel). The patch columns
/// come in runs of `run` whose offsets count up by one (a kernel row: `kernel · in_channels`
/// values).
///
/// # Panics
/// If a slice is shorter than the shapes say, or `isa`'s lanes do not divide the channels.
pub(crate) fn grad_weight(
    isa: Isa,
    x: Patches<'_>,
    run: usize,
    grad_out: &[f32],
    channels: usize,
    gwt: &mut [f32],
    gbias: &mut [f32],
) {
    let (k, rows) = (x.offsets.len(), x.bases.len());
    assert!(channels.is_multiple_of(isa.lanes()), "grad_weight: lanes");
    assert!(run > 0 && k.is_multiple_of(run), "grad_weight: runs");
    assert!(gwt.len() >= k * channels && grad_out.len() >= rows * channels);
    assert!(gbias.len() >= channels, "grad_weight: bias");
    x.check();
    gwt[..k * channels].fill(0.0);
    gbias[..channels].fill(0.0);
    let mut sums = Sums {
        g: grad_out,
        oc: channels,
        gwt,
        gbias,
    };
    for start in (0..rows).step_by(CHUNK_PIXELS) {
        let p = start..rows.min(start + CHUNK_PIXELS);
        let sums = sums.reborrow();
        // SAFETY: as in `forward`.
        unsafe {
            match isa {
                #[cfg(target_arch = "x86_64")]
                Isa::Avx512 => grad_weight_avx512(x, p, run, sums),
                #[cfg(target_arch = "x86_64")]
                Isa::Avx2 => grad_weight_avx2(x, p, run, sums),
                Isa::Portable => grad_weight_by::<f32, 4, 4>(x, p, run, sums),
            }
        }
    }
}

/// The output gradient (`oc` channels per pixel) and the sums [`grad_weight`] adds it into.
struct Sums<'a> {
    g: &'a [f32],
    oc: usize,
    gwt: &'a mut [f32],
    gbias: &'a mut [f32],
}

impl Sums<'_> {
    fn reborrow(&mut self) -> Sums<'_> {
        Sums {
            g: self.g,
            oc: self.oc,
            gwt: self.gwt,
            gbias: self.gbias,
        }
    }
}

type Rows = std::ops::Range<usize>;

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn grad_weight_avx512(x: Patches<'_>, p: Rows, run: usize, sums: Sums<'_>) {
    // SAFETY: forwarded.
    unsafe { grad_weight_by::<Zmm, 24, 12>(x, p, run, sums) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn grad_weight_avx2(x: Patches<'_>, p: Rows, run: usize, sums: Sums<'_>) {
    // SAFETY: forwarded.
    unsafe { grad_weight_by::<Ymm, 12, 6>(x, p, run, sums) }
}

/// Tiles of `R1` patch columns × one vector of channels, or `R2` × two.
#[inline(always)]
unsafe fn grad_weight_by<L: Lanes, const R1: usize, const R2: usize>(
    x: Patches<'_>,
    p: Rows,
    run: usize,
    sums: Sums<'_>,
) {
    // SAFETY: forwarded.
    unsafe {
        if (sums.oc / L::N).is_multiple_of(2) {
            grad_weight_cols::<L, R2, 2>(x, p, run, sums)
        } else {
            grad_weight_cols::<L, R1, 1>(x, p, run, sums)
        }
    }
}

/// Tiles of `R` patch columns while their offsets are consecutive (within a run), else of 8
/// with each column's offset in a register (across runs shorter than a tile: a first layer's
/// 3 × 3 kernel on 3 channels has runs of 9), then of 4 and 1. The tiles of column 0 add the
/// pixels' gradients into the bias gradient as they pass.
#[inline(always)]
unsafe fn grad_weight_cols<L: Lanes, const R: usize, const V: usize>(
    x: Patches<'_>,
    p: Rows,
    run: usize,
    mut sums: Sums<'_>,
) {
    let (cols, group, oc) = (x.offsets.len(), V * L::N, sums.oc);
    // Columns k..k + size in one run.
    let within = |k: usize, size: usize| k % run + size <= run;
    let mut k = 0;
    while k < cols {
        let size = if k + R <= cols && within(k, R) {
            R
        } else if k + 8 <= cols {
            8
        } else if k + 4 <= cols {
            4
        } else {
            1
        };
        for c in (0..oc).step_by(group) {
            let (p, s) = (p.clone(), sums.reborrow());
            let tile = Tile {
                p,
                k,
                c,
                bias: k == 0,
            };
            // SAFETY: columns k..k + size < cols, channel groups inside `oc`.
            unsafe {
                match (size, within(k, size)) {
                    (8, true) => grad_weight_tile::<L, 8, V, true>(x, tile, s),
                    (8, false) => grad_weight_tile::<L, 8, V, false>(x, tile, s),
                    (4, true) => grad_weight_tile::<L, 4, V, true>(x, tile, s),
                    (4, false) => grad_weight_tile::<L, 4, V, false>(x, tile, s),
                    (1, _) => grad_weight_tile::<L, 1, V, true>(x, tile, s),
                    _ => grad_weight_tile::<L, R, V, true>(x, tile, s),
                }
            }
        }
        k += size;
    }
}

/// A tile of [`grad_weight`]: pixels `p`, patch columns from `k`, channels from `c`, and
/// whether it also sums the bias gradient.
struct Tile {
    p: Rows,
    k: usize,
    c: usize,
    bias: bool,
}

/// [`grad_weight_sums`] with or without the bias gradient.
#[inline(always)]
unsafe fn grad_weight_tile<L: Lanes, const R: usize, const V: usize, const RUN: bool>(
    x: Patches<'_>,
    tile: Tile,
    sums: Sums<'_>,
) {
    // SAFETY: forwarded.
    unsafe {
        match tile.bias {
            true => grad_weight_sums::<L, R, V, RUN, true>(x, tile, sums),
            false => grad_weight_sums::<L, R, V, RUN, false>(x, tile, sums),
        }
    }
}

/// Adds pixels `p` to patch columns `k..k + R`, channels `c..c + V · L::N`, and with `BIAS`
/// their gradients to the bias gradient. With `RUN` the columns lie in one run (their offsets
/// count up by one, so one register addresses them all).
#[allow(clippy::needless_range_loop)]
#[inline(always)]
unsafe fn grad_weight_sums<
    L: Lanes,
    const R: usize,
    const V: usize,
    const RUN: bool,
    const BIAS: bool,
>(
    x: Patches<'_>,
    Tile { p, k, c, .. }: Tile,
    Sums { g, oc, gwt, gbias }: Sums<'_>,
) {
    // SAFETY: the caller's bounds and `Patches::check` keep every address inside its slice.
    unsafe {
        let mut off = [0; R];
        for r in 0..R {
            off[r] = if RUN {
                *x.offsets.get_unchecked(k) + r
            } else {
                *x.offsets.get_unchecked(k + r)
            };
        }
        let out = gwt.as_mut_ptr().add(k * oc + c);
        let mut acc = [[L::splat(0.0); V]; R];
        for r in 0..R {
            for v in 0..V {
                acc[r][v] = L::load(out.add(r * oc + v * L::N));
            }
        }
        let bias = gbias.as_mut_ptr().add(c);
        let mut bias_acc = [L::splat(0.0); V];
        if BIAS {
            for v in 0..V {
                bias_acc[v] = L::load(bias.add(v * L::N));
            }
        }
        let src = x.src.as_ptr();
        let mut g_p = g.as_ptr().add(p.start * oc + c);
        let bases = &x.bases[p];
        let lines = R == LINE_COLUMNS && V == 1 && RUN;
        let mut i = 0;
        while i < bases.len() {
            let base = *bases.get_unchecked(i);
            if lines && lined_up(&bases[i..]) {
                // The group's value `seg · STEP + t` is column `t` of pixel `seg` and column
                // `STEP + t` of pixel `seg − 1`: each column takes the pixels in order.
                let mut d = [L::splat(0.0); LINE_PIXELS];
                for r in 0..LINE_PIXELS {
                    d[r] = L::load(g_p.add(r * oc));
                    if BIAS {
                        bias_acc[0] = L::add(bias_acc[0], d[r]);
                    }
                }
                let patch = src.add(base + off[0]);
                for seg in 0..=LINE_PIXELS {
                    for t in 0..LINE_STEP {
                        let a = L::splat(*patch.add(seg * LINE_STEP + t));
                        if seg < LINE_PIXELS {
                            acc[t][0] = L::mul_add(a, d[seg], acc[t][0]);
                        }
                        if seg > 0 {
                            let col = LINE_STEP + t;
                            acc[col][0] = L::mul_add(a, d[seg - 1], acc[col][0]);
                        }
                    }
                }
                g_p = g_p.add(LINE_PIXELS * oc);
                i += LINE_PIXELS;
                continue;
            }
            let mut d = [L::splat(0.0); V];
            for v in 0..V {
                d[v] = L::load(g_p.add(v * L::N));
                if BIAS {
                    bias_acc[v] = L::add(bias_acc[v], d[v]);
                }
            }
            let patch = src.add(base);
            for r in 0..R {
                let a = L::splat(*patch.add(off[r]));
                for v in 0..V {
                    acc[r][v] = L::mul_add(a, d[v], acc[r][v]);
                }
            }
            g_p = g_p.add(oc);
            i += 1;
        }
        for r in 0..R {
            for v in 0..V {
                acc[r][v].store(out.add(r * oc + v * L::N));
            }
        }
        if BIAS {
            for v in 0..V {
                bias_acc[v].store(bias.add(v * L::N));
            }
        }
    }
}

/// Patch columns of the tiles whose pixels [`grad_weight_sums`] can take in lined-up groups:
/// a kernel row of 24 values (8 pixels of 3 channels: the first layer of the thesis' CNN and
/// of the classic Atari encoder; AVX-512 tiles of one vector of channels)...
const LINE_COLUMNS: usize = 24;
/// ...whose neighbouring pixels' rows start 12 values apart (stride 4), so that each image
/// value lies in two of their patches. Such a group broadcasts each value once for both its
/// pixels: 20 broadcasts for 24 multiply-adds per pixel, where one pixel at a time needs 24
/// and is bound by its loads (a single vector of channels has no second use for them).
const LINE_STEP: usize = LINE_COLUMNS / 2;
/// Pixels per lined-up group (24 accumulators, 3 gradients and a broadcast in registers).
const LINE_PIXELS: usize = 3;

/// Whether the first [`LINE_PIXELS`] patches of `bases` start [`LINE_STEP`] apart.
fn lined_up(bases: &[usize]) -> bool {
    bases.len() >= LINE_PIXELS && (1..LINE_PIXELS).all(|r| bases[r] == bases[0] + r * LINE_STEP)
}

/// Pixels per tile of [`grad_patches_add`].
const GRAD_PIXELS: usize = TILE_ROWS;

/// `src_grad[bases[p] + offsets[k]] += Σ_o grad_out[p][o] · w[o][k]`, pixel after pixel
/// (`w` is row-major `channels × k`, the layer's weight); `x.src` only gives the length.
///
/// The patch columns come in runs of `run` whose offsets count up by one (a kernel row of
/// pixels, `kernel · channels` values), so each run adds as one contiguous slice.
///
/// # Panics
/// If a slice is shorter than the shapes say, or `isa`'s lanes do not divide `k`.
pub(crate) fn grad_patches_add(
    isa: Isa,
    x: Patches<'_>,
    grad_out: &[f32],
    w: &[f32],
    src_grad: &mut [f32],
    run: usize,
    scratch: &mut Vec<f32>,
) {
    let (k, rows) = (x.offsets.len(), x.bases.len());
    assert!(k.is_multiple_of(isa.lanes()), "grad_patches_add: lanes");
    assert!(run > 0 && k.is_multiple_of(run), "grad_patches_add: runs");
    let channels = w.len() / k.max(1);
    assert!(grad_out.len() >= rows * channels && src_grad.len() >= x.src.len());
    x.check();
    scratch.resize(GRAD_PIXELS * k, 0.0);
    let tiles = Tiles {
        x,
        run,
        grad_out,
        w,
        scratch,
    };
    // SAFETY: as in `forward`; the kernels index `scratch` and `src_grad` through slices.
    unsafe {
        match isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => grad_patches_avx512(tiles, src_grad),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => grad_patches_avx2(tiles, src_grad),
            Isa::Portable => grad_patches_by::<f32>(tiles, src_grad),
        }
    }
}

/// What [`grad_patches_add`] works on.
struct Tiles<'a> {
    x: Patches<'a>,
    run: usize,
    grad_out: &'a [f32],
    w: &'a [f32],
    scratch: &'a mut [f32],
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn grad_patches_avx512(t: Tiles<'_>, src_grad: &mut [f32]) {
    // SAFETY: forwarded.
    unsafe { grad_patches_by::<Zmm>(t, src_grad) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn grad_patches_avx2(t: Tiles<'_>, src_grad: &mut [f32]) {
    // SAFETY: forwarded.
    unsafe { grad_patches_by::<Ymm>(t, src_grad) }
}

/// Tiles of [`GRAD_PIXELS`] pixels: their patch gradients into `scratch`, then added into
/// the image gradient run by run (col2im).
#[inline(always)]
unsafe fn grad_patches_by<L: Lanes>(t: Tiles<'_>, src_grad: &mut [f32]) {
    let Tiles {
        x,
        run,
        grad_out,
        w,
        scratch,
    } = t;
    let (k, rows) = (x.offsets.len(), x.bases.len());
    let channels = w.len() / k;
    for start in (0..rows).step_by(GRAD_PIXELS) {
        let n = GRAD_PIXELS.min(rows - start);
        let g = Strided {
            data: &grad_out[start * channels..(start + n) * channels],
            rs: channels,
            cs: 1,
        };
        let product = RowProduct {
            a: g,
            m: n,
            inner: channels,
            b: w,
            n: k,
        };
        // SAFETY: `g` holds `n` rows, `scratch` `GRAD_PIXELS · k` values (the caller's sizes).
        unsafe { tile_rows::<L>(product, scratch) };
        for (row, &base) in scratch.chunks_exact(k).zip(&x.bases[start..start + n]) {
            for (values, &off) in row.chunks_exact(run).zip(x.offsets.iter().step_by(run)) {
                let dst = &mut src_grad[base + off..base + off + run];
                for (d, &v) in dst.iter_mut().zip(values) {
                    *d += v;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The patches of a batch of `h × w × c` images for a `kernel`, `stride` convolution
    /// without padding: (bases, offsets).
    fn layout(
        (h, w, c): (usize, usize, usize),
        kernel: usize,
        stride: usize,
        batch: usize,
    ) -> (Vec<usize>, Vec<usize>) {
        let (oh, ow) = ((h - kernel) / stride + 1, (w - kernel) / stride + 1);
        let mut bases = Vec::new();
        for b in 0..batch {
            for oy in 0..oh {
                for ox in 0..ow {
                    bases.push(b * h * w * c + (oy * stride * w + ox * stride) * c);
                }
            }
        }
        let offsets = (0..kernel)
            .flat_map(|ky| (0..kernel * c).map(move |j| ky * w * c + j))
            .collect();
        (bases, offsets)
    }

    fn values(n: usize, scale: f32) -> Vec<f32> {
        (0..n).map(|i| (i as f32 * scale).sin()).collect()
    }

    /// Every instruction set's copy of the three kernels against plain sums in the promised
    /// order, bit for bit, on shapes with and without whole tiles.
    #[test]
    fn every_copy_gives_the_bits_of_the_plain_sums() {
        for &(image, kernel, stride, oc, batch) in &[
            ((9, 9, 3), 3, 2, 16, 3),
            ((7, 6, 4), 2, 1, 32, 2),
            ((8, 8, 2), 4, 2, 48, 1),
            ((5, 5, 8), 2, 1, 8, 2),
            ((6, 5, 1), 2, 2, 3, 2),
            // Kernel rows of 24 values whose neighbouring pixels' rows start 12 apart (rows of
            // 6 and 7 pixels: lined-up groups and single pixels).
            ((12, 28, 3), 8, 4, 16, 2),
            ((16, 16, 6), 4, 2, 16, 1),
        ] {
            let (bases, offsets) = layout(image, kernel, stride, batch);
            let (c, k) = (image.2, offsets.len());
            let run = kernel * c;
            let src = values(batch * image.0 * image.1 * c, 0.37);
            let x = Patches {
                src: &src,
                bases: &bases,
                offsets: &offsets,
            };
            let rows = bases.len();
            let (wt, bias) = (values(k * oc, 0.71), values(oc, 1.3));
            let grad_out = values(rows * oc, 0.53);
            let patch = |p: usize, j: usize| src[bases[p] + offsets[j]];
            let mut want_out = vec![0.0f32; rows * oc];
            let mut want_gwt = vec![0.0f32; k * oc];
            let mut want_gbias = vec![0.0f32; oc];
            for (o, s) in want_gbias.iter_mut().enumerate() {
                for p in 0..rows {
                    *s += grad_out[p * oc + o];
                }
            }
            let mut want_gsrc = vec![0.0f32; src.len()];
            for p in 0..rows {
                for o in 0..oc {
                    let mut y = bias[o];
                    for j in 0..k {
                        y = patch(p, j).mul_add(wt[j * oc + o], y);
                    }
                    want_out[p * oc + o] = y;
                }
            }
            for j in 0..k {
                for o in 0..oc {
                    let mut s = 0.0f32;
                    for p in 0..rows {
                        s = patch(p, j).mul_add(grad_out[p * oc + o], s);
                    }
                    want_gwt[j * oc + o] = s;
                }
            }
            // The layer's weight, `oc × k`.
            let w: Vec<f32> = (0..oc * k).map(|i| wt[(i % k) * oc + i / k]).collect();
            for p in 0..rows {
                for j in 0..k {
                    let mut s = 0.0f32;
                    for o in 0..oc {
                        s = grad_out[p * oc + o].mul_add(w[o * k + j], s);
                    }
                    want_gsrc[bases[p] + offsets[j]] += s;
                }
            }
            for isa in Isa::available() {
                let shape = format!("{image:?} k{kernel} s{stride} → {oc}, {isa:?}");
                if oc.is_multiple_of(isa.lanes()) {
                    let mut out = vec![0.0; rows * oc];
                    forward(isa, x, run, &wt, &bias, &mut out);
                    assert_eq!(out, want_out, "forward {shape}");
                    let (mut gwt, mut gbias) = (vec![1.0; k * oc], vec![1.0; oc]);
                    grad_weight(isa, x, run, &grad_out, oc, &mut gwt, &mut gbias);
                    assert_eq!(gwt, want_gwt, "grad_weight {shape}");
                    assert_eq!(gbias, want_gbias, "grad_weight's bias {shape}");
                }
                if k.is_multiple_of(isa.lanes()) {
                    let (mut gsrc, mut scratch) = (vec![0.0; src.len()], Vec::new());
                    grad_patches_add(isa, x, &grad_out, &w, &mut gsrc, run, &mut scratch);
                    assert_eq!(gsrc, want_gsrc, "grad_patches_add {shape}");
                }
            }
        }
    }
}
