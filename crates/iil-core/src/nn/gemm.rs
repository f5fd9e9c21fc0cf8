//! Row-major matrix products on f32 slices, without copying the operands.
//!
//! Large products go to nalgebra's GEMM through strided views; nalgebra hands dynamic products
//! with every dimension above 5 to matrixmultiply (packed, SIMD micro-kernels, any strides),
//! which allocates one transient packing buffer per call. Small products — the policy MLPs of
//! the thesis, where that packing and allocation would cost more than the arithmetic — use
//! the loops of [`super::small_gemm`], which allocate nothing; so does a layer's `x · Wᵀ`
//! whenever `small_gemm` repacks `Wᵀ` (up to 4096 weights), at any batch: its row blocks
//! (AVX-512 where present) keep pace with matrixmultiply's kernels on TIPS' 500-candidate
//! batches without the packing allocation. (nalgebra's own small-matrix
//! fallback is no option: `axcpy_uninit` in nalgebra 0.35.0 walks a column with the length of
//! the underlying *slice*, which for row-strided views reads past its end.) A large product
//! that overwrites `c` with a row-major `b` and an inner dimension within one block of
//! matrixmultiply's kernels (a linear layer's backward pass) goes to [`super::row_gemm`]
//! instead, which forms the same sums without packing the operands.

use super::conv_kernels::isa_for;
use super::row_gemm::{MATRIXMULTIPLY_KC, RowProduct, Strided, row_gemm};
use super::small_gemm::{repacks, small_gemm};
use nalgebra::{Dyn, MatrixView, MatrixViewMut};

type View<'a> = MatrixView<'a, f32, Dyn, Dyn, Dyn, Dyn>;
type ViewMut<'a> = MatrixViewMut<'a, f32, Dyn, Dyn, Dyn, Dyn>;

/// A row-major `rows × cols` matrix stored in `data`, read as is or transposed.
#[derive(Clone, Copy)]
pub(crate) struct Mat<'a> {
    pub data: &'a [f32],
    pub rows: usize,
    pub cols: usize,
    pub transposed: bool,
}

impl<'a> Mat<'a> {
    /// The matrix as stored.
    pub fn new(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Mat {
            data,
            rows,
            cols,
            transposed: false,
        }
    }

    /// The transpose of the stored matrix (a `cols × rows` view of the same memory).
    pub fn t(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Mat {
            data,
            rows,
            cols,
            transposed: true,
        }
    }

    /// The transpose of this logical matrix (same memory).
    pub fn transpose(self) -> Self {
        Mat {
            transposed: !self.transposed,
            ..self
        }
    }

    /// Rows and columns of the logical matrix.
    pub fn shape(&self) -> (usize, usize) {
        if self.transposed {
            (self.cols, self.rows)
        } else {
            (self.rows, self.cols)
        }
    }

    /// The logical matrix as strides over its memory.
    fn strided(self) -> Strided<'a> {
        let (rs, cs) = if self.transposed {
            (1, self.cols)
        } else {
            (self.cols, 1)
        };
        Strided {
            data: &self.data[..self.rows * self.cols],
            rs,
            cs,
        }
    }

    fn view(self) -> View<'a> {
        let (rows, cols, rstride, cstride) = if self.transposed {
            (self.cols, self.rows, 1, self.cols)
        } else {
            (self.rows, self.cols, self.cols, 1)
        };
        View::from_slice_with_strides_generic(
            &self.data[..self.rows * self.cols],
            Dyn(rows),
            Dyn(cols),
            Dyn(rstride),
            Dyn(cstride),
        )
    }
}

/// `c = a · b + beta · c`, with `c` a row-major `m × n` matrix (`m` rows of `a`, `n` columns
/// of `b`). `beta = 0` overwrites `c` without reading it.
pub(crate) fn gemm(c: &mut [f32], a: Mat<'_>, b: Mat<'_>, beta: f32) {
    let ((m, k), (k2, n)) = (a.shape(), b.shape());
    assert_eq!(k, k2, "gemm: inner dimensions differ");
    if m <= NALGEBRA_SMALL_DIM
        || n <= NALGEBRA_SMALL_DIM
        || k <= NALGEBRA_SMALL_DIM
        || m * n * k < LARGE_PRODUCT
        || (repacks(a, b) && !a.transposed)
    {
        small_gemm(&mut c[..m * n], a, b, beta);
        return;
    }
    if beta == 0.0 && !b.transposed && k <= MATRIXMULTIPLY_KC {
        let product = RowProduct {
            a: a.strided(),
            m,
            inner: k,
            b: b.data,
            n,
        };
        row_gemm(isa_for(n), product, c);
        return;
    }
    let (a, b) = (a.view(), b.view());
    let mut c =
        ViewMut::from_slice_with_strides_generic(&mut c[..m * n], Dyn(m), Dyn(n), Dyn(n), Dyn(1));
    c.gemm(1.0, &a, &b, beta);
}

/// nalgebra's threshold: above it in every dimension, matrixmultiply does the product.
const NALGEBRA_SMALL_DIM: usize = 5;

/// Multiply-adds from which matrixmultiply's packing pays off (measured on the MLP benches:
/// a 32×16·16×16 product is faster in the plain loops).
const LARGE_PRODUCT: usize = 32 * 32 * 32;

#[cfg(test)]
mod tests {
    use super::super::panel_gemm::Isa;
    use super::*;

    fn naive(a: &[f32], b: &[f32], m: usize, k: usize, n: usize) -> Vec<f32> {
        let mut c = vec![0.0; m * n];
        for i in 0..m {
            for j in 0..n {
                c[i * n + j] = (0..k).map(|p| a[i * k + p] * b[p * n + j]).sum();
            }
        }
        c
    }

    fn transpose(a: &[f32], rows: usize, cols: usize) -> Vec<f32> {
        let mut t = vec![0.0; a.len()];
        for i in 0..rows {
            for j in 0..cols {
                t[j * rows + i] = a[i * cols + j];
            }
        }
        t
    }

    /// [`row_gemm`] gives the bits of matrixmultiply (through nalgebra, as `gemm` called it
    /// before) in every instruction set's copy, on shapes with and without whole tiles and
    /// vectors, `a` as stored and transposed.
    #[test]
    fn row_gemm_gives_the_bits_of_matrixmultiply() {
        let shapes = [
            (32, 64, 512),
            (64, 32, 512),
            (13, 7, 48),
            (6, 256, 16),
            (9, 100, 24),
        ];
        for &(m, k, n) in &shapes {
            let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
            let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.73).cos()).collect();
            let at = transpose(&a, m, k);
            for ma in [Mat::new(&a, m, k), Mat::t(&at, k, m)] {
                let mut want = vec![f32::NAN; m * n];
                let mut view = ViewMut::from_slice_with_strides_generic(
                    &mut want,
                    Dyn(m),
                    Dyn(n),
                    Dyn(n),
                    Dyn(1),
                );
                view.gemm(1.0, &ma.view(), &Mat::new(&b, k, n).view(), 0.0);
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                for isa in Isa::available() {
                    if n.is_multiple_of(isa.lanes()) {
                        let mut got = vec![f32::NAN; m * n];
                        let product = RowProduct {
                            a: ma.strided(),
                            m,
                            inner: k,
                            b: &b,
                            n,
                        };
                        row_gemm(isa, product, &mut got);
                        assert_eq!(bits(&got), bits(&want), "{m}x{k}x{n} {isa:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn matches_naive_product_in_every_transpose_combination() {
        // Sizes on both sides of nalgebra's small-matrix threshold.
        for &(m, k, n) in &[
            (2, 3, 4),
            (7, 9, 11),
            (1, 16, 2),
            (33, 6, 8),
            (32, 16, 2),
            (6, 5, 9),
            (40, 37, 35),
            (16, 32, 4),
            (9, 7, 3),
            (3, 19, 17),
            (64, 40, 48),
        ] {
            let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
            let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.73).cos()).collect();
            let want = naive(&a, &b, m, k, n);
            let (at, bt) = (transpose(&a, m, k), transpose(&b, k, n));
            for (ma, mb) in [
                (Mat::new(&a, m, k), Mat::new(&b, k, n)),
                (Mat::t(&at, k, m), Mat::new(&b, k, n)),
                (Mat::new(&a, m, k), Mat::t(&bt, n, k)),
                (Mat::t(&at, k, m), Mat::t(&bt, n, k)),
            ] {
                for beta in [0.0, 1.0] {
                    let mut c = vec![1.0; m * n];
                    gemm(&mut c, ma, mb, beta);
                    for (got, want) in c.iter().zip(&want) {
                        let want = want + beta;
                        assert!((got - want).abs() < 1e-5, "{m}x{k}x{n}: {got} vs {want}");
                    }
                }
            }
        }
    }
}
