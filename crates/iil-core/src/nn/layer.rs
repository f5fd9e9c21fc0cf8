//! The layers a [`Network`](super::Network) is made of, and their serialisable description.

use super::activation::Activation;
use super::conv::{Conv2d, ConvGeometry, ImageShape};
use super::coord_channels;
use super::error::{NnError, invalid};
use super::flatten;
use super::init::Init;
use super::linear::Linear;
use super::soft_argmax::SoftArgmax;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

/// One layer's architecture, as stored (JSON) in the safetensors metadata.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum LayerSpec {
    /// Fully connected, `weight [output, input]`, `bias [output]`.
    Linear {
        /// Input features.
        input: usize,
        /// Output features.
        output: usize,
    },
    /// Element-wise nonlinearity over `len` values per sample.
    Activation {
        /// The function.
        activation: Activation,
        /// Values per sample.
        len: usize,
    },
    /// Convolution on an HWC image, `weight [out_channels, kernel, kernel, in_channels]`,
    /// `bias [out_channels]`.
    Conv2d {
        /// Input image shape.
        input: ImageShape,
        /// Output channels (filters).
        out_channels: usize,
        /// Square kernel size.
        kernel: usize,
        /// Step between kernel positions.
        stride: usize,
        /// Zero padding on every side.
        padding: usize,
    },
    /// HWC image to vector.
    Flatten {
        /// Input image shape.
        input: ImageShape,
    },
    /// CoordConv's channels: every pixel of an HWC image gets its x and y in [−1, 1] as two
    /// more channels (`channels + 2` out).
    CoordChannels {
        /// Input image shape.
        input: ImageShape,
    },
    /// Spatial soft-argmax: each channel of an HWC map becomes its expected (x, y) under the
    /// softmax over the pixels, `[x0, y0, x1, y1, …]` (`2 · channels` out).
    SoftArgmax {
        /// Input image shape.
        input: ImageShape,
    },
}

impl LayerSpec {
    /// Values per sample going in.
    pub fn input_len(&self) -> usize {
        match self {
            LayerSpec::Linear { input, .. } => *input,
            LayerSpec::Activation { len, .. } => *len,
            LayerSpec::Conv2d { input, .. }
            | LayerSpec::Flatten { input }
            | LayerSpec::CoordChannels { input }
            | LayerSpec::SoftArgmax { input } => input.len(),
        }
    }

    /// Values per sample coming out.
    pub fn output_len(&self) -> usize {
        match self {
            LayerSpec::Linear { output, .. } => *output,
            LayerSpec::Activation { len, .. } => *len,
            LayerSpec::Conv2d { .. } => self.image_output().map_or(0, |shape| shape.len()),
            LayerSpec::Flatten { input } => input.len(),
            LayerSpec::CoordChannels { input } => coord_channels::output_shape(*input).len(),
            LayerSpec::SoftArgmax { input } => SoftArgmax::output_len(*input),
        }
    }

    /// The output image shape of a convolution or the coordinate channels (`None` for other
    /// layers).
    pub(crate) fn image_output(&self) -> Option<ImageShape> {
        match self {
            LayerSpec::CoordChannels { input } => Some(coord_channels::output_shape(*input)),
            _ => self.geometry().map(|g| g.output()),
        }
    }

    fn geometry(&self) -> Option<ConvGeometry> {
        match *self {
            LayerSpec::Conv2d {
                input,
                out_channels,
                kernel,
                stride,
                padding,
            } => Some(ConvGeometry {
                input,
                out_channels,
                kernel,
                stride,
                padding,
            }),
            _ => None,
        }
    }

    /// Checks sizes; `field` names the layer in error messages (e.g. `convs[1]`).
    pub(crate) fn validate(&self, field: &str) -> Result<(), NnError> {
        let positive = |name: &str, v: usize| {
            if v == 0 {
                Err(invalid(format!("{field}.{name}"), v, "must be at least 1"))
            } else {
                Ok(())
            }
        };
        match self {
            LayerSpec::Linear { input, output } => {
                positive("input", *input)?;
                positive("output", *output)
            }
            LayerSpec::Activation { activation, len } => {
                if let Activation::LeakyRelu(slope) = activation
                    && !slope.is_finite()
                {
                    return Err(invalid(format!("{field}.slope"), slope, "must be finite"));
                }
                positive("len", *len)
            }
            LayerSpec::Flatten { input }
            | LayerSpec::CoordChannels { input }
            | LayerSpec::SoftArgmax { input } => {
                positive("height", input.height)?;
                positive("width", input.width)?;
                positive("channels", input.channels)
            }
            LayerSpec::Conv2d {
                input,
                out_channels,
                kernel,
                stride,
                padding,
            } => {
                positive("height", input.height)?;
                positive("width", input.width)?;
                positive("channels", input.channels)?;
                positive("out_channels", *out_channels)?;
                positive("kernel", *kernel)?;
                positive("stride", *stride)?;
                let smallest = input.height.min(input.width) + 2 * padding;
                if *kernel > smallest {
                    return Err(invalid(
                        format!("{field}.kernel"),
                        kernel,
                        &format!(
                            "larger than the padded {}×{} input",
                            input.height + 2 * padding,
                            input.width + 2 * padding
                        ),
                    ));
                }
                Ok(())
            }
        }
    }
}

/// A layer with its parameters, gradients and scratch buffers.
#[derive(Clone, Debug)]
pub(crate) enum Layer {
    Linear(Linear),
    Activation { activation: Activation, len: usize },
    // Boxed: its scratch buffers would make every layer as large as a convolution.
    Conv2d(Box<Conv2d>),
    Flatten { input: ImageShape },
    CoordChannels { input: ImageShape },
    SoftArgmax(SoftArgmax),
}

/// A parameter tensor and its gradient, visited by the optimisers.
pub(crate) struct ParamMut<'a> {
    pub value: &'a mut [f32],
    pub grad: &'a [f32],
}

impl Layer {
    /// Builds a (validated) layer, drawing weights with `init`.
    pub fn new(spec: &LayerSpec, init: Init, rng: &mut Pcg64) -> Layer {
        match *spec {
            LayerSpec::Linear { input, output } => {
                Layer::Linear(Linear::new(input, output, init, rng))
            }
            LayerSpec::Activation { activation, len } => Layer::Activation { activation, len },
            LayerSpec::Conv2d { .. } => Layer::Conv2d(Box::new(Conv2d::new(
                spec.geometry().expect("conv spec"),
                init,
                rng,
            ))),
            LayerSpec::Flatten { input } => Layer::Flatten { input },
            LayerSpec::CoordChannels { input } => Layer::CoordChannels { input },
            LayerSpec::SoftArgmax { input } => Layer::SoftArgmax(SoftArgmax::new(input)),
        }
    }

    /// The layer's description.
    pub fn spec(&self) -> LayerSpec {
        match self {
            Layer::Linear(l) => LayerSpec::Linear {
                input: l.input,
                output: l.output,
            },
            Layer::Activation { activation, len } => LayerSpec::Activation {
                activation: *activation,
                len: *len,
            },
            Layer::Conv2d(c) => {
                let g = c.geometry;
                LayerSpec::Conv2d {
                    input: g.input,
                    out_channels: g.out_channels,
                    kernel: g.kernel,
                    stride: g.stride,
                    padding: g.padding,
                }
            }
            Layer::Flatten { input } => LayerSpec::Flatten { input: *input },
            Layer::CoordChannels { input } => LayerSpec::CoordChannels { input: *input },
            Layer::SoftArgmax(s) => LayerSpec::SoftArgmax { input: s.input },
        }
    }

    /// `output = layer(input)` for `batch` samples.
    pub fn forward(&mut self, input: &[f32], output: &mut [f32], batch: usize) {
        match self {
            Layer::Linear(l) => l.forward(input, output, batch),
            Layer::Activation { activation, .. } => activation.forward(input, output),
            Layer::Conv2d(c) => c.forward(input, output, batch),
            Layer::Flatten { .. } => flatten::forward(input, output),
            Layer::CoordChannels { input: shape } => coord_channels::forward(*shape, input, output),
            Layer::SoftArgmax(s) => s.forward(input, output, batch),
        }
    }

    /// Sets parameter gradients; writes the input gradient when `grad_input` is given.
    /// Parameter-free layers always need `grad_input`.
    pub fn backward(
        &mut self,
        input: &[f32],
        output: &[f32],
        grad_output: &[f32],
        grad_input: Option<&mut [f32]>,
        batch: usize,
    ) {
        match (self, grad_input) {
            (Layer::Linear(l), gi) => l.backward(input, grad_output, gi, batch),
            (Layer::Conv2d(c), gi) => c.backward(input, grad_output, gi, batch),
            (Layer::Activation { activation, .. }, Some(gi)) => {
                activation.backward(input, output, grad_output, gi)
            }
            (Layer::Flatten { .. }, Some(gi)) => flatten::backward(grad_output, gi),
            (Layer::CoordChannels { input }, Some(gi)) => {
                coord_channels::backward(*input, grad_output, gi)
            }
            (Layer::SoftArgmax(s), Some(gi)) => s.backward(output, grad_output, gi),
            (
                Layer::Activation { .. }
                | Layer::Flatten { .. }
                | Layer::CoordChannels { .. }
                | Layer::SoftArgmax(_),
                None,
            ) => {}
        }
    }

    /// `(weight, bias)` of a layer with parameters.
    pub fn params(&self) -> Option<[&[f32]; 2]> {
        match self {
            Layer::Linear(l) => Some([&l.weight, &l.bias]),
            Layer::Conv2d(c) => Some([&c.weight, &c.bias]),
            _ => None,
        }
    }

    /// Mutable `(weight, bias)`.
    pub fn params_mut(&mut self) -> Option<[&mut [f32]; 2]> {
        match self {
            Layer::Linear(l) => Some([&mut l.weight, &mut l.bias]),
            Layer::Conv2d(c) => Some([&mut c.weight, &mut c.bias]),
            _ => None,
        }
    }

    /// `(grad_weight, grad_bias)`.
    pub fn grads(&self) -> Option<[&[f32]; 2]> {
        match self {
            Layer::Linear(l) => Some([&l.grad_weight, &l.grad_bias]),
            Layer::Conv2d(c) => Some([&c.grad_weight, &c.grad_bias]),
            _ => None,
        }
    }

    /// Parameters with their gradients, `[weight, bias]`.
    pub fn params_with_grads(&mut self) -> Option<[ParamMut<'_>; 2]> {
        let (w, b, gw, gb) = match self {
            Layer::Linear(l) => (&mut l.weight, &mut l.bias, &l.grad_weight, &l.grad_bias),
            Layer::Conv2d(c) => (&mut c.weight, &mut c.bias, &c.grad_weight, &c.grad_bias),
            _ => return None,
        };
        Some([
            ParamMut { value: w, grad: gw },
            ParamMut { value: b, grad: gb },
        ])
    }

    /// Shapes of `[weight, bias]` as stored in safetensors (row-major).
    pub fn param_shapes(&self) -> Option<[Vec<usize>; 2]> {
        match self {
            Layer::Linear(l) => Some([vec![l.output, l.input], vec![l.output]]),
            Layer::Conv2d(c) => {
                let g = c.geometry;
                Some([
                    vec![g.out_channels, g.kernel, g.kernel, g.input.channels],
                    vec![g.out_channels],
                ])
            }
            _ => None,
        }
    }
}
