//! Safetensors files of networks.
//!
//! Layout (read it with `safetensors.numpy.load_file` or `safe_open`):
//! - one F32 tensor per parameter, little-endian, row-major, named `"{i}.weight"` and
//!   `"{i}.bias"` with `i` the index of the layer in the architecture (the `nn.Sequential`
//!   convention). Linear weights are `[out, in]` (PyTorch's layout, `y = x·Wᵀ + b`); Conv2d
//!   weights are `[out_channels, kernel, kernel, in_channels]` (OHWI; PyTorch's OIHW is
//!   `w.transpose(0, 3, 1, 2)`) and act on channels-last (HWC) images, which Flatten keeps
//!   in HWC order;
//! - metadata `"format": "iil-nn/1"` and `"architecture"`: the JSON list of
//!   [`LayerSpec`]s, e.g. `[{"type":"linear","input":4,"output":16},
//!   {"type":"activation","activation":{"LeakyRelu":0.2},"len":16}, …]`.

use super::error::NnError;
use super::init::Init;
use super::layer::LayerSpec;
use super::network::Network;
use rand::SeedableRng;
use rand_pcg::Pcg64;
use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use std::collections::HashMap;

/// The value of the `format` metadata entry.
pub const FORMAT: &str = "iil-nn/1";

impl Network {
    /// Serialises the weights with the architecture in the metadata.
    pub fn to_safetensors(&self) -> Vec<u8> {
        let architecture =
            serde_json::to_string(&self.architecture()).expect("layer specs serialise to JSON");
        let tensors = self
            .tensor_layout()
            .into_iter()
            .zip(self.params())
            .map(|((name, shape), values)| (name, shape, values));
        let metadata = HashMap::from([
            ("format".to_string(), FORMAT.to_string()),
            ("architecture".to_string(), architecture),
        ]);
        write_f32_tensors(tensors, metadata)
    }

    /// Rebuilds a network from a file written by [`to_safetensors`](Network::to_safetensors).
    pub fn from_safetensors(bytes: &[u8]) -> Result<Network, NnError> {
        let architecture = read_architecture(bytes)?.ok_or_else(|| NnError::Metadata {
            key: "architecture".into(),
            reason: "missing".into(),
        })?;
        // The weights are overwritten by the file's, so the init is immaterial.
        let mut rng = Pcg64::seed_from_u64(0);
        let mut net = Network::from_architecture(&architecture, Init::Glorot, &mut rng)?;
        net.load_weights(bytes)?;
        Ok(net)
    }

    /// Replaces the weights with a file's. Every tensor of this network must be present with
    /// the same shape (an error names both shapes), and the file's architecture, if it has one,
    /// must equal this network's. Files without metadata (e.g. written by numpy) are accepted
    /// when their tensors match.
    pub fn load_weights(&mut self, bytes: &[u8]) -> Result<(), NnError> {
        let file = SafeTensors::deserialize(bytes)?;
        let layout = self.tensor_layout();
        let mut loaded = Vec::with_capacity(layout.len());
        for (name, shape) in &layout {
            loaded.push(read_f32_tensor(&file, name, shape)?);
        }
        if let Some(found) = read_architecture(bytes)? {
            let expected = self.architecture();
            if found != expected {
                return Err(NnError::ArchitectureMismatch {
                    expected: serde_json::to_string(&expected).expect("specs serialise"),
                    found: serde_json::to_string(&found).expect("specs serialise"),
                });
            }
        }
        for (param, values) in self.params_mut().into_iter().zip(loaded) {
            param.copy_from_slice(&values);
        }
        Ok(())
    }
}

/// The architecture stored in a file's metadata, if any. A file that names another `format`
/// is an error.
fn read_architecture(bytes: &[u8]) -> Result<Option<Vec<LayerSpec>>, NnError> {
    let (_, header) = SafeTensors::read_metadata(bytes)?;
    if let Some(format) = read_metadata_entry(header.metadata(), "format")
        && format != FORMAT
    {
        return Err(NnError::Metadata {
            key: "format".into(),
            reason: format!("is `{format}`, expected `{FORMAT}`"),
        });
    }
    let Some(json) = read_metadata_entry(header.metadata(), "architecture") else {
        return Ok(None);
    };
    serde_json::from_str(json)
        .map(Some)
        .map_err(|e| NnError::Metadata {
            key: "architecture".into(),
            reason: e.to_string(),
        })
}

/// One metadata entry.
pub(crate) fn read_metadata_entry<'a>(
    metadata: &'a Option<HashMap<String, String>>,
    key: &str,
) -> Option<&'a str> {
    metadata.as_ref()?.get(key).map(String::as_str)
}

/// Writes F32 tensors `(name, shape, values)` and the metadata as one safetensors buffer.
pub(crate) fn write_f32_tensors<'a>(
    tensors: impl IntoIterator<Item = (String, Vec<usize>, &'a [f32])>,
    metadata: HashMap<String, String>,
) -> Vec<u8> {
    let owned: Vec<(String, Vec<usize>, Vec<u8>)> = tensors
        .into_iter()
        .map(|(name, shape, values)| {
            (
                name,
                shape,
                values.iter().flat_map(|v| v.to_le_bytes()).collect(),
            )
        })
        .collect();
    let views = owned.iter().map(|(name, shape, bytes)| {
        let view = TensorView::new(Dtype::F32, shape.clone(), bytes)
            .expect("the byte length is 4 × the shape's product");
        (name.as_str(), view)
    });
    let bytes =
        safetensors::serialize(views, Some(metadata)).expect("header far below the size limit");
    sorted_header(bytes)
}

/// `bytes` (a safetensors file) with its header's keys in sorted order.
///
/// safetensors writes the metadata and the tensor table from `HashMap`s, whose iteration order
/// changes from one map to the next, so one state would give different bytes run to run (and a
/// lockstep log with the weights attached would not be reproducible). The rewritten header has
/// the same entries in the same compact JSON, so the same length: only its order changes.
pub(crate) fn sorted_header(mut bytes: Vec<u8>) -> Vec<u8> {
    use std::collections::BTreeMap;
    let Some(n) = bytes
        .get(..8)
        .and_then(|b| b.try_into().ok())
        .map(|b: [u8; 8]| u64::from_le_bytes(b) as usize)
    else {
        return bytes;
    };
    let Some(header) = bytes.get(8..8 + n) else {
        return bytes;
    };
    let Ok(mut table) = serde_json::from_slice::<BTreeMap<String, serde_json::Value>>(header)
    else {
        return bytes;
    };
    let metadata = table
        .remove("__metadata__")
        .map(serde_json::from_value::<BTreeMap<String, String>>);
    let sorted = match metadata {
        None => serde_json::to_vec(&table),
        Some(Ok(metadata)) => {
            #[derive(serde::Serialize)]
            struct Header<'a> {
                #[serde(rename = "__metadata__")]
                metadata: BTreeMap<String, String>,
                #[serde(flatten)]
                tensors: &'a BTreeMap<String, serde_json::Value>,
            }
            serde_json::to_vec(&Header {
                metadata,
                tensors: &table,
            })
        }
        Some(Err(_)) => return bytes,
    };
    if let Ok(sorted) = sorted
        && sorted.len() <= n
    {
        bytes[8..8 + sorted.len()].copy_from_slice(&sorted);
        bytes[8 + sorted.len()..8 + n].fill(b' ');
    }
    bytes
}

/// Reads the F32 tensor `name`, which must have `shape`.
pub(crate) fn read_f32_tensor(
    file: &SafeTensors<'_>,
    name: &str,
    shape: &[usize],
) -> Result<Vec<f32>, NnError> {
    let tensor = file
        .tensor(name)
        .map_err(|_| NnError::MissingTensor(name.to_string()))?;
    if tensor.dtype() != Dtype::F32 {
        return Err(NnError::WrongDtype {
            name: name.to_string(),
            dtype: format!("{:?}", tensor.dtype()),
        });
    }
    if tensor.shape() != shape {
        return Err(NnError::ShapeMismatch {
            name: name.to_string(),
            expected: shape.to_vec(),
            found: tensor.shape().to_vec(),
        });
    }
    let values = tensor
        .data()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    Ok(values)
}
