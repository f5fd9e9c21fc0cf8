//! The configuration pieces every algorithm shares: networks, the optimiser, and the policy
//! learner (buffer, batch, interval, updates per event, exploration). Every constant explicit.

use serde::{Deserialize, Serialize};

use rand_pcg::Pcg64;

use crate::nn::{Activation, Adam, CnnConfig, ConvSpec, ImageShape, Init, MlpConfig, Network};
use crate::{ActionSpace, CoreError, Exploration};

/// A network: an optional convolutional encoder for image inputs, then an MLP with these
/// hidden layers, LeakyReLU slope and initialisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkConfig {
    /// For image observations (HWC, flattened): the convolutions before the MLP.
    #[serde(default)]
    pub image: Option<ImageEncoder>,
    /// Hidden layer widths (thesis: 16-16 for CartPole, 32-32 elsewhere; FDM 64-64).
    pub hidden: Vec<usize>,
    /// Negative slope of the LeakyReLU between layers (0.2, as the TIPS code).
    pub leaky_relu_slope: f32,
    /// Weight initialisation.
    pub init: Init,
}

impl NetworkConfig {
    /// Hidden widths `hidden`, LeakyReLU 0.2, Glorot init.
    pub fn new(hidden: &[usize]) -> Self {
        NetworkConfig {
            image: None,
            hidden: hidden.to_vec(),
            leaky_relu_slope: 0.2,
            init: Init::Glorot,
        }
    }

    /// The network `input → output` this config describes, `output_activation` last; an
    /// image encoder must take exactly `input` values. Errors name `name`.
    pub fn build(
        &self,
        name: &str,
        input: usize,
        output: usize,
        output_activation: Activation,
        rng: &mut Pcg64,
    ) -> Result<Network, CoreError> {
        let activation = Activation::LeakyRelu(self.leaky_relu_slope);
        let (hidden, init) = (self.hidden.clone(), self.init);
        let built = match &self.image {
            None => Network::try_mlp(
                &MlpConfig {
                    input,
                    hidden,
                    output,
                    activation,
                    output_activation,
                    init,
                },
                rng,
            ),
            Some(image) => {
                let len = image.height * image.width * image.channels;
                if len != input {
                    return Err(CoreError::config(
                        format!("{name}.image"),
                        format!(
                            "a {}×{}×{} image has {len} values, the input {input}",
                            image.height, image.width, image.channels
                        ),
                    ));
                }
                let cnn = CnnConfig {
                    height: image.height,
                    width: image.width,
                    channels: image.channels,
                    convs: image.convs.clone(),
                    coord_channels: image.coord_channels,
                    keypoints: image.keypoints,
                    hidden,
                    output,
                    activation,
                    output_activation,
                    init,
                };
                Network::try_cnn(&cnn, rng)
            }
        };
        built.map_err(|e| CoreError::Network {
            name: name.into(),
            message: e.to_string(),
        })
    }

    /// Checks the widths and the slope; errors name `field`.
    pub fn validate(&self, field: &str) -> Result<(), CoreError> {
        if let Some(i) = self.hidden.iter().position(|&w| w == 0) {
            return Err(CoreError::config(
                format!("{field}.hidden[{i}]"),
                "a layer must have ≥ 1 unit",
            ));
        }
        if !self.leaky_relu_slope.is_finite() {
            return Err(CoreError::config(
                format!("{field}.leaky_relu_slope"),
                "must be finite",
            ));
        }
        if let Init::NearZero { std } = self.init
            && !(std > 0.0 && std.is_finite())
        {
            return Err(CoreError::config(
                format!("{field}.init.std"),
                format!("must be > 0, got {std}"),
            ));
        }
        Ok(())
    }
}

/// The convolutional encoder of an image network (thesis 3.1.2: CNN layers as encoders).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageEncoder {
    /// Image rows.
    pub height: usize,
    /// Image columns.
    pub width: usize,
    /// Channels (3 for RGB).
    pub channels: usize,
    /// The convolutions, in order, each followed by the LeakyReLU.
    pub convs: Vec<ConvSpec>,
    /// CoordConv: each pixel's x and y in [−1, 1] as two more input channels, so that the
    /// filters see where they are (not in the thesis; false, the default, = the plain image).
    #[serde(default, skip_serializing_if = "is_false")]
    pub coord_channels: bool,
    /// The spatial soft-argmax instead of flatten: each channel of the last convolution's map
    /// becomes its expected (x, y), the head's `2 · channels` inputs (not in the thesis;
    /// false, the default, = flatten).
    #[serde(default, skip_serializing_if = "is_false")]
    pub keypoints: bool,
}

impl ImageEncoder {
    /// A `height × width × channels` image through `convs`, flattened (no coordinate
    /// channels, no keypoints).
    pub fn new(height: usize, width: usize, channels: usize, convs: Vec<ConvSpec>) -> Self {
        ImageEncoder {
            height,
            width,
            channels,
            convs,
            coord_channels: false,
            keypoints: false,
        }
    }

    /// The input image's shape.
    pub fn shape(&self) -> ImageShape {
        ImageShape {
            height: self.height,
            width: self.width,
            channels: self.channels,
        }
    }
}

/// Adam's constants (Kingma & Ba defaults, as the thesis code).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdamConfig {
    /// Learning rate.
    pub lr: f32,
    /// Decay of the first moment.
    pub beta1: f32,
    /// Decay of the second moment.
    pub beta2: f32,
    /// Added to the denominator.
    pub eps: f32,
    /// Decoupled weight decay λ (AdamW, [`Adam`]'s `weight_decay`): every parameter shrinks by
    /// `lr·λ` of itself per step. 0, the default, = Adam (not in the thesis code).
    #[serde(default, skip_serializing_if = "is_zero_f32")]
    pub weight_decay: f32,
}

impl Default for AdamConfig {
    /// lr 1e-3, β1 0.9, β2 0.999, ε 1e-8.
    fn default() -> Self {
        AdamConfig {
            lr: 1e-3,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            weight_decay: 0.0,
        }
    }
}

impl AdamConfig {
    /// A fresh optimiser with these constants.
    pub fn build(&self) -> Adam {
        Adam::new(self.lr, self.beta1, self.beta2, self.eps).with_weight_decay(self.weight_decay)
    }

    /// Checks lr > 0, 0 ≤ β < 1, ε > 0, 0 ≤ λ with lr·λ < 1; errors name `field`.
    pub fn validate(&self, field: &str) -> Result<(), CoreError> {
        let check = |name: &str, ok: bool, v: f32, want: &str| {
            if ok {
                Ok(())
            } else {
                Err(CoreError::config(
                    format!("{field}.{name}"),
                    format!("must be {want}, got {v}"),
                ))
            }
        };
        check("lr", self.lr > 0.0 && self.lr.is_finite(), self.lr, "> 0")?;
        check(
            "beta1",
            (0.0..1.0).contains(&self.beta1),
            self.beta1,
            "in [0, 1)",
        )?;
        check(
            "beta2",
            (0.0..1.0).contains(&self.beta2),
            self.beta2,
            "in [0, 1)",
        )?;
        check(
            "eps",
            self.eps > 0.0 && self.eps.is_finite(),
            self.eps,
            "> 0",
        )?;
        // lr·λ ≥ 1 would flip or zero every parameter at each step.
        let decay = self.weight_decay;
        check(
            "weight_decay",
            decay >= 0.0 && self.lr * decay < 1.0,
            decay,
            "≥ 0 and below 1 / lr",
        )
    }
}

/// How the policy learns from its demo buffer: Table 3.1's N, K, b and the number of updates
/// per event (thesis 3.3.4: 1 each, 5 for LunarLanderContinuous).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerConfig {
    /// The policy network.
    pub policy: NetworkConfig,
    /// The policy's optimiser.
    pub optimizer: AdamConfig,
    /// Minibatch size N.
    pub batch_size: usize,
    /// Demo buffer capacity K (oldest out first).
    pub buffer_capacity: usize,
    /// Batch update interval b, in steps.
    pub update_interval: usize,
    /// Updates on the new pair after each feedback (Table 3.1 line 10).
    pub immediate_updates: usize,
    /// Minibatch updates after each feedback (line 11).
    pub batch_updates: usize,
    /// If set, the minibatch updates after each feedback halve every this many pairs in D:
    /// `max(1, round(batch_updates · 0.5^(|D| / half_life)))` — many while D is small, the
    /// thesis' one once it is large (not in Table 3.1; `None` = always `batch_updates`).
    #[serde(default)]
    pub batch_updates_half_life: Option<usize>,
    /// Minibatch updates every b steps (line 14).
    pub interval_updates: usize,
    /// Training-time action sampling (thesis 5.4.4).
    pub exploration: Exploration,
    /// Random-shift augmentation of image observations (DrQ, [`crate::augment`]): every image
    /// of a minibatch drawn from D is shifted by up to this many pixels per axis, edges
    /// replicated, afresh per update. Needs `policy.image`; 0 (the default) = off, the
    /// minibatches as stored (not in the thesis).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub augment_shift: usize,
    /// Minibatches from D balanced over the pairs' groups ([`crate::DemoBuffer`]'s
    /// `sample_balanced_into`: each group in D an equal share of every minibatch) instead of
    /// uniform over the pairs. The loop labels each pair with its episode's target position
    /// where the env has one (KukaReach), so that a position taught less is not fitted less
    /// (the thesis' remark, 5.6). False, the default, = uniform (not in the thesis).
    #[serde(default, skip_serializing_if = "is_false")]
    pub balance_groups: bool,
    /// Polyak averaging: evaluation and test episodes act with an exponential moving average
    /// of the policy's weights, `w̄ ← d · w̄ + (1 − d) · w` after every update, d this decay in
    /// [0, 1) (≈ the last 1 / (1 − d) updates), so that the last few updates do not decide the
    /// policy that is tested. Taught episodes act with the policy itself (the teacher corrects
    /// what is learned). None, the default, = the policy itself everywhere (not in the thesis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub average_decay: Option<f32>,
}

fn is_zero(v: &usize) -> bool {
    *v == 0
}

fn is_zero_f32(v: &f32) -> bool {
    *v == 0.0
}

fn is_false(v: &bool) -> bool {
    !*v
}

impl LearnerConfig {
    /// Policy `hidden`, batch N, K 4000, b 10, one update of each kind, no sampling, Adam 1e-3.
    pub fn new(hidden: &[usize], batch_size: usize) -> Self {
        LearnerConfig {
            policy: NetworkConfig::new(hidden),
            optimizer: AdamConfig::default(),
            batch_size,
            buffer_capacity: 4000,
            update_interval: 10,
            immediate_updates: 1,
            batch_updates: 1,
            batch_updates_half_life: None,
            interval_updates: 1,
            exploration: Exploration::Mean,
            augment_shift: 0,
            balance_groups: false,
            average_decay: None,
        }
    }

    /// Every update count set to `n` (thesis 3.3.4 uses 5 for LunarLanderContinuous).
    pub fn with_updates(mut self, n: usize) -> Self {
        self.immediate_updates = n;
        self.batch_updates = n;
        self.interval_updates = n;
        self
    }

    /// Checks N ≥ 1, K ≥ N, b ≥ 1, the networks and exploration; errors name `field`.
    pub fn validate(&self, field: &str, space: &ActionSpace) -> Result<(), CoreError> {
        self.policy.validate(&format!("{field}.policy"))?;
        self.optimizer.validate(&format!("{field}.optimizer"))?;
        validate_batch(field, self.batch_size, self.buffer_capacity, "K = ")?;
        if self.batch_updates_half_life == Some(0) {
            return Err(CoreError::config(
                format!("{field}.batch_updates_half_life"),
                "must be ≥ 1 pair",
            ));
        }
        if self.update_interval == 0 {
            return Err(CoreError::config(
                format!("{field}.update_interval"),
                "b must be ≥ 1",
            ));
        }
        self.validate_augment_shift(field)?;
        if let Some(d) = self.average_decay
            && !(0.0..1.0).contains(&d)
        {
            return Err(CoreError::config(
                format!("{field}.average_decay"),
                format!("must be in [0, 1), got {d}"),
            ));
        }
        self.exploration
            .validate(&format!("{field}.exploration"), space)
    }

    /// A shift needs an image policy and must leave part of the image in view.
    fn validate_augment_shift(&self, field: &str) -> Result<(), CoreError> {
        let k = self.augment_shift;
        if k == 0 {
            return Ok(());
        }
        let Some(image) = &self.policy.image else {
            return Err(CoreError::config(
                format!("{field}.augment_shift"),
                format!("shifting by {k} pixels needs an image policy (policy.image)"),
            ));
        };
        if k >= image.height.min(image.width) {
            return Err(CoreError::config(
                format!("{field}.augment_shift"),
                format!(
                    "{k} pixels must be below the image's {}×{}",
                    image.height, image.width
                ),
            ));
        }
        Ok(())
    }
}

/// Checks `{field}.batch_size` ≥ 1 and `{field}.buffer_capacity` ≥ it; the capacity's error
/// names it `capacity_name` (e.g. "K = ") before its value.
pub(crate) fn validate_batch(
    field: &str,
    batch_size: usize,
    buffer_capacity: usize,
    capacity_name: &str,
) -> Result<(), CoreError> {
    if batch_size == 0 {
        return Err(CoreError::config(
            format!("{field}.batch_size"),
            "must be ≥ 1",
        ));
    }
    if buffer_capacity < batch_size {
        return Err(CoreError::config(
            format!("{field}.buffer_capacity"),
            format!("{capacity_name}{buffer_capacity} is smaller than the batch size {batch_size}"),
        ));
    }
    Ok(())
}

/// Checks that the error constant `e` is finite and > 0; the error names `field`.
pub fn validate_error_constant(field: &str, e: f32) -> Result<(), CoreError> {
    if e > 0.0 && e.is_finite() {
        Ok(())
    } else {
        Err(CoreError::config(field, format!("e must be > 0, got {e}")))
    }
}
