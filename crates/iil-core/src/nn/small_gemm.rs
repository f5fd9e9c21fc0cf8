//! `c = a · b + beta · c` for small row-major matrices, in loops the compiler vectorises.
//!
//! The workhorse is [`accumulate_row`]: a row of `c` gains `Σ_p a(i, p) · b[p]` over the
//! contiguous rows of `b`, with a block of sums held in registers. A transposed `b` (the
//! `x · Wᵀ` of a linear layer) is first transposed into a stack buffer when enough rows of `a`
//! share it; otherwise its rows are contiguous dot products. A product with few columns but
//! many rows (a first layer's weight gradient) is computed as `cᵀ = bᵀ · aᵀ` and transposed
//! back. Each case is covered by the product test in `gemm.rs`.

use super::gemm::Mat;
use std::mem::MaybeUninit;

/// `c = a · b + beta · c`; `c` is row-major `m × n`. Compiled three times: portable, AVX2 +
/// FMA (as [`super::simd::multiversion`] does) and AVX-512, whose 32 vector registers hold
/// twice the row block (for products with a block of rows); the CPU's best is chosen at run
/// time. All give the same bits.
pub(crate) fn small_gemm(c: &mut [f32], a: Mat<'_>, b: Mat<'_>, beta: f32) {
    #[cfg(target_arch = "x86_64")]
    {
        // Only the row blocks gain: row by row, one 16-wide register per block would halve
        // the sums in flight, so the other products stay with AVX2.
        if !a.transposed
            && a.shape().0 >= 8
            && std::is_x86_feature_detected!("avx512f")
            && std::is_x86_feature_detected!("avx2")
            && std::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has the features `small_gemm_avx512` is compiled for.
            return unsafe { small_gemm_avx512(c, a, b, beta) };
        }
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has the features `small_gemm_avx2` is compiled for.
            return unsafe { small_gemm_avx2(c, a, b, beta) };
        }
    }
    small_gemm_portable::<4>(c, a, b, beta)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn small_gemm_avx2(c: &mut [f32], a: Mat<'_>, b: Mat<'_>, beta: f32) {
    small_gemm_portable::<4>(c, a, b, beta)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn small_gemm_avx512(c: &mut [f32], a: Mat<'_>, b: Mat<'_>, beta: f32) {
    small_gemm_portable::<8>(c, a, b, beta)
}

/// Largest transposed `b` (in values) that is repacked on the stack (16 KiB).
const PACK: usize = 4096;
/// Rows of `a` from which repacking a transposed `b` pays off.
const PACK_MIN_ROWS: usize = 4;
/// Columns of `b` from which the repacked product beats dot products (narrower products would
/// run in the slower column tail of [`accumulate_row`]).
const PACK_MIN_COLUMNS: usize = 8;

/// Whether [`small_gemm`] repacks `b` (a transposed `b` that fits the stack buffer, for at
/// least [`PACK_MIN_ROWS`] rows and [`PACK_MIN_COLUMNS`] columns): its row-block loops then run
/// at any number of rows.
#[inline(always)]
pub(crate) fn repacks(a: Mat<'_>, b: Mat<'_>) -> bool {
    let ((m, k), (_, n)) = (a.shape(), b.shape());
    b.transposed && k * n <= PACK && m >= PACK_MIN_ROWS && n >= PACK_MIN_COLUMNS
}

/// The product with row blocks of `ROWS` × [`BLOCK`] sums in registers.
#[inline(always)]
fn small_gemm_portable<const ROWS: usize>(c: &mut [f32], a: Mat<'_>, b: Mat<'_>, beta: f32) {
    let ((m, k), (_, n)) = (a.shape(), b.shape());
    if beta == 0.0 {
        c.fill(0.0);
    } else if beta != 1.0 {
        c.iter_mut().for_each(|x| *x *= beta);
    }
    if repacks(a, b) {
        // b = dᵀ with d stored n × k: write b (k × n) row-major.
        let mut packed = [MaybeUninit::<f32>::uninit(); PACK];
        for (j, d_row) in b.data[..n * k].chunks_exact(k).enumerate() {
            for (p, &x) in d_row.iter().enumerate() {
                packed[p * n + j].write(x);
            }
        }
        // SAFETY: the loops wrote every index p·n + j of 0..k·n (j < n, p < k), and
        // MaybeUninit<f32> has the layout of f32.
        let packed = unsafe { std::slice::from_raw_parts(packed.as_ptr().cast::<f32>(), k * n) };
        let b = Mat::new(packed, k, n);
        return accumulate::<ROWS>(c, a, b);
    }
    if a.transposed
        && !b.transposed
        && n < PACK_MIN_COLUMNS
        && m >= PACK_MIN_COLUMNS
        && m * n <= PACK
    {
        // Few columns but many rows (a first layer's weight gradient): cᵀ = bᵀ · aᵀ has many
        // columns, so compute it on the stack and add its transpose.
        let mut c_t = [MaybeUninit::<f32>::uninit(); PACK];
        for x in &mut c_t[..n * m] {
            x.write(0.0);
        }
        // SAFETY: the first n·m values were just written; MaybeUninit<f32> has f32's layout.
        let c_t = unsafe { std::slice::from_raw_parts_mut(c_t.as_mut_ptr().cast::<f32>(), n * m) };
        accumulate::<ROWS>(c_t, b.transpose(), a.transpose());
        for (j, c_t_row) in c_t.chunks_exact(m).enumerate() {
            for (i, &x) in c_t_row.iter().enumerate() {
                c[i * n + j] += x;
            }
        }
        return;
    }
    if !b.transposed {
        return accumulate::<ROWS>(c, a, b);
    }
    // c[i][j] += a(i) · d[j], with b = dᵀ and d's rows contiguous.
    for (i, c_row) in c.chunks_exact_mut(n).enumerate() {
        for (d_row, x) in b.data.chunks_exact(k).zip(c_row.iter_mut()) {
            *x += if a.transposed {
                (0..k).map(|p| a.data[p * m + i] * d_row[p]).sum::<f32>()
            } else {
                dot(&a.data[i * k..(i + 1) * k], d_row)
            };
        }
    }
}

/// `c += a · b` for a `b` stored as is, in blocks of `ROWS` rows where `a` is not transposed.
#[inline(always)]
fn accumulate<const ROWS: usize>(c: &mut [f32], a: Mat<'_>, b: Mat<'_>) {
    let ((m, k), (_, n)) = (a.shape(), b.shape());
    let mut done = 0;
    if !a.transposed {
        // Blocks of rows share each load of `b` (one row at a time would wait on the latency
        // of its few accumulator chains): `ROWS` × 16 columns, or 8 rows × 8 for narrow `c`.
        done = if n >= BLOCK {
            accumulate_rows::<ROWS, BLOCK>(c, n, &a.data[..m * k], k, b.data)
        } else {
            accumulate_rows::<8, 8>(c, n, &a.data[..m * k], k, b.data)
        };
    }
    for (i, c_row) in c.chunks_exact_mut(n).enumerate().skip(done) {
        if a.transposed {
            accumulate_row(c_row, k, |p| a.data[p * m + i], b.data);
        } else {
            let a_row = &a.data[i * k..(i + 1) * k];
            accumulate_row(c_row, k, |p| a_row[p], b.data);
        }
    }
}

/// `c += a · b` for the first rows of `c` (`n` columns) in blocks of `R` rows (row-major `a`
/// with `k` columns) and returns how many rows it did. Each value is summed in the order of
/// [`accumulate_row`] (from `c`, one `mul_add` per `p` in turn), so both give the same bits.
#[inline(always)]
fn accumulate_rows<const R: usize, const W: usize>(
    c: &mut [f32],
    n: usize,
    a: &[f32],
    k: usize,
    b: &[f32],
) -> usize {
    let b = &b[..k * n];
    let blocks = c.len() / (R * n);
    for (c_rows, a_rows) in c
        .chunks_exact_mut(R * n)
        .zip(a.chunks_exact(R * k))
        .take(blocks)
    {
        assert_eq!(a_rows.len(), R * k);
        let mut j0 = 0;
        while j0 + W <= n {
            let mut acc = [[0.0f32; W]; R];
            for (r, acc_r) in acc.iter_mut().enumerate() {
                acc_r.copy_from_slice(&c_rows[r * n + j0..r * n + j0 + W]);
            }
            for p in 0..k {
                let b_block: [f32; W] = b[p * n + j0..p * n + j0 + W]
                    .try_into()
                    .expect("a full block");
                for (r, acc_r) in acc.iter_mut().enumerate() {
                    // SAFETY: r < R and p < k, and `a_rows` holds R·k values (asserted above);
                    // a checked index would cost a compare per multiply-add in this loop.
                    let x = unsafe { *a_rows.get_unchecked(r * k + p) };
                    for jj in 0..W {
                        acc_r[jj] = b_block[jj].mul_add(x, acc_r[jj]);
                    }
                }
            }
            for (r, acc_r) in acc.iter().enumerate() {
                c_rows[r * n + j0..r * n + j0 + W].copy_from_slice(acc_r);
            }
            j0 += W;
        }
        if j0 < n {
            for (c_row, a_row) in c_rows.chunks_exact_mut(n).zip(a_rows.chunks_exact(k)) {
                for (p, b_row) in b.chunks_exact(n).enumerate() {
                    for (s, &x) in c_row[j0..].iter_mut().zip(&b_row[j0..]) {
                        *s = x.mul_add(a_row[p], *s);
                    }
                }
            }
        }
    }
    blocks * R
}

/// `Σ x[i] · y[i]` with eight independent accumulators (so the sum vectorises).
#[inline(always)]
fn dot(x: &[f32], y: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (xc, yc) = (x.chunks_exact(8), y.chunks_exact(8));
    let (x_rest, y_rest) = (xc.remainder(), yc.remainder());
    for (xs, ys) in xc.zip(yc) {
        for l in 0..8 {
            acc[l] = xs[l].mul_add(ys[l], acc[l]);
        }
    }
    let tail: f32 = x_rest.iter().zip(y_rest).map(|(a, b)| a * b).sum();
    acc.iter().sum::<f32>() + tail
}

/// Columns of `c` accumulated in registers at once.
const BLOCK: usize = 16;

/// `c_row += Σ_p a_at(p) · b[p]` for a row-major `b` with `c_row.len()` columns. The sums of a
/// block of columns stay in registers over all `p` (a row AXPY per `p` would store and reload
/// `c_row` every time, and wait on that round trip).
#[inline(always)]
fn accumulate_row(c_row: &mut [f32], k: usize, a_at: impl Fn(usize) -> f32, b: &[f32]) {
    let n = c_row.len();
    let b = &b[..k * n];
    let mut j0 = 0;
    while j0 + BLOCK <= n {
        let mut acc: [f32; BLOCK] = c_row[j0..j0 + BLOCK].try_into().expect("a full block");
        for (p, b_row) in b.chunks_exact(n).enumerate() {
            let a = a_at(p);
            let b_block: &[f32; BLOCK] = b_row[j0..j0 + BLOCK].try_into().expect("a full block");
            for jj in 0..BLOCK {
                acc[jj] = b_block[jj].mul_add(a, acc[jj]);
            }
        }
        c_row[j0..j0 + BLOCK].copy_from_slice(&acc);
        j0 += BLOCK;
    }
    if j0 < n {
        let tail = &mut c_row[j0..];
        for (p, b_row) in b.chunks_exact(n).enumerate() {
            let a = a_at(p);
            for (s, &x) in tail.iter_mut().zip(&b_row[j0..]) {
                *s = x.mul_add(a, *s);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The row blocks (with rows and columns left over) sum in the order of the row-by-row
    /// loop, so the products agree to the bit, in every compiled copy.
    #[test]
    fn row_blocks_give_the_bits_of_single_rows() {
        for &(m, k, n) in &[(13, 10, 64), (21, 64, 8), (9, 7, 20), (17, 33, 5)] {
            let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
            let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.73).cos()).collect();
            let start: Vec<f32> = (0..m * n).map(|i| (i as f32 * 0.11).sin()).collect();
            let mut want = start.clone();
            for (c_row, a_row) in want.chunks_exact_mut(n).zip(a.chunks_exact(k)) {
                accumulate_row(c_row, k, |p| a_row[p], &b);
            }
            let (a, b) = (Mat::new(&a, m, k), Mat::new(&b, k, n));
            let mut four = start.clone();
            accumulate::<4>(&mut four, a, b);
            let mut eight = start.clone();
            accumulate::<8>(&mut eight, a, b);
            let mut dispatched = start;
            small_gemm(&mut dispatched, a, b, 1.0);
            for got in [four, eight, dispatched] {
                assert!(
                    got.iter()
                        .zip(&want)
                        .all(|(x, y)| x.to_bits() == y.to_bits()),
                    "{m}×{k}×{n}"
                );
            }
        }
    }
}
