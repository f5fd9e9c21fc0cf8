//! Adam (Kingma & Ba 2015, Algorithm 1).

use super::Optimizer;
use crate::nn::error::NnError;
use crate::nn::io::{read_f32_tensor, read_metadata_entry, write_f32_tensors};
use crate::nn::network::Network;
use crate::nn::simd::multiversion;
use safetensors::tensor::SafeTensors;
use std::collections::HashMap;

/// Adam with explicit constants. With `t` the step count, for every parameter `θ` with
/// gradient `g`:
/// `m ← β1·m + (1−β1)·g`, `v ← β2·v + (1−β2)·g²`,
/// `θ ← θ − lr · (m / (1−β1ᵗ)) / (√(v / (1−β2ᵗ)) + ε)` — the paper's Algorithm 1 and
/// PyTorch's `torch.optim.Adam` (TensorFlow's variant puts ε inside the bias correction).
///
/// With a `weight_decay` λ > 0 it is AdamW (Loshchilov & Hutter 2019, PyTorch's
/// `torch.optim.AdamW`): before that update every parameter shrinks, `θ ← θ · (1 − lr·λ)`,
/// decoupled from the gradient's moments (an L2 term in the loss would be rescaled by them).
/// λ = 0, the default, skips the step: the updates are Adam's, bit for bit.
///
/// Subnormal floats are avoided (they cost ~100× on x86): a gradient below 1e-16 in magnitude
/// counts as 0, and a moment below 1e-30 becomes 0. Neither can move a parameter by more than
/// `lr · 1e-16 / ε`, so the updates stay those of the formula; without it, a saturated or
/// converged network whose gradients vanish slows Adam down 60× (measured) as its moments
/// decay through the subnormal range. (TensorFlow, which the thesis code used, flushes
/// subnormals to zero in all CPU kernels.)
///
/// The moments are flat, in the order of [`Network::params`]; they are created at the first
/// step and then reused. Checkpoints: [`to_safetensors`](Adam::to_safetensors) stores
/// tensors `m` and `v` (`[param_count]`) and the constants and `t` as metadata.
#[derive(Clone, Debug, PartialEq)]
pub struct Adam {
    /// Learning rate.
    pub lr: f32,
    /// Decay of the first moment.
    pub beta1: f32,
    /// Decay of the second moment.
    pub beta2: f32,
    /// Added to the denominator.
    pub eps: f32,
    /// Decoupled weight decay λ (0: plain Adam).
    pub weight_decay: f32,
    t: u64,
    m: Vec<f32>,
    v: Vec<f32>,
}

impl Adam {
    /// Adam with every constant given (the usual ones: `Adam::new(1e-3, 0.9, 0.999, 1e-8)`).
    pub fn new(lr: f32, beta1: f32, beta2: f32, eps: f32) -> Self {
        Adam {
            lr,
            beta1,
            beta2,
            eps,
            weight_decay: 0.0,
            t: 0,
            m: Vec::new(),
            v: Vec::new(),
        }
    }

    /// The same optimiser with decoupled weight decay `weight_decay` (AdamW).
    pub fn with_weight_decay(mut self, weight_decay: f32) -> Self {
        self.weight_decay = weight_decay;
        self
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.t
    }

    /// Checks that this state belongs to a network of `net`'s size (after loading a checkpoint).
    pub fn check_matches(&self, net: &Network) -> Result<(), NnError> {
        if self.t > 0 && self.m.len() != net.param_count() {
            return Err(NnError::ShapeMismatch {
                name: "adam moments".into(),
                expected: vec![net.param_count()],
                found: vec![self.m.len()],
            });
        }
        Ok(())
    }

    /// The state (constants, `t`, moments) as safetensors.
    pub fn to_safetensors(&self) -> Vec<u8> {
        let mut metadata = HashMap::from([
            ("optimizer".to_string(), "adam".to_string()),
            ("lr".to_string(), self.lr.to_string()),
            ("beta1".to_string(), self.beta1.to_string()),
            ("beta2".to_string(), self.beta2.to_string()),
            ("eps".to_string(), self.eps.to_string()),
            ("t".to_string(), self.t.to_string()),
        ]);
        // Only when set, so that a plain Adam's state is the bytes it always was.
        if self.weight_decay != 0.0 {
            metadata.insert("weight_decay".into(), self.weight_decay.to_string());
        }
        let n = self.m.len();
        let tensors = [
            ("m".to_string(), vec![n], &self.m[..]),
            ("v".to_string(), vec![n], &self.v[..]),
        ];
        write_f32_tensors(tensors, metadata)
    }

    /// Restores a state written by [`to_safetensors`](Adam::to_safetensors).
    pub fn from_safetensors(bytes: &[u8]) -> Result<Adam, NnError> {
        let file = SafeTensors::deserialize(bytes)?;
        let (_, header) = SafeTensors::read_metadata(bytes)?;
        let entry = |key: &str| -> Result<&str, NnError> {
            read_metadata_entry(header.metadata(), key).ok_or_else(|| NnError::Metadata {
                key: key.into(),
                reason: "missing".into(),
            })
        };
        if entry("optimizer")? != "adam" {
            return Err(NnError::Metadata {
                key: "optimizer".into(),
                reason: format!("is `{}`, expected `adam`", entry("optimizer")?),
            });
        }
        let number = |key: &str| -> Result<f32, NnError> {
            let text = entry(key)?;
            text.parse().map_err(|_| NnError::Metadata {
                key: key.into(),
                reason: format!("`{text}` is not a number"),
            })
        };
        let t_text = entry("t")?;
        let t = t_text.parse().map_err(|_| NnError::Metadata {
            key: "t".into(),
            reason: format!("`{t_text}` is not a step count"),
        })?;
        let n = file
            .tensor("m")
            .map_err(|_| NnError::MissingTensor("m".into()))?
            .shape()
            .to_vec();
        let weight_decay = match read_metadata_entry(header.metadata(), "weight_decay") {
            Some(_) => number("weight_decay")?,
            None => 0.0,
        };
        Ok(Adam {
            lr: number("lr")?,
            beta1: number("beta1")?,
            beta2: number("beta2")?,
            eps: number("eps")?,
            weight_decay,
            t,
            m: read_f32_tensor(&file, "m", &n)?,
            v: read_f32_tensor(&file, "v", &n)?,
        })
    }
}

impl Optimizer for Adam {
    /// # Panics
    /// If the moments belong to a network of another size (see [`Adam::check_matches`]).
    fn step(&mut self, net: &mut Network) {
        if self.m.is_empty() {
            self.m = vec![0.0; net.param_count()];
            self.v = vec![0.0; net.param_count()];
        }
        if let Err(e) = self.check_matches(net) {
            panic!("Adam::step: {e}");
        }
        self.t += 1;
        let correction1 = 1.0 - (self.beta1 as f64).powf(self.t as f64);
        let correction2 = 1.0 - (self.beta2 as f64).powf(self.t as f64);
        let constants = Step {
            lr: self.lr,
            beta1: self.beta1,
            beta2: self.beta2,
            eps: self.eps,
            inv_correction1: (1.0 / correction1) as f32,
            inv_correction2: (1.0 / correction2) as f32,
        };
        let shrink = 1.0 - self.lr * self.weight_decay;
        let (mut m, mut v) = (&mut self.m[..], &mut self.v[..]);
        net.visit_params_mut(|value, grad| {
            let (m_here, m_rest) = std::mem::take(&mut m).split_at_mut(value.len());
            let (v_here, v_rest) = std::mem::take(&mut v).split_at_mut(value.len());
            (m, v) = (m_rest, v_rest);
            if shrink != 1.0 {
                value.iter_mut().for_each(|p| *p *= shrink);
            }
            update(value, grad, m_here, v_here, &constants);
        });
    }
}

/// The constants of one step, with the bias corrections `1 / (1 − βᵗ)`.
struct Step {
    lr: f32,
    beta1: f32,
    beta2: f32,
    eps: f32,
    inv_correction1: f32,
    inv_correction2: f32,
}

multiversion! {
    /// Updates one parameter tensor and its moments.
    fn update(value: &mut [f32], grad: &[f32], m: &mut [f32], v: &mut [f32], k: &Step) {
        for (((p, &g), mi), vi) in value.iter_mut().zip(grad).zip(m).zip(v) {
            let g = flush(g, TINY_GRADIENT);
            *mi = flush(k.beta1 * *mi + (1.0 - k.beta1) * g, TINY_MOMENT);
            *vi = flush(k.beta2 * *vi + (1.0 - k.beta2) * g * g, TINY_MOMENT);
            *p -= k.lr * (*mi * k.inv_correction1) / ((*vi * k.inv_correction2).sqrt() + k.eps);
        }
    }
}

/// Gradients below this magnitude count as 0 (so that `(1 − β2)·g²` stays a normal float).
const TINY_GRADIENT: f32 = 1e-16;
/// Moments below this magnitude become 0 (so that `β·m` stays a normal float).
const TINY_MOMENT: f32 = 1e-30;

/// `x`, or 0 when `|x| < limit`.
#[inline(always)]
fn flush(x: f32, limit: f32) -> f32 {
    if x.abs() < limit { 0.0 } else { x }
}
