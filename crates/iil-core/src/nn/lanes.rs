//! SIMD vectors of f32 lanes for the kernels of [`super::panel_gemm`], one type per
//! instruction set: [`Zmm`] (AVX-512, 16 lanes), [`Ymm`] (AVX2 + FMA, 8 lanes) and plain `f32`
//! (one lane, any CPU). The kernels are written once, generic over [`Lanes`], and compiled
//! into a function with the matching `#[target_feature]`, which run-time detection picks.
//! Every operation rounds as its scalar counterpart (`mul_add` is one fused rounding), so all
//! three give the same bits.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// A vector of `N` f32 lanes.
///
/// # Safety
/// The methods may only run on a CPU with the type's instruction set, and pointers must be
/// valid for `N` values.
pub(crate) trait Lanes: Copy {
    /// Lanes per vector.
    const N: usize;
    /// Every lane `x`.
    unsafe fn splat(x: f32) -> Self;
    /// `N` values from `p`.
    unsafe fn load(p: *const f32) -> Self;
    /// Writes the lanes to `p`.
    unsafe fn store(self, p: *mut f32);
    /// `a · b + c` with one rounding.
    unsafe fn mul_add(a: Self, b: Self, c: Self) -> Self;
    /// `a + b`.
    unsafe fn add(a: Self, b: Self) -> Self;
    /// LeakyReLU: `x` where `x > 0`, else `slope · x`.
    unsafe fn leaky_relu(x: Self, slope: Self) -> Self;
}

impl Lanes for f32 {
    const N: usize = 1;
    #[inline(always)]
    unsafe fn splat(x: f32) -> Self {
        x
    }
    #[inline(always)]
    unsafe fn load(p: *const f32) -> Self {
        // SAFETY: the caller passes a pointer valid for one value.
        unsafe { *p }
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f32) {
        // SAFETY: as for `load`.
        unsafe { *p = self }
    }
    #[inline(always)]
    unsafe fn mul_add(a: Self, b: Self, c: Self) -> Self {
        a.mul_add(b, c)
    }
    #[inline(always)]
    unsafe fn add(a: Self, b: Self) -> Self {
        a + b
    }
    #[inline(always)]
    unsafe fn leaky_relu(x: Self, slope: Self) -> Self {
        if x > 0.0 { x } else { slope * x }
    }
}

/// 16 lanes in an AVX-512 register.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct Zmm(__m512);

#[cfg(target_arch = "x86_64")]
impl Lanes for Zmm {
    const N: usize = 16;
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn splat(x: f32) -> Self {
        Zmm(_mm512_set1_ps(x))
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn load(p: *const f32) -> Self {
        // SAFETY: the caller passes a pointer valid for 16 values.
        Zmm(unsafe { _mm512_loadu_ps(p) })
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn store(self, p: *mut f32) {
        // SAFETY: as for `load`.
        unsafe { _mm512_storeu_ps(p, self.0) }
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn mul_add(a: Self, b: Self, c: Self) -> Self {
        Zmm(_mm512_fmadd_ps(a.0, b.0, c.0))
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn add(a: Self, b: Self) -> Self {
        Zmm(_mm512_add_ps(a.0, b.0))
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn leaky_relu(x: Self, slope: Self) -> Self {
        let positive = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(x.0, _mm512_setzero_ps());
        Zmm(_mm512_mask_blend_ps(
            positive,
            _mm512_mul_ps(slope.0, x.0),
            x.0,
        ))
    }
}

/// 8 lanes in an AVX2 register (with FMA).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct Ymm(__m256);

#[cfg(target_arch = "x86_64")]
impl Lanes for Ymm {
    const N: usize = 8;
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn splat(x: f32) -> Self {
        Ymm(_mm256_set1_ps(x))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn load(p: *const f32) -> Self {
        // SAFETY: the caller passes a pointer valid for 8 values.
        Ymm(unsafe { _mm256_loadu_ps(p) })
    }
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn store(self, p: *mut f32) {
        // SAFETY: as for `load`.
        unsafe { _mm256_storeu_ps(p, self.0) }
    }
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn mul_add(a: Self, b: Self, c: Self) -> Self {
        Ymm(_mm256_fmadd_ps(a.0, b.0, c.0))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn add(a: Self, b: Self) -> Self {
        Ymm(_mm256_add_ps(a.0, b.0))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn leaky_relu(x: Self, slope: Self) -> Self {
        let positive = _mm256_cmp_ps::<_CMP_GT_OQ>(x.0, _mm256_setzero_ps());
        Ymm(_mm256_blendv_ps(_mm256_mul_ps(slope.0, x.0), x.0, positive))
    }
}
