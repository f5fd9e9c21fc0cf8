//! Run-time CPU dispatch for the element loops: the portable build targets SSE2 only, so hot
//! loops are compiled again for AVX-512 and for AVX2 + FMA, and the widest copy the CPU runs
//! is taken (checked at run time, as matrixmultiply does for its kernels). The copies do the
//! same operations on wider vectors (Rust never contracts `a * b + c` into an FMA), so they
//! give the same bits. The loops use `f32::mul_add`, which is one instruction with FMA (and on
//! aarch64); only on x86-64 CPUs without FMA (before 2013) does the portable copy fall back to
//! the slower library `fmaf`.

/// Defines `fn name(args)` whose body runs compiled for AVX-512 or AVX2 + FMA on CPUs that
/// have them, and as portable code elsewhere. Everything the body calls should be
/// `#[inline(always)]` so that it is compiled into every copy.
macro_rules! multiversion {
    ($(#[$attr:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $(#[$attr])*
        $vis fn $name($($arg: $ty),*) {
            #[inline(always)]
            fn portable($($arg: $ty),*) $body

            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx2,fma")]
            unsafe fn avx512($($arg: $ty),*) {
                portable($($arg),*)
            }

            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn avx2_fma($($arg: $ty),*) {
                portable($($arg),*)
            }

            #[cfg(target_arch = "x86_64")]
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                if std::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU has the features `avx512` is compiled for.
                    return unsafe { avx512($($arg),*) };
                }
                // SAFETY: the CPU has the features `avx2_fma` is compiled for.
                return unsafe { avx2_fma($($arg),*) };
            }
            portable($($arg),*)
        }
    };
}

pub(crate) use multiversion;
