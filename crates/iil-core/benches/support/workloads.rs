//! The timed workloads, shared by `benches/nn.rs` (criterion) and `examples/nn_speed.rs`
//! (JSON for `benchmarks/torch_nn.py`), so both time exactly the same thing.

use iil_core::nn::{
    Activation, Adam, CnnConfig, ConvSpec, ImageShape, Init, LayerSpec, MlpConfig, Network,
    fit_batch,
};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use std::hint::black_box;

fn random(rng: &mut Pcg64, n: usize) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
}

/// Samples in a workload's data pool. Each call takes the next sample or minibatch from it, so
/// that training does not collapse onto one batch (whose vanishing gradients would turn into
/// slow subnormal floats and time something no real run does).
const POOL: usize = 256;

/// A pool of random (input, target) samples and a cursor into it.
struct Pool {
    x: Vec<f32>,
    y: Vec<f32>,
    input: usize,
    output: usize,
    next: usize,
}

impl Pool {
    fn new(rng: &mut Pcg64, input: usize, output: usize) -> Self {
        let (x, y) = (random(rng, POOL * input), random(rng, POOL * output));
        Pool {
            x,
            y,
            input,
            output,
            next: 0,
        }
    }

    /// The next `batch` consecutive samples (wrapping around at the end of the pool).
    fn take(&mut self, batch: usize) -> (&[f32], &[f32]) {
        if self.next + batch > POOL {
            self.next = 0;
        }
        let i = self.next;
        self.next += batch;
        (
            &self.x[i * self.input..(i + batch) * self.input],
            &self.y[i * self.output..(i + batch) * self.output],
        )
    }
}

/// The D-COACH policy 4-16-16-2 (LeakyReLU 0.2, tanh output) with Adam(1e-3).
pub struct MlpWorkload {
    net: Network,
    adam: Adam,
    pool: Pool,
}

impl MlpWorkload {
    pub fn warmed_up() -> Self {
        let config = MlpConfig {
            input: 4,
            hidden: vec![16, 16],
            output: 2,
            activation: Activation::leaky_relu(),
            output_activation: Activation::Tanh,
            init: Init::Glorot,
        };
        let mut rng = Pcg64::seed_from_u64(0);
        let net = Network::mlp(&config, &mut rng);
        let pool = Pool::new(&mut rng, 4, 2);
        let mut w = MlpWorkload {
            net,
            adam: Adam::new(1e-3, 0.9, 0.999, 1e-8),
            pool,
        };
        w.feedback_step(); // warm-up: buffers and Adam moments
        w
    }

    /// The policy's action for one state.
    pub fn forward_1(&mut self) {
        let (x, _) = self.pool.take(1);
        black_box(self.net.forward(black_box(x), 1));
    }

    /// One Adam update on one (state, label) pair.
    pub fn fit_1(&mut self) -> f32 {
        let (x, y) = self.pool.take(1);
        fit_batch(&mut self.net, &mut self.adam, x, y, 1)
    }

    /// One Adam update on a minibatch of 32.
    pub fn fit_32(&mut self) -> f32 {
        let (x, y) = self.pool.take(32);
        fit_batch(&mut self.net, &mut self.adam, x, y, 32)
    }

    /// The learning of a D-COACH feedback step: 1 immediate update + 1 batch update of 32.
    pub fn feedback_step(&mut self) -> f32 {
        self.fit_1() + self.fit_32()
    }
}

/// The CNN of the thesis' "CNN 16-32-32 + 64" (its KukaReach policy; `benchmarks/torch_nn.py`
/// builds the same in PyTorch): a 64×64×3 image → conv 16 (8×8, stride 4) → conv 32 (4×4,
/// stride 2) → conv 32 (3×3, stride 1), no padding, so 15×15 → 6×6 → 4×4 pixels and 512
/// features → 64 → 6, LeakyReLU 0.2 and a tanh output. The kernel/stride pattern is the classic
/// Atari encoder's (8/4, 4/2, 3/1), the thesis does not list its own.
fn thesis_cnn() -> CnnConfig {
    let conv = |out_channels, kernel, stride| ConvSpec {
        out_channels,
        kernel,
        stride,
        padding: 0,
    };
    CnnConfig {
        height: 64,
        width: 64,
        channels: 3,
        convs: vec![conv(16, 8, 4), conv(32, 4, 2), conv(32, 3, 1)],
        coord_channels: false,
        keypoints: false,
        hidden: vec![64],
        output: 6,
        activation: Activation::leaky_relu(),
        output_activation: Activation::Tanh,
        init: Init::Glorot,
    }
}

/// [`thesis_cnn`] with Adam(1e-3).
pub struct CnnWorkload {
    net: Network,
    adam: Adam,
    pool: Pool,
}

impl CnnWorkload {
    pub fn warmed_up() -> Self {
        let mut rng = Pcg64::seed_from_u64(0);
        let net = Network::cnn(&thesis_cnn(), &mut rng);
        let pool = Pool::new(&mut rng, net.input_len(), net.output_len());
        let mut w = CnnWorkload {
            net,
            adam: Adam::new(1e-3, 0.9, 0.999, 1e-8),
            pool,
        };
        w.train_step_32();
        w.forward_1();
        w
    }

    /// The policy's action for one 64×64×3 image.
    pub fn forward_1(&mut self) {
        let (x, _) = self.pool.take(1);
        black_box(self.net.forward(black_box(x), 1));
    }

    /// One Adam update on a minibatch of 32 images.
    pub fn train_step_32(&mut self) -> f32 {
        let (x, y) = self.pool.take(32);
        fit_batch(&mut self.net, &mut self.adam, x, y, 32)
    }
}

/// One parameter-free layer of the keypoint encoders (`docs/results.md`, scenario 6, issue 18)
/// on a batch of 32: its forward pass and its backward pass to the input, for a fixed output
/// gradient (`benchmarks/torch_nn.py` times PyTorch's equivalent).
pub struct LayerWorkload {
    net: Network,
    pool: Pool,
    grad: Vec<f32>,
}

impl LayerWorkload {
    /// The spatial soft-argmax of a 16×16×32 feature map (64 keypoint coordinates).
    pub fn soft_argmax() -> Self {
        Self::warmed_up(LayerSpec::SoftArgmax {
            input: image(16, 16, 32),
        })
    }

    /// CoordConv's two coordinate channels appended to a 64×64×3 image.
    pub fn coord_channels() -> Self {
        Self::warmed_up(LayerSpec::CoordChannels {
            input: image(64, 64, 3),
        })
    }

    fn warmed_up(layer: LayerSpec) -> Self {
        let mut rng = Pcg64::seed_from_u64(0);
        let net = Network::from_architecture(&[layer], Init::Glorot, &mut rng).unwrap();
        let pool = Pool::new(&mut rng, net.input_len(), net.output_len());
        let grad = random(&mut rng, 32 * net.output_len());
        let mut w = LayerWorkload { net, pool, grad };
        w.forward_backward_32();
        w
    }

    /// Forward and backward (the input gradient) on the next 32 samples.
    pub fn forward_backward_32(&mut self) {
        let (x, _) = self.pool.take(32);
        black_box(self.net.forward(black_box(x), 32));
        black_box(self.net.backward(&self.grad));
    }
}

fn image(height: usize, width: usize, channels: usize) -> ImageShape {
    ImageShape {
        height,
        width,
        channels,
    }
}
