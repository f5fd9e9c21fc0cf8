//! The presets of `docs/algorithms.md`, "Presets" (from the public D-COACH and TIPS code), one
//! named constructor per env, and lookup by env id. Every value stays overridable in the config.

use crate::config::{AdamConfig, ImageEncoder, LearnerConfig, NetworkConfig};
use crate::nn::ConvSpec;
use crate::tips::{Candidates, CorrectionReference, DynamicsConfig, EncoderConfig, TipsConfig};
use crate::{BcConfig, CoreError, DCoachConfig, HgDaggerConfig};

/// The env ids with presets.
pub const PRESET_ENVS: [&str; 5] = [
    "CartPole-v0",
    "LunarLander-v3",
    "LunarLanderContinuous-v3",
    "Reacher-v5",
    "KukaReach-v0",
];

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

impl DCoachConfig {
    /// CartPole: policy 16-16, N 8 (discrete labels: e is not used), 100 minibatch updates
    /// per correction halving every 50 pairs in D (`CARTPOLE_BATCH_UPDATES`).
    pub fn cartpole() -> Self {
        DCoachConfig {
            error_constant: 1.0,
            learner: cartpole_learner(8),
        }
    }

    /// LunarLander (discrete): e 0.8, policy 32-32, N 32.
    pub fn lunar_lander() -> Self {
        DCoachConfig {
            error_constant: 0.8,
            learner: LearnerConfig::new(&[32, 32], 32),
        }
    }

    /// LunarLanderContinuous: e 1.0, policy 32-32, N 32, 5 updates per event (thesis 3.3.4).
    pub fn lunar_lander_continuous() -> Self {
        DCoachConfig {
            error_constant: 1.0,
            learner: LearnerConfig::new(&[32, 32], 32).with_updates(5),
        }
    }

    /// Reacher: e 0.15, policy 32-32, N 32.
    pub fn reacher() -> Self {
        DCoachConfig {
            error_constant: 0.15,
            learner: LearnerConfig::new(&[32, 32], 32),
        }
    }

    /// KukaReach (64×64 RGB images, six one-hot actions): a CNN policy with convolutions of
    /// 16, 32 and 32 filters (3×3, stride 2, padding 1: our choice, the table gives only the
    /// widths) and a 64-unit head, N 32.
    pub fn kuka_reach() -> Self {
        let conv = |out_channels| ConvSpec {
            out_channels,
            kernel: 3,
            stride: 2,
            padding: 1,
        };
        let mut learner = LearnerConfig::new(&[64], 32);
        learner.policy.image = Some(ImageEncoder {
            height: 64,
            width: 64,
            channels: 3,
            convs: vec![conv(16), conv(32), conv(32)],
        });
        DCoachConfig {
            error_constant: 1.0,
            learner,
        }
    }

    /// The preset for `env_id` (the `-v*` suffix and `FixedGoal` variants map to their env).
    pub fn for_env(env_id: &str) -> Result<Self, CoreError> {
        match family(env_id) {
            "CartPole" => Ok(Self::cartpole()),
            "LunarLander" => Ok(Self::lunar_lander()),
            "LunarLanderContinuous" => Ok(Self::lunar_lander_continuous()),
            "Reacher" | "ReacherFixedGoal" => Ok(Self::reacher()),
            "KukaReach" => Ok(Self::kuka_reach()),
            _ => Err(no_preset("D-COACH", env_id)),
        }
    }
}

impl TipsConfig {
    /// CartPole: e 0.1 on the tip velocity, policy and FDM 16-16, N 16, both actions, 500
    /// random-policy transitions, D-COACH's minibatch updates per correction.
    pub fn cartpole() -> Self {
        let mut config = tips(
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

    /// LunarLander (discrete): e 0.25 on (v_y, ω), policy and FDM 32-32, N 32, 24 sampled
    /// actions, 15000 transitions.
    pub fn lunar_lander() -> Self {
        tips(
            vec![0.25; 2],
            &[32, 32],
            &[32, 32],
            32,
            Candidates::SampledActions { n: 24 },
            15_000,
        )
    }

    /// LunarLanderContinuous: e 0.15 on (v_y, ω), policy 32-32, FDM 64-64, N 32, 500 actions
    /// in [−1, 1]², 20000 transitions.
    pub fn lunar_lander_continuous() -> Self {
        let c = Candidates::UniformBox {
            n: 500,
            low: vec![-1.0; 2],
            high: vec![1.0; 2],
        };
        tips(vec![0.15; 2], &[32, 32], &[64, 64], 32, c, 20_000)
    }

    /// Reacher: e 0.008 on the fingertip (x, y), policy 32-32, FDM 64-64, N 32, 500 actions in
    /// [−0.4, 0.4]², 10000 transitions; the model ignores the target's coordinates (obs 4, 5,
    /// 8, 9 of Gymnasium's 10-value Reacher-v5 observation: the target and fingertip − target),
    /// as the thesis code does (its v2 observation had an 11th value, the z of fingertip −
    /// target, which v5 dropped).
    pub fn reacher() -> Self {
        let c = Candidates::UniformBox {
            n: 500,
            low: vec![-0.4; 2],
            high: vec![0.4; 2],
        };
        let mut config = tips(vec![0.008; 2], &[32, 32], &[64, 64], 32, c, 10_000);
        config.dynamics.ignored_components = vec![4, 5, 8, 9];
        config
    }

    /// The preset for `env_id`.
    pub fn for_env(env_id: &str) -> Result<Self, CoreError> {
        match family(env_id) {
            "CartPole" => Ok(Self::cartpole()),
            "LunarLander" => Ok(Self::lunar_lander()),
            "LunarLanderContinuous" => Ok(Self::lunar_lander_continuous()),
            "Reacher" | "ReacherFixedGoal" => Ok(Self::reacher()),
            _ => Err(no_preset("TIPS", env_id)),
        }
    }
}

impl HgDaggerConfig {
    /// The D-COACH preset's policy network and batch size for `env_id` (the table has no
    /// HG-DAgger row; the baselines learn the same policy).
    pub fn for_env(env_id: &str) -> Result<Self, CoreError> {
        let dcoach = DCoachConfig::for_env(env_id)?;
        let mut c = HgDaggerConfig::new(&dcoach.learner.policy.hidden, dcoach.learner.batch_size);
        c.learner.policy = dcoach.learner.policy;
        Ok(c)
    }
}

impl BcConfig {
    /// The D-COACH preset's policy network and batch size for `env_id`.
    pub fn for_env(env_id: &str) -> Result<Self, CoreError> {
        let dcoach = DCoachConfig::for_env(env_id)?;
        let mut c = BcConfig::new(&dcoach.learner.policy.hidden, dcoach.learner.batch_size);
        c.policy = dcoach.learner.policy;
        Ok(c)
    }
}

/// The table's TIPS row: D 4000, E 20000, b 10, Adam 1e-3; FDM minibatches of the policy's N,
/// 2000 pre-training updates and 100 per episode end (not in the table: our choice).
fn tips(
    e: Vec<f32>,
    policy: &[usize],
    fdm: &[usize],
    batch: usize,
    candidates: Candidates,
    dyn_samples: usize,
) -> TipsConfig {
    TipsConfig {
        error_constant: e,
        learner: LearnerConfig::new(policy, batch),
        dynamics: DynamicsConfig {
            network: NetworkConfig::new(fdm),
            optimizer: AdamConfig::default(),
            buffer_capacity: 20_000,
            batch_size: batch,
            pretraining_steps: dyn_samples,
            pretraining_iterations: 2000,
            episode_iterations: 100,
            ignored_components: Vec::new(),
        },
        encoder: EncoderConfig::Sampling { candidates },
        reference: CorrectionReference::Current,
    }
}

/// `"Reacher-v5"` → `"Reacher"`.
fn family(env_id: &str) -> &str {
    env_id.rsplit_once("-v").map_or(env_id, |(name, _)| name)
}

fn no_preset(algorithm: &str, env_id: &str) -> CoreError {
    CoreError::config(
        "env",
        format!("no {algorithm} preset for {env_id:?}; presets exist for {PRESET_ENVS:?}"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ActionSpace;

    #[test]
    fn presets_match_the_table_and_validate() {
        let unit = ActionSpace::uniform_box(2, -1.0, 1.0);
        let c = DCoachConfig::for_env("LunarLanderContinuous-v3").unwrap();
        assert_eq!(
            (
                c.error_constant,
                c.learner.batch_size,
                c.learner.immediate_updates
            ),
            (1.0, 32, 5)
        );
        c.validate(&unit).unwrap();
        DCoachConfig::cartpole()
            .validate(&ActionSpace::Discrete { n: 2 })
            .unwrap();
        DCoachConfig::reacher().validate(&unit).unwrap();
        let counts = |l: &LearnerConfig| {
            (
                l.immediate_updates,
                l.batch_updates,
                l.batch_updates_half_life,
                l.interval_updates,
            )
        };
        assert_eq!(
            counts(&DCoachConfig::cartpole().learner),
            (1, 100, Some(50), 1)
        );
        assert_eq!(
            counts(&TipsConfig::cartpole().learner),
            (1, 100, Some(50), 1)
        );
        assert_eq!(counts(&DCoachConfig::reacher().learner), (1, 1, None, 1));
        assert_eq!(counts(&TipsConfig::reacher().learner), (1, 1, None, 1));
        let t = TipsConfig::for_env("ReacherFixedGoal-v5").unwrap();
        assert_eq!(
            (
                t.error_constant[0],
                t.dynamics.network.hidden.clone(),
                t.dynamics.pretraining_steps
            ),
            (0.008, vec![64, 64], 10_000)
        );
        t.validate(&unit, 2).unwrap();
        TipsConfig::cartpole()
            .validate(&ActionSpace::Discrete { n: 2 }, 1)
            .unwrap();
        TipsConfig::lunar_lander()
            .validate(&ActionSpace::Discrete { n: 4 }, 2)
            .unwrap();
        assert!(
            TipsConfig::for_env("Pong-v5")
                .unwrap_err()
                .to_string()
                .contains("Pong-v5")
        );
    }
}
