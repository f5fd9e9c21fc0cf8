//! Feed-forward networks on f32 slices: layers, MLP and CNN builders, MSE, Adam and SGD,
//! initialisation, and safetensors files.
//!
//! Data layout: a batch is a row-major `batch × len` slice; images are channels-last
//! (`height × width × channels`, HWC). Matrix products work on the slices in place: a
//! convolution's as implicit GEMMs that read the im2col matrix from the image (SIMD kernels
//! picked at run time, `conv_kernels`), large dense ones through nalgebra's GEMM, small ones
//! (the policy MLPs) in register-blocked loops. Forward, backward and the optimiser steps reuse their buffers: after
//! the first step with the largest batch they do not allocate, except that nalgebra's GEMM
//! (matrixmultiply) takes and frees one packing buffer per large product. See [`io`] for the
//! file layout and `benches/nn.rs` for the speed.
//!
//! ```
//! use iil_core::nn::{Activation, Adam, Init, MlpConfig, Network, fit_batch};
//! use rand::SeedableRng;
//!
//! let config = MlpConfig {
//!     input: 2,
//!     hidden: vec![16],
//!     output: 1,
//!     activation: Activation::leaky_relu(),
//!     output_activation: Activation::Identity,
//!     init: Init::Glorot,
//! };
//! let mut net = Network::mlp(&config, &mut rand_pcg::Pcg64::seed_from_u64(0));
//! let mut adam = Adam::new(1e-2, 0.9, 0.999, 1e-8);
//! let (x, y) = ([0.0, 1.0, 1.0, 0.0], [1.0, -1.0]);
//! let first = fit_batch(&mut net, &mut adam, &x, &y, 2);
//! for _ in 0..200 {
//!     fit_batch(&mut net, &mut adam, &x, &y, 2);
//! }
//! assert!(fit_batch(&mut net, &mut adam, &x, &y, 2) < first / 100.0);
//! ```

mod activation;
mod builders;
mod conv;
mod conv_kernels;
mod coord_channels;
mod error;
mod flatten;
mod gemm;
mod inference;
mod init;
pub mod io;
mod lanes;
mod layer;
mod linear;
mod loss;
mod network;
mod optim;
mod panel_gemm;
mod row_gemm;
mod simd;
mod small_gemm;
mod soft_argmax;

pub use activation::{Activation, DEFAULT_LEAKY_SLOPE};
pub use builders::{CnnConfig, ConvSpec, MlpConfig};
pub use conv::ImageShape;
pub use error::NnError;
pub use inference::InferenceBuffers;
pub use init::{DEFAULT_NEAR_ZERO_STD, Init};
pub use layer::LayerSpec;
pub use loss::mse;
pub use network::Network;
pub use optim::{Adam, Optimizer, Sgd, fit_batch};
