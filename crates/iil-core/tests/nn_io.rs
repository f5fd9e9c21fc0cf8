//! Safetensors save/load of networks.

use iil_core::nn::{Activation, CnnConfig, ConvSpec, Init, LayerSpec, MlpConfig, Network, NnError};
use rand::SeedableRng;
use rand_pcg::Pcg64;

fn mlp(hidden: Vec<usize>, seed: u64) -> Network {
    let config = MlpConfig {
        input: 4,
        hidden,
        output: 2,
        activation: Activation::leaky_relu(),
        output_activation: Activation::Tanh,
        init: Init::Glorot,
    };
    Network::mlp(&config, &mut Pcg64::seed_from_u64(seed))
}

fn cnn(seed: u64) -> Network {
    let config = CnnConfig {
        height: 12,
        width: 10,
        channels: 3,
        convs: vec![
            ConvSpec {
                out_channels: 4,
                kernel: 4,
                stride: 2,
                padding: 1,
            },
            ConvSpec {
                out_channels: 5,
                kernel: 3,
                stride: 1,
                padding: 0,
            },
        ],
        coord_channels: false,
        keypoints: false,
        hidden: vec![8],
        output: 3,
        activation: Activation::leaky_relu(),
        output_activation: Activation::Identity,
        init: Init::He,
    };
    Network::cnn(&config, &mut Pcg64::seed_from_u64(seed))
}

fn inputs(net: &Network, batch: usize) -> Vec<f32> {
    (0..batch * net.input_len())
        .map(|i| ((i as f32) * 0.618).fract() - 0.5)
        .collect()
}

#[test]
fn save_then_load_gives_identical_outputs() {
    for mut net in [mlp(vec![16, 16], 1), cnn(2)] {
        let x = inputs(&net, 3);
        let want = net.forward(&x, 3).to_vec();
        let mut loaded = Network::from_safetensors(&net.to_safetensors()).unwrap();
        assert_eq!(loaded, net);
        assert_eq!(loaded.architecture(), net.architecture());
        assert_eq!(loaded.forward(&x, 3), &want[..]);
    }
}

#[test]
fn load_weights_replaces_every_parameter() {
    let source = cnn(3);
    let mut target = cnn(4);
    assert_ne!(target, source);
    target.load_weights(&source.to_safetensors()).unwrap();
    assert_eq!(target, source);
}

#[test]
fn mismatched_file_names_both_shapes() {
    let mut net = mlp(vec![16, 16], 1);
    let err = net
        .load_weights(&mlp(vec![32, 16], 1).to_safetensors())
        .unwrap_err();
    match &err {
        NnError::ShapeMismatch {
            name,
            expected,
            found,
        } => {
            assert_eq!(name, "0.weight");
            assert_eq!(expected, &vec![16, 4]);
            assert_eq!(found, &vec![32, 4]);
        }
        other => panic!("wrong error {other:?}"),
    }
    let text = err.to_string();
    assert!(
        text.contains("[16, 4]") && text.contains("[32, 4]"),
        "{text}"
    );
    assert_eq!(
        net,
        mlp(vec![16, 16], 1),
        "a failed load leaves the weights alone"
    );
}

#[test]
fn same_tensors_different_architecture_is_an_error() {
    let mut tanh_net = mlp(vec![16], 1);
    let config = MlpConfig {
        input: 4,
        hidden: vec![16],
        output: 2,
        activation: Activation::Tanh,
        output_activation: Activation::Tanh,
        init: Init::Glorot,
    };
    let other = Network::mlp(&config, &mut Pcg64::seed_from_u64(1));
    let err = tanh_net.load_weights(&other.to_safetensors()).unwrap_err();
    assert!(matches!(err, NnError::ArchitectureMismatch { .. }), "{err}");
    assert!(err.to_string().contains("LeakyRelu") && err.to_string().contains("Tanh"));
}

#[test]
fn missing_tensor_and_garbage_are_errors() {
    let mut net = mlp(vec![16, 16], 1);
    let smaller = mlp(vec![16], 1);
    // The smaller file has 0.* and 2.* but no 4.* tensors.
    let err = net.load_weights(&smaller.to_safetensors()).unwrap_err();
    assert!(
        matches!(
            err,
            NnError::ShapeMismatch { .. } | NnError::MissingTensor(_)
        ),
        "{err}"
    );
    assert!(matches!(
        Network::from_safetensors(b"not a file"),
        Err(NnError::Safetensors(_))
    ));
}

#[test]
fn file_layout_is_the_documented_one() {
    let net = mlp(vec![16], 7);
    let bytes = net.to_safetensors();
    let header_len = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + header_len]).unwrap();
    assert_eq!(header["__metadata__"]["format"], "iil-nn/1");
    let arch: Vec<LayerSpec> =
        serde_json::from_str(header["__metadata__"]["architecture"].as_str().unwrap()).unwrap();
    assert_eq!(arch, net.architecture());
    // Layers: 0 linear, 1 leaky relu, 2 linear, 3 tanh.
    assert_eq!(header["0.weight"]["shape"], serde_json::json!([16, 4]));
    assert_eq!(header["0.weight"]["dtype"], "F32");
    assert_eq!(header["2.bias"]["shape"], serde_json::json!([2]));
    // Row-major little-endian: element [1][2] of 0.weight is at index 1·4 + 2.
    let start = header["0.weight"]["data_offsets"][0].as_u64().unwrap() as usize + 8 + header_len;
    let at = start + 4 * (4 + 2);
    let value = f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
    assert_eq!(value, net.params()[0][4 + 2]);
}

#[test]
fn files_without_metadata_load_when_the_tensors_match() {
    // What numpy's `safetensors.numpy.save_file(tensors)` writes: tensors, no metadata.
    let source = mlp(vec![16], 3);
    let bytes = source.to_safetensors();
    let file = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let bare = safetensors::serialize(file.tensors(), None).unwrap();
    let mut target = mlp(vec![16], 4);
    target.load_weights(&bare).unwrap();
    assert_eq!(target, source);
    assert!(
        Network::from_safetensors(&bare).is_err(),
        "no architecture to build from"
    );
}

#[test]
fn a_foreign_format_is_an_error() {
    let net = mlp(vec![16], 3);
    let bytes = net.to_safetensors();
    let file = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let metadata = std::collections::HashMap::from([("format".to_string(), "pt".to_string())]);
    let foreign = safetensors::serialize(file.tensors(), Some(metadata)).unwrap();
    let err = Network::from_safetensors(&foreign).unwrap_err();
    assert!(err.to_string().contains("`pt`"), "{err}");
}
