//! MLP and CNN builders.

use super::activation::Activation;
use super::conv::ImageShape;
use super::error::{NnError, invalid};
use super::init::Init;
use super::layer::LayerSpec;
use super::network::Network;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

/// A multilayer perceptron: `input → hidden[0] → … → output`, `activation` after every hidden
/// layer and `output_activation` after the last one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MlpConfig {
    /// Input features.
    pub input: usize,
    /// Hidden layer widths (may be empty: a linear model).
    pub hidden: Vec<usize>,
    /// Output features.
    pub output: usize,
    /// Nonlinearity after each hidden layer.
    pub activation: Activation,
    /// Nonlinearity after the output layer.
    pub output_activation: Activation,
    /// Weight initialisation.
    pub init: Init,
}

/// One convolution of a CNN encoder (square kernel), followed by the config's activation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ConvSpec {
    /// Filters.
    pub out_channels: usize,
    /// Kernel size.
    pub kernel: usize,
    /// Step between kernel positions.
    pub stride: usize,
    /// Zero padding on every side.
    pub padding: usize,
}

/// A CNN: convolutions on a `height × width × channels` (HWC) image (optionally with
/// coordinate channels appended), flatten (or the spatial soft-argmax), then an MLP head with
/// `hidden` widths and `output` values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CnnConfig {
    /// Image rows.
    pub height: usize,
    /// Image columns.
    pub width: usize,
    /// Image channels.
    pub channels: usize,
    /// The encoder's convolutions, in order.
    pub convs: Vec<ConvSpec>,
    /// CoordConv: append each pixel's x and y in [−1, 1] to the input image as two channels.
    #[serde(default)]
    pub coord_channels: bool,
    /// The spatial soft-argmax instead of flatten: the last convolution's map becomes one
    /// keypoint (x, y) per channel, the head's `2 · channels` inputs.
    #[serde(default)]
    pub keypoints: bool,
    /// Hidden widths of the head.
    pub hidden: Vec<usize>,
    /// Output values.
    pub output: usize,
    /// Nonlinearity after each convolution and hidden layer.
    pub activation: Activation,
    /// Nonlinearity after the output layer.
    pub output_activation: Activation,
    /// Weight initialisation.
    pub init: Init,
}

impl Network {
    /// Builds an MLP.
    ///
    /// # Panics
    /// If the config is invalid (a zero size); [`try_mlp`](Network::try_mlp) returns the error.
    pub fn mlp(config: &MlpConfig, rng: &mut Pcg64) -> Network {
        Network::try_mlp(config, rng).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Builds an MLP, or says which config field is invalid.
    pub fn try_mlp(config: &MlpConfig, rng: &mut Pcg64) -> Result<Network, NnError> {
        check_positive("input", config.input)?;
        let mut layers = Vec::new();
        let acts = (config.activation, config.output_activation);
        push_dense_stack(
            &mut layers,
            config.input,
            &config.hidden,
            config.output,
            acts,
        )?;
        Network::from_architecture(&layers, config.init, rng)
    }

    /// Builds a CNN.
    ///
    /// # Panics
    /// If the config is invalid; [`try_cnn`](Network::try_cnn) returns the error.
    pub fn cnn(config: &CnnConfig, rng: &mut Pcg64) -> Network {
        Network::try_cnn(config, rng).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Builds a CNN, or says which config field is invalid.
    pub fn try_cnn(config: &CnnConfig, rng: &mut Pcg64) -> Result<Network, NnError> {
        check_positive("height", config.height)?;
        check_positive("width", config.width)?;
        check_positive("channels", config.channels)?;
        let mut shape = ImageShape {
            height: config.height,
            width: config.width,
            channels: config.channels,
        };
        let mut layers = Vec::new();
        if config.coord_channels {
            let coords = LayerSpec::CoordChannels { input: shape };
            shape = coords
                .image_output()
                .expect("coordinate channels are an image");
            layers.push(coords);
        }
        for (i, c) in config.convs.iter().enumerate() {
            let conv = LayerSpec::Conv2d {
                input: shape,
                out_channels: c.out_channels,
                kernel: c.kernel,
                stride: c.stride,
                padding: c.padding,
            };
            conv.validate(&format!("convs[{i}]"))?;
            let out = conv
                .image_output()
                .expect("a conv spec has an image output");
            layers.push(conv);
            push_activation(&mut layers, config.activation, out.len());
            shape = out;
        }
        let encoded = if config.keypoints {
            LayerSpec::SoftArgmax { input: shape }
        } else {
            LayerSpec::Flatten { input: shape }
        };
        let features = encoded.output_len();
        layers.push(encoded);
        let acts = (config.activation, config.output_activation);
        push_dense_stack(&mut layers, features, &config.hidden, config.output, acts)?;
        Network::from_architecture(&layers, config.init, rng)
    }
}

/// Appends `Linear + activation` for every hidden width and the output layer;
/// `(hidden_activation, output_activation)`.
fn push_dense_stack(
    layers: &mut Vec<LayerSpec>,
    input: usize,
    hidden: &[usize],
    output: usize,
    (hidden_activation, output_activation): (Activation, Activation),
) -> Result<(), NnError> {
    let mut prev = input;
    for (i, &h) in hidden.iter().enumerate() {
        check_positive(&format!("hidden[{i}]"), h)?;
        layers.push(LayerSpec::Linear {
            input: prev,
            output: h,
        });
        push_activation(layers, hidden_activation, h);
        prev = h;
    }
    check_positive("output", output)?;
    layers.push(LayerSpec::Linear {
        input: prev,
        output,
    });
    push_activation(layers, output_activation, output);
    Ok(())
}

/// Appends an activation layer unless it is the identity.
fn push_activation(layers: &mut Vec<LayerSpec>, activation: Activation, len: usize) {
    if activation != Activation::Identity {
        layers.push(LayerSpec::Activation { activation, len });
    }
}

fn check_positive(field: &str, value: usize) -> Result<(), NnError> {
    if value == 0 {
        Err(invalid(field, value, "must be at least 1"))
    } else {
        Ok(())
    }
}
