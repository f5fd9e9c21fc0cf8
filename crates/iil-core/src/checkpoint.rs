//! The one file format of an agent's full state: a safetensors file whose tensors are the
//! networks and optimiser moments (each itself a safetensors blob, stored as U8), the buffers
//! (F32, exact bits) and whose metadata holds the config, counters and PRNG states as JSON.

use std::collections::HashMap;

use safetensors::{Dtype, SafeTensors, tensor::TensorView};
use serde::{Serialize, de::DeserializeOwned};

use crate::CoreError;

/// Collects the entries of a checkpoint.
#[derive(Default)]
pub struct CheckpointWriter {
    tensors: Vec<(String, Dtype, Vec<u8>)>,
    metadata: HashMap<String, String>,
}

impl CheckpointWriter {
    /// A checkpoint of `algorithm` (checked again on load).
    pub fn new(algorithm: &str) -> Self {
        let mut w = CheckpointWriter::default();
        w.metadata.insert("algorithm".into(), algorithm.into());
        w
    }

    /// Stores raw bytes (a nested safetensors blob) under `name`.
    pub fn bytes(&mut self, name: &str, bytes: Vec<u8>) {
        self.tensors.push((name.into(), Dtype::U8, bytes));
    }

    /// Stores f32 values bit for bit under `name`.
    pub fn f32s(&mut self, name: &str, values: &[f32]) {
        let bytes = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.tensors.push((name.into(), Dtype::F32, bytes));
    }

    /// Stores `value` as JSON metadata under `name`.
    pub fn json(&mut self, name: &str, value: &impl Serialize) -> Result<(), CoreError> {
        let text = serde_json::to_string(value)
            .map_err(|e| CoreError::Checkpoint(format!("{name}: {e}")))?;
        self.metadata.insert(name.into(), text);
        Ok(())
    }

    /// The checkpoint file.
    pub fn finish(self) -> Result<Vec<u8>, CoreError> {
        let views = self
            .tensors
            .iter()
            .map(|(name, dtype, bytes)| {
                let n = bytes.len() / dtype.bitsize().div_ceil(8).max(1);
                TensorView::new(*dtype, vec![n], bytes).map(|v| (name.clone(), v))
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| CoreError::Checkpoint(e.to_string()))?;
        safetensors::serialize(views, Some(self.metadata))
            .map(crate::nn::io::sorted_header)
            .map_err(|e| CoreError::Checkpoint(e.to_string()))
    }
}

/// Reads the entries of a checkpoint; every error names the missing or bad entry.
pub struct CheckpointReader<'a> {
    tensors: SafeTensors<'a>,
    metadata: HashMap<String, String>,
}

impl<'a> CheckpointReader<'a> {
    /// Opens `bytes`, checking that it is a checkpoint of `algorithm`.
    pub fn new(bytes: &'a [u8], algorithm: &str) -> Result<Self, CoreError> {
        let bad = |e: safetensors::SafeTensorError| {
            CoreError::Checkpoint(format!("not a checkpoint: {e}"))
        };
        let (_, meta) = SafeTensors::read_metadata(bytes).map_err(bad)?;
        let metadata = meta.metadata().clone().unwrap_or_default();
        let reader = CheckpointReader {
            tensors: SafeTensors::deserialize(bytes).map_err(bad)?,
            metadata,
        };
        let found = reader
            .metadata
            .get("algorithm")
            .map(String::as_str)
            .unwrap_or("<none>");
        if found != algorithm {
            return Err(CoreError::Checkpoint(format!(
                "a {found} checkpoint cannot be loaded into {algorithm}"
            )));
        }
        Ok(reader)
    }

    fn tensor(&self, name: &str, dtype: Dtype) -> Result<&'a [u8], CoreError> {
        let t = self
            .tensors
            .tensor(name)
            .map_err(|_| CoreError::Checkpoint(format!("missing entry `{name}`")))?;
        if t.dtype() != dtype {
            return Err(CoreError::Checkpoint(format!(
                "entry `{name}` is {:?}, expected {dtype:?}",
                t.dtype()
            )));
        }
        Ok(t.data())
    }

    /// The raw bytes stored under `name`.
    pub fn bytes(&self, name: &str) -> Result<&'a [u8], CoreError> {
        self.tensor(name, Dtype::U8)
    }

    /// The f32 values stored under `name`.
    pub fn f32s(&self, name: &str) -> Result<Vec<f32>, CoreError> {
        let data = self.tensor(name, Dtype::F32)?;
        Ok(data
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect())
    }

    /// The JSON metadata stored under `name`.
    pub fn json<T: DeserializeOwned>(&self, name: &str) -> Result<T, CoreError> {
        let text = self
            .metadata
            .get(name)
            .ok_or_else(|| CoreError::Checkpoint(format!("missing entry `{name}`")))?;
        serde_json::from_str(text)
            .map_err(|e| CoreError::Checkpoint(format!("entry `{name}`: {e}")))
    }

    /// Checks that the stored config `name` equals `expected` (a checkpoint continues the
    /// run it came from; a different config is an error naming it).
    pub fn expect_json<T: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug>(
        &self,
        name: &str,
        expected: &T,
    ) -> Result<(), CoreError> {
        let found: T = self.json(name)?;
        if &found != expected {
            return Err(CoreError::Checkpoint(format!(
                "entry `{name}` was saved as {found:?}, this agent has {expected:?}"
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_state_always_gives_the_same_bytes() {
        // Each writer's HashMap has its own random order; the bytes must not depend on it.
        let write = || {
            let mut w = CheckpointWriter::new("demo");
            for i in 0..24 {
                w.json(&format!("entry{i}"), &i).unwrap();
                w.f32s(&format!("tensor{i}"), &[i as f32; 3]);
            }
            w.finish().unwrap()
        };
        let first = write();
        for _ in 0..8 {
            assert!(write() == first, "checkpoint bytes depend on HashMap order");
        }
        let r = CheckpointReader::new(&first, "demo").unwrap();
        assert_eq!(r.json::<i32>("entry7").unwrap(), 7);
        assert_eq!(r.f32s("tensor23").unwrap(), vec![23.0; 3]);
    }

    #[test]
    fn round_trip_is_exact_and_checks_the_algorithm() {
        let mut w = CheckpointWriter::new("x");
        w.bytes("blob", vec![1, 2, 3]);
        w.bytes("empty", vec![]);
        w.f32s("v", &[1.5, f32::MIN_POSITIVE, -0.0]);
        w.json("t", &(7u64, u128::MAX)).unwrap();
        let file = w.finish().unwrap();
        let r = CheckpointReader::new(&file, "x").unwrap();
        assert_eq!(r.bytes("blob").unwrap(), &[1, 2, 3]);
        assert!(r.bytes("empty").unwrap().is_empty());
        let v = r.f32s("v").unwrap();
        assert_eq!(
            v.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            [1.5f32, f32::MIN_POSITIVE, -0.0].map(f32::to_bits)
        );
        assert_eq!(r.json::<(u64, u128)>("t").unwrap(), (7, u128::MAX));
        assert!(r.f32s("blob").unwrap_err().to_string().contains("blob"));
        assert!(r.bytes("nope").unwrap_err().to_string().contains("nope"));
        assert!(CheckpointReader::new(&file, "y").is_err());
    }
}
