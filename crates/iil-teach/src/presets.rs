//! The presets of `docs/algorithms.md`, "Presets" (from the public D-COACH and TIPS code): the
//! core config each algorithm starts from on each env, one function per env and algorithm,
//! looked up by env id. Every value stays overridable in the run config (`[algorithm.config]`).

use iil_core::config::{ImageEncoder, LearnerConfig};
use iil_core::nn::ConvSpec;
use iil_core::tips::{Candidates, DynamicsConfig};
use iil_core::{BcConfig, DCoachConfig, HgDaggerConfig, TipsConfig};

use crate::contract::ConfigError;

/// The presets of some env ids: one function per algorithm (`None`: no preset).
struct EnvPresets {
    ids: &'static [&'static str],
    dcoach: fn() -> DCoachConfig,
    tips: Option<fn() -> TipsConfig>,
}

/// Every env id with presets.
const PRESETS: &[EnvPresets] = &[
    EnvPresets {
        ids: &["CartPole-v0", "CartPole-v1"],
        dcoach: cartpole_dcoach,
        tips: Some(cartpole_tips),
    },
    EnvPresets {
        ids: &["LunarLander-v3"],
        dcoach: lunar_lander_dcoach,
        tips: Some(lunar_lander_tips),
    },
    EnvPresets {
        ids: &["LunarLanderContinuous-v3"],
        dcoach: lunar_lander_continuous_dcoach,
        tips: Some(lunar_lander_continuous_tips),
    },
    EnvPresets {
        ids: &[
            iil_envs::reacher::REACHER_ID,
            iil_envs::reacher::REACHER_FIXED_GOAL_ID,
        ],
        dcoach: reacher_dcoach,
        tips: Some(reacher_tips),
    },
    EnvPresets {
        ids: &["KukaReach-v0"],
        dcoach: kuka_reach_dcoach,
        tips: None,
    },
];

/// D-COACH's preset for `env_id`.
pub fn dcoach(env_id: &str) -> Result<DCoachConfig, ConfigError> {
    find("D-COACH", env_id, |p| Some(p.dcoach))
}

/// TIPS' preset for `env_id`.
pub fn tips(env_id: &str) -> Result<TipsConfig, ConfigError> {
    find("TIPS", env_id, |p| p.tips)
}

/// HG-DAgger's preset for `env_id`: D-COACH's policy network and batch size (the table has no
/// HG-DAgger row; the baselines learn the same policy).
pub fn hg_dagger(env_id: &str) -> Result<HgDaggerConfig, ConfigError> {
    let dcoach = dcoach(env_id)?;
    let mut c = HgDaggerConfig::new(&dcoach.learner.policy.hidden, dcoach.learner.batch_size);
    c.learner.policy = dcoach.learner.policy;
    Ok(c)
}

/// BC's preset for `env_id`: D-COACH's policy network and batch size.
pub fn bc(env_id: &str) -> Result<BcConfig, ConfigError> {
    let dcoach = dcoach(env_id)?;
    let mut c = BcConfig::new(&dcoach.learner.policy.hidden, dcoach.learner.batch_size);
    c.policy = dcoach.learner.policy;
    Ok(c)
}

/// The config `preset` gives for `env_id`, or an error naming the ids `algorithm` has presets
/// for.
fn find<T>(
    algorithm: &str,
    env_id: &str,
    preset: impl Fn(&EnvPresets) -> Option<fn() -> T>,
) -> Result<T, ConfigError> {
    let found = PRESETS.iter().find(|p| p.ids.contains(&env_id));
    if let Some(config) = found.and_then(&preset) {
        return Ok(config());
    }
    let ids: Vec<&str> = PRESETS
        .iter()
        .filter(|p| preset(p).is_some())
        .flat_map(|p| p.ids.iter().copied())
        .collect();
    Err(ConfigError::new(
        "algorithm",
        format!("no {algorithm} preset for {env_id:?}; presets exist for {ids:?}"),
    ))
}

/// CartPole's minibatch updates from the demo buffer after each correction (Table 3.1 line 11;
/// thesis 1) while D is small, halving every `CARTPOLE_HALF_LIFE` pairs in D (back to 1 at about
/// 330 pairs; `docs/algorithms.md`, "Updates per correction"): a Rust core can afford many more
/// updates per correction than the thesis' Python — 100 updates of N pairs cost about 0.2 ms on a
/// 16-16 policy. Oracle, 20–40 seeds (200–239) that are not the reported ones: D-COACH's median
/// training steps to solve fall from 1400 to 200, TIPS' from 861 to about 400; a constant 100 keeps
/// updating that hard for good and leaves 3–4 of 20 final policies imperfect in a 300-episode test,
/// the half-life 0–1 (`docs/results.md`, scenario 1). Kept to CartPole: the other envs keep the
/// thesis' counts (a CNN update on KukaReach costs milliseconds).
const CARTPOLE_BATCH_UPDATES: usize = 100;
/// See `CARTPOLE_BATCH_UPDATES`.
const CARTPOLE_HALF_LIFE: usize = 50;

/// CartPole's learner: policy 16-16, N `batch`, the correction updates above.
fn cartpole_learner(batch: usize) -> LearnerConfig {
    let mut learner = LearnerConfig::new(&[16, 16], batch);
    learner.batch_updates = CARTPOLE_BATCH_UPDATES;
    learner.batch_updates_half_life = Some(CARTPOLE_HALF_LIFE);
    learner
}

/// CartPole: policy 16-16, N 8 (discrete labels: e is not used), 100 minibatch updates per
/// correction halving every 50 pairs in D (`CARTPOLE_BATCH_UPDATES`).
fn cartpole_dcoach() -> DCoachConfig {
    DCoachConfig {
        error_constant: 1.0,
        learner: cartpole_learner(8),
    }
}

/// LunarLander (discrete): e 0.8, policy 32-32, N 32.
fn lunar_lander_dcoach() -> DCoachConfig {
    DCoachConfig {
        error_constant: 0.8,
        learner: LearnerConfig::new(&[32, 32], 32),
    }
}

/// LunarLanderContinuous: e 1.0, policy 32-32, N 32, 5 updates per event (thesis 3.3.4).
fn lunar_lander_continuous_dcoach() -> DCoachConfig {
    DCoachConfig {
        error_constant: 1.0,
        learner: LearnerConfig::new(&[32, 32], 32).with_updates(5),
    }
}

/// Reacher: e 0.15, policy 32-32, N 32.
fn reacher_dcoach() -> DCoachConfig {
    DCoachConfig {
        error_constant: 0.15,
        learner: LearnerConfig::new(&[32, 32], 32),
    }
}

/// KukaReach (64×64 RGB images, six one-hot actions): a CNN policy with convolutions of 16, 32
/// and 32 filters (3×3, stride 2, padding 1: our choice, the table gives only the widths) and a
/// 64-unit head, N 32.
fn kuka_reach_dcoach() -> DCoachConfig {
    let conv = |out_channels| ConvSpec {
        out_channels,
        kernel: 3,
        stride: 2,
        padding: 1,
    };
    let mut learner = LearnerConfig::new(&[64], 32);
    learner.policy.image = Some(ImageEncoder::new(
        64,
        64,
        3,
        vec![conv(16), conv(32), conv(32)],
    ));
    DCoachConfig {
        error_constant: 1.0,
        learner,
    }
}

/// The table's TIPS row (D 4000, E 20000, b 10, Adam 1e-3; `DynamicsConfig::new` for the FDM's
/// schedule) with e `e`, policy and FDM widths, N `batch` for both, the sampling encoder over
/// `candidates` and `dyn_samples` random-policy transitions.
fn tips_row(
    e: Vec<f32>,
    policy: &[usize],
    fdm: &[usize],
    batch: usize,
    candidates: Candidates,
    dyn_samples: usize,
) -> TipsConfig {
    TipsConfig::new(
        e,
        LearnerConfig::new(policy, batch),
        DynamicsConfig::new(fdm, batch, dyn_samples),
        candidates,
    )
}

/// CartPole: e 0.1 on the tip velocity, policy and FDM 16-16, N 16, both actions, 500
/// random-policy transitions, D-COACH's minibatch updates per correction.
fn cartpole_tips() -> TipsConfig {
    let mut config = tips_row(
        vec![0.1],
        &[16, 16],
        &[16, 16],
        16,
        Candidates::AllActions,
        500,
    );
    config.learner = cartpole_learner(16);
    config
}

/// LunarLander (discrete): e 0.25 on (v_y, ω), policy and FDM 32-32, N 32, 24 sampled actions,
/// 15000 transitions.
fn lunar_lander_tips() -> TipsConfig {
    tips_row(
        vec![0.25; 2],
        &[32, 32],
        &[32, 32],
        32,
        Candidates::SampledActions { n: 24 },
        15_000,
    )
}

/// LunarLanderContinuous: e 0.15 on (v_y, ω), policy 32-32, FDM 64-64, N 32, 500 actions in
/// [−1, 1]², 20000 transitions.
fn lunar_lander_continuous_tips() -> TipsConfig {
    let c = Candidates::UniformBox {
        n: 500,
        low: vec![-1.0; 2],
        high: vec![1.0; 2],
    };
    tips_row(vec![0.15; 2], &[32, 32], &[64, 64], 32, c, 20_000)
}

/// Reacher: e 0.008 on the fingertip (x, y), policy 32-32, FDM 64-64, N 32, 500 actions in
/// [−0.4, 0.4]², 10000 transitions; the model ignores the observation dims that carry the
/// target (`iil_envs::reacher::GOAL_DIMS`: the target and fingertip − target), as the thesis
/// code does (its v2 observation had an 11th value, the z of fingertip − target, which v5
/// dropped).
fn reacher_tips() -> TipsConfig {
    let c = Candidates::UniformBox {
        n: 500,
        low: vec![-0.4; 2],
        high: vec![0.4; 2],
    };
    let mut config = tips_row(vec![0.008; 2], &[32, 32], &[64, 64], 32, c, 10_000);
    config.dynamics.ignored_components = iil_envs::reacher::GOAL_DIMS.to_vec();
    config
}

#[cfg(test)]
mod tests {
    use super::*;
    use iil_core::{ActionSpace, DCoach};

    #[test]
    fn presets_match_the_table_and_validate() {
        let unit = ActionSpace::uniform_box(2, -1.0, 1.0);
        let c = dcoach("LunarLanderContinuous-v3").unwrap();
        assert_eq!(
            (
                c.error_constant,
                c.learner.batch_size,
                c.learner.immediate_updates
            ),
            (1.0, 32, 5)
        );
        c.validate(&unit).unwrap();
        cartpole_dcoach()
            .validate(&ActionSpace::Discrete { n: 2 })
            .unwrap();
        reacher_dcoach().validate(&unit).unwrap();
        let counts = |l: &LearnerConfig| {
            (
                l.immediate_updates,
                l.batch_updates,
                l.batch_updates_half_life,
                l.interval_updates,
            )
        };
        assert_eq!(counts(&cartpole_dcoach().learner), (1, 100, Some(50), 1));
        assert_eq!(counts(&cartpole_tips().learner), (1, 100, Some(50), 1));
        assert_eq!(counts(&reacher_dcoach().learner), (1, 1, None, 1));
        assert_eq!(counts(&reacher_tips().learner), (1, 1, None, 1));
        let t = tips("ReacherFixedGoal-v5").unwrap();
        assert_eq!(
            (
                t.error_constant[0],
                t.dynamics.network.hidden.clone(),
                t.dynamics.pretraining_steps,
                t.dynamics.ignored_components.clone()
            ),
            (0.008, vec![64, 64], 10_000, vec![4, 5, 8, 9])
        );
        t.validate(&unit, 2).unwrap();
        cartpole_tips()
            .validate(&ActionSpace::Discrete { n: 2 }, 1)
            .unwrap();
        lunar_lander_tips()
            .validate(&ActionSpace::Discrete { n: 4 }, 2)
            .unwrap();
        let e = tips("Pong-v5").unwrap_err();
        assert!(e.key == "algorithm" && e.reason.contains("Pong-v5"), "{e}");
        let e = tips("KukaReach-v0").unwrap_err().reason;
        assert!(
            e.ends_with(r#""Reacher-v5", "ReacherFixedGoal-v5"]"#),
            "{e}"
        );
    }

    #[test]
    fn every_preset_names_a_registered_env() {
        for id in PRESETS.iter().flat_map(|p| p.ids) {
            iil_envs::spec(id, &iil_envs::Options::new()).unwrap();
        }
    }

    /// The KukaReach preset builds a CNN policy for its 64×64 images and six actions.
    #[test]
    fn the_kuka_preset_is_an_image_policy() {
        let preset = dcoach("KukaReach-v0").unwrap();
        let kuka = DCoach::new(64 * 64 * 3, ActionSpace::Discrete { n: 6 }, preset, 0).unwrap();
        assert_eq!(kuka.learner().policy().network().output_len(), 6);
    }
}
