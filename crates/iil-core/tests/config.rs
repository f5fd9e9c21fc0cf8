//! Config validation names the bad field; configs read from JSON refuse unknown fields.

use iil_core::config::{ImageEncoder, LearnerConfig};
use iil_core::nn::ConvSpec;
use iil_core::tips::{Candidates, DynamicsConfig, EncoderConfig, QpConfig};
use iil_core::{
    ActionSpace, BcConfig, DCoach, DCoachConfig, Exploration, HgDaggerConfig, Tips, TipsConfig,
    tips::ObsComponents,
};

fn unit_box() -> ActionSpace {
    ActionSpace::uniform_box(2, -1.0, 1.0)
}

/// A valid D-COACH config: e 0.15, policy 32-32, N 32.
fn dcoach() -> DCoachConfig {
    DCoachConfig {
        error_constant: 0.15,
        learner: LearnerConfig::new(&[32, 32], 32),
    }
}

/// A valid TIPS config for two features of 8-D states in [−1, 1]²: policy 32-32, FDM 64-64,
/// N 32, 500 sampled candidates, the model ignoring components 4 and 5.
fn tips() -> TipsConfig {
    let candidates = Candidates::UniformBox {
        n: 500,
        low: vec![-1.0; 2],
        high: vec![1.0; 2],
    };
    let mut dynamics = DynamicsConfig::new(&[64, 64], 32, 20_000);
    dynamics.ignored_components = vec![4, 5];
    TipsConfig::new(
        vec![0.15; 2],
        LearnerConfig::new(&[32, 32], 32),
        dynamics,
        candidates,
    )
}

fn dcoach_error(edit: impl FnOnce(&mut DCoachConfig)) -> String {
    let mut c = dcoach();
    edit(&mut c);
    c.validate(&unit_box()).unwrap_err().to_string()
}

fn tips_error(edit: impl FnOnce(&mut TipsConfig)) -> String {
    let mut c = tips();
    edit(&mut c);
    c.validate(&unit_box(), 2).unwrap_err().to_string()
}

#[test]
fn dcoach_errors_name_the_field() {
    assert!(dcoach_error(|c| c.error_constant = 0.0).contains("error_constant"));
    assert!(dcoach_error(|c| c.error_constant = -1.0).contains("error_constant"));
    assert!(dcoach_error(|c| c.learner.batch_size = 0).contains("learner.batch_size"));
    assert!(dcoach_error(|c| c.learner.buffer_capacity = 16).contains("learner.buffer_capacity"));
    assert!(dcoach_error(|c| c.learner.update_interval = 0).contains("learner.update_interval"));
    assert!(
        dcoach_error(|c| c.learner.exploration = Exploration::Gaussian { sigma: -0.2 })
            .contains("learner.exploration.sigma")
    );
    assert!(dcoach_error(|c| c.learner.optimizer.lr = 0.0).contains("learner.optimizer.lr"));
    assert!(dcoach_error(|c| c.learner.optimizer.beta2 = 1.0).contains("learner.optimizer.beta2"));
    for d in [-0.1, 1.0, f32::NAN] {
        let err = dcoach_error(|c| c.learner.average_decay = Some(d));
        assert!(err.contains("learner.average_decay"), "{err}");
    }
    for decay in [-0.1, 1000.0, f32::NAN] {
        let err = dcoach_error(|c| c.learner.optimizer.weight_decay = decay);
        assert!(err.contains("learner.optimizer.weight_decay"), "{err}");
    }
    assert!(
        dcoach_error(|c| c.learner.policy.hidden = vec![32, 0])
            .contains("learner.policy.hidden[1]")
    );
    let err = DCoach::new(
        8,
        ActionSpace::Box {
            low: vec![1.0],
            high: vec![-1.0],
        },
        dcoach(),
        0,
    )
    .unwrap_err();
    assert!(err.to_string().contains("space"), "{err}");
}

#[test]
fn augment_shift_needs_an_image_policy_and_a_smaller_shift() {
    let err = dcoach_error(|c| c.learner.augment_shift = 2);
    assert!(
        err.contains("learner.augment_shift") && err.contains("policy.image"),
        "{err}"
    );
    let discrete = ActionSpace::Discrete { n: 6 };
    let mut image = dcoach();
    image.learner.policy.image = Some(ImageEncoder::new(
        16,
        24,
        3,
        vec![ConvSpec {
            out_channels: 4,
            kernel: 3,
            stride: 2,
            padding: 1,
        }],
    ));
    image.learner.augment_shift = 4;
    image.validate(&discrete).unwrap();
    image.learner.augment_shift = 16;
    let err = image.validate(&discrete).unwrap_err().to_string();
    assert!(
        err.contains("learner.augment_shift") && err.contains("16"),
        "{err}"
    );
}

#[test]
fn tips_errors_name_the_field() {
    assert!(tips_error(|c| c.error_constant = vec![0.1]).contains("error_constant"));
    assert!(tips_error(|c| c.error_constant[1] = 0.0).contains("error_constant[1]"));
    assert!(tips_error(|c| c.dynamics.batch_size = 0).contains("dynamics.batch_size"));
    assert!(tips_error(|c| c.dynamics.buffer_capacity = 1).contains("dynamics.buffer_capacity"));
    assert!(
        tips_error(|c| c.dynamics.pretraining_steps = 0).contains("dynamics.pretraining_steps")
    );
    assert!(tips_error(|c| c.dynamics.optimizer.eps = 0.0).contains("dynamics.optimizer.eps"));
    let n0 = Candidates::UniformBox {
        n: 0,
        low: vec![-1.0; 2],
        high: vec![1.0; 2],
    };
    assert!(
        tips_error(|c| c.encoder = EncoderConfig::Sampling { candidates: n0 })
            .contains("encoder.candidates.n")
    );
    let short = Candidates::UniformBox {
        n: 5,
        low: vec![-1.0],
        high: vec![1.0],
    };
    assert!(
        tips_error(|c| c.encoder = EncoderConfig::Sampling { candidates: short })
            .contains("encoder.candidates.low")
    );
    assert!(
        tips_error(|c| c.encoder = EncoderConfig::Sampling {
            candidates: Candidates::AllActions
        })
        .contains("encoder.candidates")
    );
    let qp = |regularisation, high: f32| {
        EncoderConfig::Qp(QpConfig {
            deviation: iil_core::tips::Deviation::Squared,
            regularisation,
            relinearisations: 0,
            low: vec![-1.0; 2],
            high: vec![high; 2],
        })
    };
    assert!(tips_error(|c| c.encoder = qp(-1.0, 1.0)).contains("encoder.regularisation"));
    assert!(tips_error(|c| c.encoder = qp(0.0, -2.0)).contains("encoder"));
    // The QP needs a continuous space.
    let mut c = tips();
    c.encoder = qp(0.0, 1.0);
    let phi = Box::new(ObsComponents(vec![3, 5]));
    let err = Tips::new(8, ActionSpace::Discrete { n: 2 }, phi, c, 0)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("encoder") && err.contains("Discrete"), "{err}");
}

#[test]
fn gaussian_sampling_needs_a_box() {
    let mut c = HgDaggerConfig::new(&[16, 16], 8);
    c.learner.exploration = Exploration::Gaussian { sigma: 0.2 };
    assert!(
        c.validate(&ActionSpace::Discrete { n: 2 })
            .unwrap_err()
            .to_string()
            .contains("learner.exploration")
    );
    let mut bc = BcConfig::new(&[16], 8);
    bc.buffer_capacity = 4;
    assert!(
        bc.validate(&unit_box())
            .unwrap_err()
            .to_string()
            .contains("`buffer_capacity`")
    );
}

#[test]
fn configs_round_trip_through_json_and_refuse_unknown_fields() {
    let c = tips();
    let text = serde_json::to_string(&c).unwrap();
    assert_eq!(serde_json::from_str::<TipsConfig>(&text).unwrap(), c);
    let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
    value["learner"]["batch_sise"] = 3.into();
    let err = serde_json::from_value::<TipsConfig>(value)
        .unwrap_err()
        .to_string();
    assert!(err.contains("batch_sise"), "{err}");
    for off in [
        "augment_shift",
        "balance_groups",
        "average_decay",
        "weight_decay",
        "coord_channels",
        "keypoints",
    ] {
        assert!(!text.contains(off), "off is not written: {off} in {text}");
    }
    // Every option on, written and read back.
    let mut learner = LearnerConfig {
        balance_groups: true,
        average_decay: Some(0.99),
        ..LearnerConfig::new(&[32, 32], 32).with_updates(5)
    };
    learner.optimizer.weight_decay = 0.1;
    learner.policy.image = Some(ImageEncoder {
        coord_channels: true,
        keypoints: true,
        ..ImageEncoder::new(2, 2, 2, Vec::new())
    });
    let d = DCoachConfig {
        learner,
        ..dcoach()
    };
    assert_eq!(
        serde_json::from_str::<DCoachConfig>(&serde_json::to_string(&d).unwrap()).unwrap(),
        d
    );
}
