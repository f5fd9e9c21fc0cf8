//! Row-major matrix products on f32 slices, computed by nalgebra's GEMM through strided views,
//! so no data is copied or allocated.
//!
//! nalgebra hands dynamic products with every dimension above 5 to matrixmultiply, which takes
//! any strides. Its fallback for smaller ones (`gemv`/`axcpy`) walks a column with the length
//! of the underlying *slice* instead of the number of rows, which for row-strided views reads
//! past the end (nalgebra 0.35.0, `blas_uninit.rs`, `axcpy_uninit`). Products with a dimension
//! of 5 or less therefore use the plain loop [`small_gemm`]; they are tiny by definition.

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
        Mat { data, rows, cols, transposed: false }
    }

    /// The transpose of the stored matrix (a `cols × rows` view of the same memory).
    pub fn t(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Mat { data, rows, cols, transposed: true }
    }

    /// Element `(i, j)` of the logical (possibly transposed) matrix.
    #[inline(always)]
    fn at(&self, i: usize, j: usize) -> f32 {
        if self.transposed { self.data[j * self.cols + i] } else { self.data[i * self.cols + j] }
    }

    /// Rows and columns of the logical matrix.
    fn shape(&self) -> (usize, usize) {
        if self.transposed { (self.cols, self.rows) } else { (self.rows, self.cols) }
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
    if m <= SMALL_DIM || n <= SMALL_DIM || k <= SMALL_DIM {
        small_gemm(&mut c[..m * n], a, b, beta);
        return;
    }
    let (a, b) = (a.view(), b.view());
    let mut c = ViewMut::from_slice_with_strides_generic(
        &mut c[..m * n],
        Dyn(m),
        Dyn(n),
        Dyn(n),
        Dyn(1),
    );
    c.gemm(1.0, &a, &b, beta);
}

/// nalgebra's threshold: above it in every dimension, matrixmultiply does the product.
const SMALL_DIM: usize = 5;

/// `c = a · b + beta · c` by definition, for products with a small dimension.
fn small_gemm(c: &mut [f32], a: Mat<'_>, b: Mat<'_>, beta: f32) {
    let ((m, k), (_, n)) = (a.shape(), b.shape());
    for i in 0..m {
        let row = &mut c[i * n..(i + 1) * n];
        if beta == 0.0 {
            row.fill(0.0);
        } else if beta != 1.0 {
            row.iter_mut().for_each(|x| *x *= beta);
        }
        for p in 0..k {
            let a_ip = a.at(i, p);
            for (j, x) in row.iter_mut().enumerate() {
                *x += a_ip * b.at(p, j);
            }
        }
    }
}

#[cfg(test)]
mod tests {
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

    #[test]
    fn matches_naive_product_in_every_transpose_combination() {
        // Sizes on both sides of nalgebra's small-matrix threshold.
        for &(m, k, n) in &[(2, 3, 4), (7, 9, 11), (1, 16, 2), (33, 6, 8), (32, 16, 2), (6, 5, 9)] {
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
