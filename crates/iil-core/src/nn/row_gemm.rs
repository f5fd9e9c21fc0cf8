//! `c = a · b` with `b` row-major and read along its rows: a tile of [`TILE_ROWS`] rows of `c`
//! × vectors of its columns stays in registers while the inner dimension passes, each sum
//! from zero with one fused multiply-add per term, in order. Nothing is packed.
//!
//! Two callers: a convolution's input gradient (its patch gradients `grad_out · W`,
//! [`super::conv_kernels::grad_patches_add`]), and the large products of a linear layer's
//! backward pass ([`super::gemm::gemm`]). There these are the sums matrixmultiply forms: its
//! kernels sum blocks of [`MATRIXMULTIPLY_KC`] terms from zero with fused multiply-adds and
//! store the first block's sum when `c` is overwritten, so for an inner dimension up to that
//! block the bits are the same, without its packing of both operands.

use super::lanes::Lanes;
#[cfg(target_arch = "x86_64")]
use super::lanes::{Ymm, Zmm};
use super::panel_gemm::Isa;

/// The inner dimension of one block of matrixmultiply's f32 kernels (its `S_KC`).
pub(crate) const MATRIXMULTIPLY_KC: usize = 256;

/// Rows of `c` per tile.
pub(crate) const TILE_ROWS: usize = 6;

/// A matrix read through strides: entry `(i, l)` is `data[i · rs + l · cs]`.
#[derive(Clone, Copy)]
pub(crate) struct Strided<'a> {
    pub data: &'a [f32],
    pub rs: usize,
    pub cs: usize,
}

/// The product `a · b` of an `m × inner` matrix `a` and a row-major `inner × n` matrix `b`.
#[derive(Clone, Copy)]
pub(crate) struct RowProduct<'a> {
    pub a: Strided<'a>,
    pub m: usize,
    pub inner: usize,
    pub b: &'a [f32],
    pub n: usize,
}

/// `c[i][j] = Σ_l a(i, l) · b[l][j]`; `c` is row-major `m × n`, overwritten.
///
/// # Panics
/// If a slice is shorter than the shapes say, or `isa`'s lanes do not divide `n`.
pub(crate) fn row_gemm(isa: Isa, p: RowProduct<'_>, c: &mut [f32]) {
    let RowProduct { a, m, inner, b, n } = p;
    if m == 0 || n == 0 {
        return;
    }
    if inner == 0 {
        c[..m * n].fill(0.0);
        return;
    }
    let last = (m - 1) * a.rs + (inner - 1) * a.cs;
    assert!(a.data.len() > last, "row_gemm: a");
    assert!(b.len() >= inner * n && c.len() >= m * n, "row_gemm: b or c");
    assert!(n.is_multiple_of(isa.lanes()), "row_gemm: lanes");
    // SAFETY: the shapes are asserted above; each copy runs on a CPU with its features.
    unsafe {
        match isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => row_gemm_avx512(p, c),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => row_gemm_avx2(p, c),
            Isa::Portable => row_gemm_by::<f32>(p, c),
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn row_gemm_avx512(p: RowProduct<'_>, c: &mut [f32]) {
    // SAFETY: forwarded.
    unsafe { row_gemm_by::<Zmm>(p, c) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn row_gemm_avx2(p: RowProduct<'_>, c: &mut [f32]) {
    // SAFETY: forwarded.
    unsafe { row_gemm_by::<Ymm>(p, c) }
}

#[inline(always)]
unsafe fn row_gemm_by<L: Lanes>(p: RowProduct<'_>, c: &mut [f32]) {
    for start in (0..p.m).step_by(TILE_ROWS) {
        let a = Strided {
            data: &p.a.data[start * p.a.rs..],
            ..p.a
        };
        let m = TILE_ROWS.min(p.m - start);
        // SAFETY: the caller's bounds, from row `start` on.
        unsafe { tile_rows::<L>(RowProduct { a, m, ..p }, &mut c[start * p.n..]) };
    }
}

/// `out[r][j] = Σ_l a(r, l) · b[l][j]` for `m ≤ TILE_ROWS` rows (`out` with rows of `n`
/// values), in column blocks of four vectors, then one.
///
/// # Safety
/// `a` must hold `m × inner` entries, `b` `inner × n` values and `out` `m × n`; the lanes of
/// `L` must divide `n`, and the CPU must have `L`'s instruction set.
#[inline(always)]
pub(crate) unsafe fn tile_rows<L: Lanes>(p: RowProduct<'_>, out: &mut [f32]) {
    let mut col = 0;
    // SAFETY: columns col..col + width ≤ n, rows < m (the caller's bounds).
    unsafe {
        while col + 4 * L::N <= p.n {
            tile::<L, 4>(p, col, out);
            col += 4 * L::N;
        }
        while col < p.n {
            tile::<L, 1>(p, col, out);
            col += L::N;
        }
    }
}

#[allow(clippy::needless_range_loop)]
#[inline(always)]
unsafe fn tile<L: Lanes, const V: usize>(p: RowProduct<'_>, col: usize, out: &mut [f32]) {
    let RowProduct { a, m, inner, b, n } = p;
    // SAFETY: the caller's bounds.
    unsafe {
        let mut acc = [[L::splat(0.0); V]; TILE_ROWS];
        let mut b_l = b.as_ptr().add(col);
        for l in 0..inner {
            let mut bv = [L::splat(0.0); V];
            for v in 0..V {
                bv[v] = L::load(b_l.add(v * L::N));
            }
            for r in 0..TILE_ROWS {
                if r < m {
                    let d = L::splat(*a.data.get_unchecked(r * a.rs + l * a.cs));
                    for v in 0..V {
                        acc[r][v] = L::mul_add(d, bv[v], acc[r][v]);
                    }
                }
            }
            b_l = b_l.add(n);
        }
        for r in 0..m {
            for v in 0..V {
                acc[r][v].store(out.as_mut_ptr().add(r * n + col + v * L::N));
            }
        }
    }
}
