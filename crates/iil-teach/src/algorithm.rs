//! Which algorithm a run teaches, with its core config: the preset for the env ([`presets`],
//! `docs/algorithms.md`, "Presets") with the config file's overrides merged in.

use std::fmt;

use iil_core::{
    Agent, Algorithm, BcConfig, DCoachConfig, FeedbackKind, HgDaggerConfig, TipsConfig,
};
use iil_envs::Env;
use serde::{Deserialize, Serialize};

use crate::contract::ConfigError;
use crate::convert::{EnvFeatures, action_space};
use crate::presets;
use crate::teacher::TeacherKind;

/// Declares the algorithms a run can teach, one line each: the variant (with its doc), the
/// iil-core config type (an [`Algorithm`]: the feedback it learns from, the agent it builds),
/// the name in run configs and logs, and the [`presets`] function giving its config per env.
/// Everything else about an algorithm here follows from that line.
macro_rules! algorithms {
    ($($(#[$doc:meta])* $variant:ident($config:ty) = $name:literal, $preset:path;)+) => {
        /// The algorithms the loop can teach.
        #[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
        pub enum AlgorithmName {
            $($(#[$doc])* #[serde(rename = $name)] $variant,)+
        }

        impl AlgorithmName {
            /// Every algorithm.
            pub const ALL: &'static [AlgorithmName] = &[$(AlgorithmName::$variant),+];

            /// The config / CLI name.
            pub fn name(self) -> &'static str {
                match self {
                    $(AlgorithmName::$variant => $name,)+
                }
            }

            /// The feedback this algorithm learns from, as iil-core declares it.
            pub fn feedback(self) -> FeedbackKind {
                match self {
                    $(AlgorithmName::$variant => <$config as Algorithm>::FEEDBACK,)+
                }
            }
        }

        /// An algorithm with its full core config (what the `iil.config` record stores).
        /// Built once per run, so the variants' different sizes do not matter.
        #[allow(clippy::large_enum_variant)]
        #[derive(Clone, Debug, PartialEq, Serialize)]
        #[serde(tag = "name", content = "config")]
        pub enum AlgorithmConfig {
            $($(#[$doc])* #[serde(rename = $name)] $variant($config),)+
        }

        impl AlgorithmConfig {
            /// `name`'s preset for `env_id` with `overrides` (a JSON object of the config's
            /// fields, merged key by key) applied; unknown keys and bad values are errors
            /// naming the key.
            pub fn resolve(
                name: AlgorithmName,
                env_id: &str,
                overrides: &serde_json::Value,
            ) -> Result<Self, ConfigError> {
                Ok(match name {
                    $(AlgorithmName::$variant => {
                        AlgorithmConfig::$variant(merged($preset(env_id)?, overrides)?)
                    })+
                })
            }

            /// Which algorithm this is.
            pub fn name(&self) -> AlgorithmName {
                match self {
                    $(AlgorithmConfig::$variant(_) => AlgorithmName::$variant,)+
                }
            }

            /// A fresh agent for `env`; `seed` seeds its PRNG. An algorithm correcting in
            /// state space gets the env's φ.
            pub fn build(&self, env: &dyn Env, seed: u64) -> Result<Box<dyn Agent>, ConfigError> {
                let spec = env.spec();
                let space = action_space(spec.id, &spec.action_space)
                    .map_err(|e| ConfigError::new("env", e.to_string()))?;
                let obs = spec.observation_space.flat_dim();
                let features = || -> Box<dyn iil_core::tips::StateFeatures> {
                    Box::new(EnvFeatures::new(env))
                };
                let agent = match self {
                    $(AlgorithmConfig::$variant(c) => c.clone().agent(obs, space, features, seed),)+
                };
                agent.map_err(|e| ConfigError::new("algorithm.config", e.to_string()))
            }
        }
    };
}

algorithms! {
    /// D-COACH (thesis Table 3.1).
    DCoach(DCoachConfig) = "d-coach", presets::dcoach;
    /// TIPS (thesis Table 4.1).
    Tips(TipsConfig) = "tips", presets::tips;
    /// HG-DAgger.
    HgDagger(HgDaggerConfig) = "hg-dagger", presets::hg_dagger;
    /// Behavioural cloning.
    Bc(BcConfig) = "bc", presets::bc;
}

impl AlgorithmName {
    /// The teacher kinds that give the feedback this algorithm learns from; the first is the
    /// default.
    pub fn teachers(self) -> Vec<TeacherKind> {
        let kinds = TeacherKind::ALL.into_iter();
        kinds.filter(|t| t.feedback() == self.feedback()).collect()
    }
}

impl fmt::Display for AlgorithmName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// `base` with `overrides` merged in: objects key by key, everything else replaced; an object
/// whose `kind` differs from the base's replaces it whole (another variant of an enum).
fn merged<T: Serialize + serde::de::DeserializeOwned>(
    base: T,
    overrides: &serde_json::Value,
) -> Result<T, ConfigError> {
    let mut value = serde_json::to_value(base)
        .map_err(|e| ConfigError::new("algorithm.config", e.to_string()))?;
    merge(&mut value, overrides);
    serde_json::from_value(value).map_err(|e| ConfigError::new("algorithm.config", e.to_string()))
}

fn merge(base: &mut serde_json::Value, overrides: &serde_json::Value) {
    use serde_json::Value::Object;
    match (base, overrides) {
        (Object(b), Object(o))
            if b.get("kind")
                .is_none_or(|k| o.get("kind").is_none_or(|ok| ok == k)) =>
        {
            for (key, value) in o {
                match b.get_mut(key) {
                    Some(slot) => merge(slot, value),
                    None => {
                        b.insert(key.clone(), value.clone());
                    }
                }
            }
        }
        (slot, value) => *slot = value.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn overrides_merge_into_the_preset() {
        let c = AlgorithmConfig::resolve(
            AlgorithmName::DCoach,
            "CartPole-v0",
            &json!({"learner": {"batch_size": 4, "policy": {"hidden": [8]}}}),
        )
        .unwrap();
        let AlgorithmConfig::DCoach(c) = c else {
            panic!()
        };
        assert_eq!(c.learner.batch_size, 4);
        assert_eq!(c.learner.policy.hidden, vec![8]);
        assert_eq!(
            c.learner.buffer_capacity,
            presets::dcoach("CartPole-v0")
                .unwrap()
                .learner
                .buffer_capacity
        );
    }

    #[test]
    fn unknown_keys_and_bad_values_name_the_key() {
        let e = AlgorithmConfig::resolve(
            AlgorithmName::DCoach,
            "CartPole-v0",
            &json!({"learner": {"batchsize": 4}}),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("batchsize"), "{e}");
        let e = AlgorithmConfig::resolve(
            AlgorithmName::Tips,
            "CartPole-v0",
            &json!({"error_constant": "big"}),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("algorithm.config") && e.contains("big"), "{e}");
    }

    #[test]
    fn another_enum_variant_replaces_the_whole_object() {
        let mut base = json!({"encoder": {"kind": "sampling", "candidates": 3}});
        merge(&mut base, &json!({"encoder": {"kind": "qp", "steps": 2}}));
        assert_eq!(base, json!({"encoder": {"kind": "qp", "steps": 2}}));
    }
}
