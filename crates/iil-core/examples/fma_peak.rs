//! The machine's f32 multiply-add peak on one core, the yardstick of `benchmarks/torch_nn.py`'s
//! "fraction of the FMA peak": independent chains of fused multiply-adds on the widest
//! registers the CPU has (AVX-512: 16 lanes; AVX2: 8), enough of them to hide the latency,
//! timed in thread CPU time. Prints one JSON object: `gmac_per_s`, `lanes`.
//!
//! `cargo run --release -p iil-core --example fma_peak`

#[path = "../benches/support/cpu_time.rs"]
mod cpu_time;
use cpu_time::thread_cpu_ns;

/// Independent accumulators (two FMA units × a latency of four cycles, with room to spare).
const CHAINS: usize = 12;
/// Multiply-adds per chain and round.
const STEPS: usize = 1 << 22;

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn chains_avx512(x: f32) -> f32 {
    use std::arch::x86_64::*;
    let (a, b) = (_mm512_set1_ps(0.999_999), _mm512_set1_ps(x));
    let mut acc = [_mm512_set1_ps(1.0); CHAINS];
    for _ in 0..STEPS {
        for c in &mut acc {
            *c = _mm512_fmadd_ps(*c, a, b);
        }
    }
    acc.iter().map(|&c| _mm512_reduce_add_ps(c)).sum()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn chains_avx2(x: f32) -> f32 {
    use std::arch::x86_64::*;
    let (a, b) = (_mm256_set1_ps(0.999_999), _mm256_set1_ps(x));
    let mut acc = [_mm256_set1_ps(1.0); CHAINS];
    for _ in 0..STEPS {
        for c in &mut acc {
            *c = _mm256_fmadd_ps(*c, a, b);
        }
    }
    let mut out = [0.0f32; 8];
    let sum = acc
        .iter()
        .fold(_mm256_setzero_ps(), |s, &c| _mm256_add_ps(s, c));
    // SAFETY: `out` holds 8 values.
    unsafe { _mm256_storeu_ps(out.as_mut_ptr(), sum) };
    out.iter().sum()
}

/// Runs the widest copy once: (lanes, the result).
fn round(x: f32) -> (usize, f32) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F.
            return (16, unsafe { chains_avx512(x) });
        }
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has AVX2 and FMA.
            return (8, unsafe { chains_avx2(x) });
        }
    }
    let mut acc = [1.0f32; CHAINS];
    for _ in 0..STEPS {
        for c in &mut acc {
            *c = c.mul_add(0.999_999, x);
        }
    }
    (1, acc.iter().sum())
}

fn main() {
    let mut best = 0.0f64;
    let mut lanes = 1;
    for i in 0..7 {
        let start = thread_cpu_ns();
        let (l, r) = round(std::hint::black_box(1e-3 * i as f32));
        let ns = (thread_cpu_ns() - start) as f64;
        std::hint::black_box(r);
        lanes = l;
        best = best.max((CHAINS * STEPS * l) as f64 / ns);
    }
    println!("{{\"gmac_per_s\": {best:.1}, \"lanes\": {lanes}}}");
}
