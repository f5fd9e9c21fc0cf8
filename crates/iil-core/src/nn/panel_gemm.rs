//! A linear layer with its activation fused into one pass, on a batch stored feature-major in
//! panels — the inference kernel of [`super::Network::infer_shared`].
//!
//! Layout ([`Panel`]): the batch, padded to a whole number of SIMD vectors, is cut into
//! panels of [`PANEL_VECTORS`] vectors of samples (the last panel may be narrower), and each
//! panel goes through every layer before the next one starts. A panel stores its samples'
//! features one after the other, each as a contiguous run of the panel's samples: a kernel
//! reads one feature with whole-vector loads and writes its output in the layout the next
//! layer reads, and a panel's activations (64 features × 48 samples: 12 KiB) stay in the L1
//! cache from one layer to the next.
//!
//! Kernel: an output tile of `R` features × `V` vectors of samples stays in registers (AVX-512:
//! 8 × 3, 24 of the 32 registers). It starts at the bias, gains `w[j][p] · x[p]` for each
//! input `p` in turn (the weight broadcast, one fused multiply-add per vector) and leaves
//! through the activation. The weights are read in place (row-major `[output, input]`, as
//! [`super::linear::Linear`] stores them): nothing is packed, so nothing must be repacked when
//! training changes them. Each output is summed in the order of the small GEMM's row blocks
//! (bias, then the inputs in turn, one rounding each), so the result has the bits of the
//! training path's forward pass.

use super::activation::Activation;
use super::lanes::Lanes;
#[cfg(target_arch = "x86_64")]
use super::lanes::{Ymm, Zmm};

/// Vectors of samples per panel (the tile width).
const PANEL_VECTORS: usize = 3;

/// Which compiled copy of the kernel runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Isa {
    /// AVX-512F: 16 lanes, tiles of 8 features.
    #[cfg(target_arch = "x86_64")]
    Avx512,
    /// AVX2 + FMA: 8 lanes, tiles of 4 features.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// Any CPU: one lane, tiles of 4 features.
    Portable,
}

impl Isa {
    /// The best instruction set of this CPU.
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f") {
                return Isa::Avx512;
            }
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                return Isa::Avx2;
            }
        }
        Isa::Portable
    }

    /// Every instruction set this CPU can run (for tests comparing them).
    #[cfg(test)]
    pub fn available() -> Vec<Isa> {
        let mut all = vec![Isa::Portable];
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                all.push(Isa::Avx2);
            }
            if std::is_x86_feature_detected!("avx512f") {
                all.push(Isa::Avx512);
            }
        }
        all
    }

    pub fn lanes(self) -> usize {
        match self {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => Zmm::N,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => Ymm::N,
            Isa::Portable => <f32 as Lanes>::N,
        }
    }
}

/// A panel: samples `start..start + width` of a batch (those from `batch` on are padding).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Panel {
    isa: Isa,
    start: usize,
    width: usize,
    /// Samples of the batch in the panel (the rest is padding).
    real: usize,
}

/// The panels of a batch of `batch` samples for the kernel copy `isa`.
pub(crate) fn panels(batch: usize, isa: Isa) -> impl Iterator<Item = Panel> {
    let lanes = isa.lanes();
    let (padded, full) = (batch.div_ceil(lanes) * lanes, PANEL_VECTORS * lanes);
    (0..padded).step_by(full).map(move |start| Panel {
        isa,
        start,
        width: full.min(padded - start),
        real: full.min(batch - start),
    })
}

impl Panel {
    /// Values of the panel with `features` per sample (padding included).
    pub fn len(self, features: usize) -> usize {
        self.width * features
    }

    /// Writes the panel's samples of the row-major `rows` (`batch × features`) into `panel`,
    /// with 0 for the padding samples.
    pub fn scatter(self, rows: &[f32], features: usize, panel: &mut [f32]) {
        let rows = &rows[self.start * features..(self.start + self.real) * features];
        for (p, run) in panel[..self.len(features)]
            .chunks_exact_mut(self.width)
            .enumerate()
        {
            for (v, row) in run.iter_mut().zip(rows.chunks_exact(features)) {
                *v = row[p];
            }
            run[self.real..].fill(0.0);
        }
    }

    /// Writes the panel's samples from `panel` into the row-major `rows` (`batch × features`).
    pub fn gather(self, panel: &[f32], features: usize, rows: &mut [f32]) {
        let rows = &mut rows[self.start * features..(self.start + self.real) * features];
        for (p, run) in panel[..self.len(features)]
            .chunks_exact(self.width)
            .enumerate()
        {
            for (&v, row) in run.iter().zip(rows.chunks_exact_mut(features)) {
                row[p] = v;
            }
        }
    }
}

/// A linear layer as the kernel reads it: output `j` is
/// `activation(bias[j] + Σ_p weight[j · stride + first + p] · x[p])` over `inputs` inputs.
#[derive(Clone, Copy)]
pub(crate) struct FusedLinear<'a> {
    pub weight: &'a [f32],
    /// Values per weight row (the layer's full input width).
    pub stride: usize,
    /// The column of the first input taken (the inputs before it are folded into `bias`).
    pub first: usize,
    pub inputs: usize,
    pub bias: &'a [f32],
    pub activation: Activation,
}

/// `output = layer(input)` on one panel: `input` holds its `layer.inputs` features,
/// `output` gets `layer.bias.len()`.
///
/// # Panics
/// If a slice is shorter than its shape says.
pub(crate) fn fused_layer(panel: Panel, layer: FusedLinear<'_>, input: &[f32], output: &mut [f32]) {
    let out = layer.bias.len();
    assert!(input.len() >= panel.len(layer.inputs), "fused_layer: input");
    assert!(output.len() >= panel.len(out), "fused_layer: output");
    if out > 0 {
        let last_row = (out - 1) * layer.stride + layer.first + layer.inputs;
        assert!(layer.weight.len() >= last_row, "fused_layer: weight");
    }
    let (x, y) = (input.as_ptr(), output.as_mut_ptr());
    // SAFETY: the slices hold what the panel and the layer's shape address (asserted above),
    // and each copy runs only on a CPU with its features (`Isa::detect`, `Isa::available`).
    unsafe {
        match panel.isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => panel_avx512(panel.width, layer, x, y),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => panel_avx2(panel.width, layer, x, y),
            Isa::Portable => by_width::<f32, 4>(panel.width, layer, x, y),
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn panel_avx512(width: usize, l: FusedLinear<'_>, x: *const f32, y: *mut f32) {
    // SAFETY: forwarded from `fused_layer`.
    unsafe { by_width::<Zmm, 8>(width, l, x, y) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn panel_avx2(width: usize, l: FusedLinear<'_>, x: *const f32, y: *mut f32) {
    // SAFETY: forwarded from `fused_layer`.
    unsafe { by_width::<Ymm, 4>(width, l, x, y) }
}

/// The panel's copy for its number of vectors, in tiles of up to `R` (1, 2, 4 or 8) features.
#[inline(always)]
unsafe fn by_width<L: Lanes, const R: usize>(
    width: usize,
    l: FusedLinear<'_>,
    x: *const f32,
    y: *mut f32,
) {
    // SAFETY: forwarded.
    unsafe {
        match width / L::N {
            3 => panel::<L, R, 3>(l, x, y),
            2 => panel::<L, R, 2>(l, x, y),
            _ => panel::<L, R, 1>(l, x, y),
        }
    }
}

/// One panel of `V` vectors: tiles of `R` features, then the rest in tiles of 4, 2 and 1.
#[inline(always)]
unsafe fn panel<L: Lanes, const R: usize, const V: usize>(
    l: FusedLinear<'_>,
    x: *const f32,
    y: *mut f32,
) {
    let out = l.bias.len();
    let mut j = 0;
    // SAFETY (all tiles): rows j..j + size < out of the weight, bias and output panel.
    while j + R <= out {
        unsafe { tile::<L, R, V>(l, j, x, y) };
        j += R;
    }
    if R > 4 && out - j >= 4 {
        unsafe { tile::<L, 4, V>(l, j, x, y) };
        j += 4;
    }
    if R > 2 && out - j >= 2 {
        unsafe { tile::<L, 2, V>(l, j, x, y) };
        j += 2;
    }
    if R > 1 && out - j >= 1 {
        unsafe { tile::<L, 1, V>(l, j, x, y) };
    }
}

/// Outputs `j..j + R` of a panel of `V` vectors of samples (`x`, `y`: the panel's start).
// Index loops over the constant tile sizes: with iterators over `acc`, LLVM keeps a copy of
// the accumulators on the stack and stores to it on every input.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
unsafe fn tile<L: Lanes, const R: usize, const V: usize>(
    l: FusedLinear<'_>,
    j: usize,
    x: *const f32,
    y: *mut f32,
) {
    let width = V * L::N;
    // SAFETY: the caller passes rows j..j + R within the layer and a panel of V vectors, so
    // every address below is inside the asserted slices; the CPU has `L`'s features.
    unsafe {
        let w = l.weight.as_ptr().add(j * l.stride + l.first);
        let bias = l.bias.as_ptr().add(j);
        let mut acc = [[L::splat(0.0); V]; R];
        for r in 0..R {
            acc[r] = [L::splat(*bias.add(r)); V];
        }
        for p in 0..l.inputs {
            let mut xs = [L::splat(0.0); V];
            for v in 0..V {
                xs[v] = L::load(x.add(p * width + v * L::N));
            }
            for r in 0..R {
                let w_rp = L::splat(*w.add(r * l.stride + p));
                for v in 0..V {
                    acc[r][v] = L::mul_add(w_rp, xs[v], acc[r][v]);
                }
            }
        }
        if let Activation::LeakyRelu(slope) = l.activation {
            let slope = L::splat(slope);
            for r in 0..R {
                for v in 0..V {
                    acc[r][v] = L::leaky_relu(acc[r][v], slope);
                }
            }
        }
        let y = y.add(j * width);
        for r in 0..R {
            for v in 0..V {
                acc[r][v].store(y.add(r * width + v * L::N));
            }
        }
        if l.activation == Activation::Tanh {
            for k in 0..R * width {
                *y.add(k) = (*y.add(k)).tanh();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The layer one value at a time, in the order the kernel promises (bias, then inputs).
    fn reference(l: FusedLinear<'_>, x: &[f32], batch: usize) -> Vec<f32> {
        let out = l.bias.len();
        let mut y = vec![0.0; batch * out];
        for i in 0..batch {
            for j in 0..out {
                let mut s = l.bias[j];
                for p in 0..l.inputs {
                    s = l.weight[j * l.stride + l.first + p].mul_add(x[i * l.inputs + p], s);
                }
                let mut one = [0.0];
                l.activation.forward(&[s], &mut one);
                y[i * out + j] = one[0];
            }
        }
        y
    }

    #[test]
    fn every_copy_gives_the_bits_of_the_ordered_sum() {
        let shapes = [
            (1, 3, 1),
            (17, 5, 13),
            (48, 64, 8),
            (500, 2, 64),
            (33, 0, 7),
            (2, 9, 2),
        ];
        let activations = [
            Activation::LeakyRelu(0.2),
            Activation::Tanh,
            Activation::Identity,
        ];
        for ((batch, inputs, out), activation) in shapes.into_iter().zip(activations.iter().cycle())
        {
            let (stride, first) = (inputs + 3, 2);
            let weight: Vec<f32> = (0..out * stride).map(|i| (i as f32 * 0.37).sin()).collect();
            let bias: Vec<f32> = (0..out).map(|i| (i as f32 * 0.91).cos()).collect();
            let x: Vec<f32> = (0..batch * inputs)
                .map(|i| (i as f32 * 0.73).cos())
                .collect();
            let layer = FusedLinear {
                weight: &weight,
                stride,
                first,
                inputs,
                bias: &bias,
                activation: *activation,
            };
            let want = reference(layer, &x, batch);
            for isa in Isa::available() {
                let mut rows = vec![f32::NAN; batch * out];
                for panel in panels(batch, isa) {
                    let mut x_panel = vec![f32::NAN; panel.len(inputs)];
                    panel.scatter(&x, inputs, &mut x_panel);
                    let mut y_panel = vec![f32::NAN; panel.len(out)];
                    fused_layer(panel, layer, &x_panel, &mut y_panel);
                    panel.gather(&y_panel, out, &mut rows);
                }
                for i in 0..batch {
                    for j in 0..out {
                        let (got, want) = (rows[i * out + j], want[i * out + j]);
                        assert_eq!(
                            got.to_bits(),
                            want.to_bits(),
                            "{isa:?} {batch}×{inputs}→{out}"
                        );
                    }
                }
            }
        }
    }
}
