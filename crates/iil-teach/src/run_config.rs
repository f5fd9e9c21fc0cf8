//! A run's configuration (`data/experiments/*.toml`): the env and its options, the algorithm
//! and its core config (the preset with overrides), the teacher, the protocol's episode counts,
//! the seed and where the log goes. Unknown keys and bad values are errors naming the key.
//!
//! ```toml
//! env = "CartPole-v0"
//! episodes = 50
//! test_episodes = 3000
//! [algorithm]
//! name = "d-coach"            # d-coach | tips | hg-dagger | bc
//! config = { learner = { batch_size = 8 } }   # overrides of the env's preset (`presets`)
//! [teacher]
//! kind = "action_corrector"   # default: the algorithm's own kind
//! preset = "oracle"           # oracle | person
//! person = { error_rate = 0.2 }
//! ```
//!
//! Late feedback (`docs/algorithms.md`, "Late feedback"): `credit_delay = 10` learns each
//! correction at the step 10 steps before it arrived; `credit_window = 2` and `credit_kernel =
//! "triangular"` spread it over the 5 steps around that one (`credit::CreditKernel`).

use std::path::{Path, PathBuf};

use iil_envs::{EnvError, EnvSpec, Options};
use serde::{Deserialize, Serialize};

use crate::algorithm::{AlgorithmConfig, AlgorithmName};
use crate::configs;
use crate::contract::{ConfigError, LogError};
use crate::credit::CreditKernel;
use crate::log::NewLog;
use crate::person::PersonModel;
use crate::teacher::{TeacherConfig, TeacherKind};

/// The `[algorithm]` table: a name and overrides of its preset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "an algorithm table: { name = \"d-coach\" | \"tips\" | \"hg-dagger\" | \"bc\", config = { ... } }"
)]
pub struct AlgorithmChoice {
    /// The algorithm (default d-coach).
    #[serde(default = "default_algorithm")]
    pub name: AlgorithmName,
    /// Fields of the core config that replace the preset's (nested tables merge key by key).
    #[serde(default = "empty_object")]
    pub config: serde_json::Value,
}

fn default_algorithm() -> AlgorithmName {
    AlgorithmName::DCoach
}

fn empty_object() -> serde_json::Value {
    serde_json::Value::Object(Default::default())
}

impl Default for AlgorithmChoice {
    fn default() -> Self {
        AlgorithmChoice {
            name: default_algorithm(),
            config: empty_object(),
        }
    }
}

/// A run as a config file states it (every key optional; defaults: the README's run).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// The run's name (default `<env>-<algorithm>-<teacher>-<preset>-s<seed>`).
    pub name: Option<String>,
    /// The env id.
    pub env: String,
    /// The env's construction options.
    pub env_options: Options,
    /// Options that replace `env_options`' keys in the test phase only (a narrower
    /// initial-state interval, a fixed start: the analyses of thesis 5.2.4).
    pub test_env_options: Options,
    /// The algorithm.
    pub algorithm: AlgorithmChoice,
    /// The scripted teacher.
    pub teacher: TeacherConfig,
    /// Training episodes.
    pub episodes: usize,
    /// Evaluation episodes after each training episode.
    pub eval_episodes: usize,
    /// Episodes of the test phase (frozen policy).
    pub test_episodes: usize,
    /// Late-feedback credit: learn a correction at the step this many steps before it arrived
    /// (0: the thesis' behaviour; `docs/algorithms.md`, "Late feedback").
    pub credit_delay: usize,
    /// Late-feedback credit window: also learn the correction at the steps up to this many
    /// steps either side of the credited one (0: that step only).
    pub credit_window: usize,
    /// How the credit window weights its steps (`uniform` or `triangular`).
    pub credit_kernel: CreditKernel,
    /// The run's seed (agent, env, person).
    pub seed: u64,
    /// The directory of the run's log, `<out_dir>/<name>.mcap` (`<name>-1.mcap`, … when that
    /// file exists: a log never replaces a file, [`NewLog::create`]).
    pub out_dir: PathBuf,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            name: None,
            env: "CartPole-v0".into(),
            env_options: Options::new(),
            test_env_options: Options::new(),
            algorithm: AlgorithmChoice::default(),
            teacher: TeacherConfig::default(),
            episodes: 50,
            eval_episodes: 9,
            test_episodes: 100,
            credit_delay: 0,
            credit_window: 0,
            credit_kernel: CreditKernel::Uniform,
            seed: 0,
            out_dir: PathBuf::from("runs"),
        }
    }
}

/// A run with every default filled in and checked: what the loop runs and the log records.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResolvedRun {
    /// The run's name.
    pub name: String,
    /// The env id.
    pub env: String,
    /// The env's options.
    pub env_options: Options,
    /// The test phase's replacements of `env_options`' keys (empty: the same env).
    pub test_env_options: Options,
    /// The algorithm and its full core config.
    pub algorithm: AlgorithmConfig,
    /// The teacher's kind.
    pub teacher_kind: TeacherKind,
    /// The teacher (its `kind` filled in).
    pub teacher: TeacherConfig,
    /// The person model the teacher follows.
    pub person: PersonModel,
    /// Training episodes.
    pub episodes: usize,
    /// Evaluation episodes per training episode.
    pub eval_episodes: usize,
    /// Test episodes.
    pub test_episodes: usize,
    /// Late-feedback credit, in steps.
    pub credit_delay: usize,
    /// The half-width of the credit window, in steps.
    pub credit_window: usize,
    /// The credit window's kernel.
    pub credit_kernel: CreditKernel,
    /// The seed.
    pub seed: u64,
    /// The log's path: `<out_dir>/<name>.mcap` until [`ResolvedRun::create_log`] finds it
    /// taken.
    pub log_path: PathBuf,
}

impl RunConfig {
    /// Reads a TOML config file or, when there is no file at `path`, the shipped config of
    /// that name ([`configs`]: `cartpole_dcoach` is `data/experiments/cartpole_dcoach.toml`).
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        match std::fs::read_to_string(path) {
            Ok(text) => Self::from_toml(&text),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let text = path.to_str().and_then(configs::get).ok_or_else(|| {
                    let names = configs::names().join(", ");
                    let reason = format!("{}: {e}, nor a shipped config ({names})", path.display());
                    ConfigError::new("--config", reason)
                })?;
                Self::from_toml(text)
            }
            Err(e) => Err(ConfigError::new(
                "--config",
                format!("{}: {e}", path.display()),
            )),
        }
    }

    /// Parses a TOML config (toml's message names the key and its line).
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| {
            let message = e.message().to_string();
            let key = e
                .span()
                .and_then(|s| text.get(s))
                .map(|k| k.trim().to_string())
                .unwrap_or_else(|| "(file)".into());
            ConfigError::new(key, message)
        })
    }

    /// The runs of an experiment over `n` seeds: this config with the seeds `seed`,
    /// `seed + 1`, ...; a given name gets the suffix `-s<seed>`, so each run has its own log.
    pub fn seeds(&self, n: u64) -> Vec<RunConfig> {
        (0..n)
            .map(|i| {
                let mut c = self.clone();
                c.seed = self.seed + i;
                if let Some(name) = &self.name {
                    c.name = Some(format!("{name}-s{}", c.seed));
                }
                c
            })
            .collect()
    }

    /// Fills in the defaults (preset, teacher kind, name) and checks every value.
    pub fn resolve(&self) -> Result<ResolvedRun, ConfigError> {
        let limit = step_limit(&self.env, &self.env_options, "env_options")?;
        for (key, value) in [
            ("credit_delay", self.credit_delay),
            ("credit_window", self.credit_window),
        ] {
            if value >= limit {
                return Err(ConfigError::new(
                    key,
                    format!(
                        "{value} steps is not shorter than {}'s episodes ({limit} steps)",
                        self.env
                    ),
                ));
            }
        }
        if !self.test_env_options.is_empty() {
            let options = test_options(&self.env_options, &self.test_env_options);
            step_limit(&self.env, &options, "test_env_options")?;
        }
        let algorithm =
            AlgorithmConfig::resolve(self.algorithm.name, &self.env, &self.algorithm.config)?;
        let allowed = self.algorithm.name.teachers();
        let teacher_kind = self.teacher.kind.unwrap_or(allowed[0]);
        if !allowed.contains(&teacher_kind) {
            let names: Vec<&str> = allowed.iter().map(|k| k.name()).collect();
            return Err(ConfigError::new(
                "teacher.kind",
                format!(
                    "{} does not learn from a {teacher_kind}; use one of {names:?}",
                    self.algorithm.name
                ),
            ));
        }
        let person = self.teacher.person_model();
        person
            .validate()
            .map_err(|e| ConfigError::new(format!("teacher.person.{}", e.key), e.to_string()))?;
        for (key, value) in [
            ("episodes", self.episodes),
            ("eval_episodes", self.eval_episodes),
        ] {
            if value == 0 {
                return Err(ConfigError::new(key, "must be >= 1"));
            }
        }
        let name = self.name.clone().unwrap_or_else(|| {
            format!(
                "{}-{}-{}-{}-s{}",
                self.env,
                self.algorithm.name,
                teacher_kind,
                preset_name(&self.teacher),
                self.seed
            )
        });
        if name.is_empty() || name.contains(['/', '\\']) {
            return Err(ConfigError::new(
                "name",
                format!("{name:?} is not a file name"),
            ));
        }
        Ok(ResolvedRun {
            log_path: self.out_dir.join(format!("{name}.mcap")),
            name,
            env: self.env.clone(),
            env_options: self.env_options.clone(),
            test_env_options: self.test_env_options.clone(),
            algorithm,
            teacher_kind,
            teacher: TeacherConfig {
                kind: Some(teacher_kind),
                ..self.teacher.clone()
            },
            person,
            episodes: self.episodes,
            eval_episodes: self.eval_episodes,
            test_episodes: self.test_episodes,
            credit_delay: self.credit_delay,
            credit_window: self.credit_window,
            credit_kernel: self.credit_kernel,
            seed: self.seed,
        })
    }
}

impl ResolvedRun {
    /// Creates the run's log file ([`NewLog::create`]: `<name>-1.mcap`, … when `log_path`
    /// exists) and points `log_path` at it, so the run's records and summary name the file
    /// they are in.
    pub fn create_log(&mut self) -> Result<NewLog, LogError> {
        let log = NewLog::create(&self.log_path)?;
        self.log_path = log.path.clone();
        Ok(log)
    }

    /// The env options of the test phase: `env_options` with `test_env_options`' keys replaced.
    pub fn test_options(&self) -> Options {
        test_options(&self.env_options, &self.test_env_options)
    }
}

/// The spec of the env `id` under `options` (the env is not built); an unknown id is an error
/// about `env`, a bad option one about `options_key`.
fn env_spec(id: &str, options: &Options, options_key: &str) -> Result<EnvSpec, ConfigError> {
    iil_envs::spec(id, options).map_err(|e| {
        let key = match e {
            EnvError::UnknownId { .. } => "env",
            _ => options_key,
        };
        ConfigError::new(key, e.to_string())
    })
}

/// The step limit of `id` under `options`: a run's episodes must end, so `null` (no limit) is
/// refused.
fn step_limit(id: &str, options: &Options, options_key: &str) -> Result<usize, ConfigError> {
    env_spec(id, options, options_key)?
        .max_episode_steps
        .ok_or_else(|| {
            ConfigError::new(
                options_key,
                "`max_episode_steps` = null: a run's episodes must end; give a step limit",
            )
        })
}

/// `base` with `replaced`'s keys replaced: the env options of a test phase.
pub(crate) fn test_options(base: &Options, replaced: &Options) -> Options {
    let mut options = base.clone();
    options.extend(replaced.clone());
    options
}

/// The config name of the teacher's preset (`oracle`, `person`).
pub fn preset_name(teacher: &TeacherConfig) -> &'static str {
    match teacher.preset {
        crate::person::Preset::Oracle => "oracle",
        crate::person::Preset::Person => "person",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_the_readme_run() {
        let r = RunConfig::default().resolve().unwrap();
        assert_eq!(r.name, "CartPole-v0-d-coach-action_corrector-oracle-s0");
        assert_eq!(
            r.log_path,
            Path::new("runs/CartPole-v0-d-coach-action_corrector-oracle-s0.mcap")
        );
        assert_eq!((r.episodes, r.eval_episodes), (50, 9));
        assert_eq!(r.person, PersonModel::oracle());
        assert_eq!(r.algorithm.name(), AlgorithmName::DCoach);
    }

    #[test]
    fn unknown_keys_and_bad_values_are_errors_naming_the_key() {
        let e = RunConfig::from_toml("episodse = 3").unwrap_err();
        assert_eq!(e.key, "episodse");
        let e = RunConfig::from_toml("[teacher]\npreset = \"guru\"").unwrap_err();
        assert!(e.to_string().contains("guru"), "{e}");
        let e = RunConfig::from_toml("[teacher.person]\nerror_rate = 2.0")
            .unwrap()
            .resolve()
            .unwrap_err();
        assert_eq!(e.key, "teacher.person.error_rate");
        let e = RunConfig::from_toml("episodes = 0")
            .unwrap()
            .resolve()
            .unwrap_err();
        assert_eq!(e.key, "episodes");
        let e = RunConfig::from_toml("env = \"Pong-v5\"")
            .unwrap()
            .resolve()
            .unwrap_err();
        assert!(e.key == "env" && e.reason.contains("Pong-v5"), "{e}");
        let e = RunConfig::from_toml("env_options = { init_rnge = 0.01 }")
            .unwrap()
            .resolve()
            .unwrap_err();
        assert!(
            e.key == "env_options"
                && e.reason.contains("init_rnge")
                && e.reason.contains("init_range"),
            "{e}"
        );
    }

    #[test]
    fn an_env_without_a_step_limit_is_refused() {
        for key in ["env_options", "test_env_options"] {
            let mut c = RunConfig::default();
            let no_limit = Options::from_iter([(
                iil_envs::STEP_LIMIT_OPTION.to_string(),
                serde_json::Value::Null,
            )]);
            *if key == "env_options" {
                &mut c.env_options
            } else {
                &mut c.test_env_options
            } = no_limit;
            let e = c.resolve().unwrap_err();
            assert!(e.key == key && e.reason.contains("must end"), "{e}");
        }
    }

    #[test]
    fn the_credit_keys_parse_and_are_checked() {
        let c = RunConfig::from_toml(
            "credit_delay = 10\ncredit_window = 2\ncredit_kernel = \"triangular\"",
        )
        .unwrap()
        .resolve()
        .unwrap();
        assert_eq!(
            (c.credit_delay, c.credit_window, c.credit_kernel),
            (10, 2, CreditKernel::Triangular)
        );
        let e = RunConfig::from_toml("credit_kernel = \"gaussian\"").unwrap_err();
        assert!(
            e.to_string().contains("credit_kernel") && e.to_string().contains("gaussian"),
            "{e}"
        );
        let e = RunConfig::from_toml("credit_window = -1").unwrap_err();
        assert!(e.to_string().contains("-1"), "{e}");
        for key in ["credit_delay", "credit_window"] {
            let e = RunConfig::from_toml(&format!("{key} = 200"))
                .unwrap()
                .resolve()
                .unwrap_err();
            assert!(e.key == key && e.reason.contains("200"), "{e}");
        }
    }

    #[test]
    fn the_teacher_must_suit_the_algorithm() {
        let c = RunConfig::from_toml("[algorithm]\nname = \"tips\"").unwrap();
        assert_eq!(
            c.resolve().unwrap().teacher_kind,
            TeacherKind::StateCorrector
        );
        let c = RunConfig::from_toml(
            "[algorithm]\nname = \"tips\"\n[teacher]\nkind = \"action_corrector\"",
        )
        .unwrap();
        assert_eq!(c.resolve().unwrap_err().key, "teacher.kind");
    }

    #[test]
    fn seeds_count_up_and_suffix_a_given_name() {
        let base = RunConfig {
            seed: 5,
            ..RunConfig::default()
        };
        let runs = base.seeds(3);
        let seeds: Vec<u64> = runs.iter().map(|c| c.seed).collect();
        assert_eq!(seeds, [5, 6, 7]);
        assert!(runs.iter().all(|c| c.name.is_none()));
        let named = RunConfig {
            name: Some("exp".into()),
            ..base
        };
        let names: Vec<String> = named.seeds(2).into_iter().filter_map(|c| c.name).collect();
        assert_eq!(names, ["exp-s5", "exp-s6"]);
    }

    #[test]
    fn the_test_phase_runs_under_its_own_env_options() {
        // A fixed start in the test phase only: every test episode is the same episode, while
        // the default reset interval gives different ones.
        let test_returns = |options: &str| {
            let c = RunConfig::from_toml(&format!(
                "episodes = 1\neval_episodes = 1\ntest_episodes = 4\n{options}"
            ))
            .unwrap();
            let run = c.resolve().unwrap();
            let path = run.log_path.clone();
            let session = crate::session::Session::scripted(run, std::io::sink(), &path).unwrap();
            session.run().unwrap().0.test_returns
        };
        let fixed = test_returns("test_env_options = { initial_state = [0.0, 0.0, 0.1, 0.0] }");
        assert!(fixed.iter().all(|&r| r == fixed[0]), "{fixed:?}");
        let random = test_returns("");
        assert!(random.iter().any(|&r| r != random[0]), "{random:?}");
        let bad = RunConfig::from_toml("test_env_options = { init_rnge = 0.01 }").unwrap();
        let e = bad.resolve().unwrap_err();
        assert_eq!(e.key, "test_env_options");
        assert!(e.reason.contains("init_rnge"), "{e}");
    }

    #[test]
    fn the_experiment_configs_resolve() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/experiments");
        let mut n = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let c = RunConfig::load(&path).unwrap();
            c.resolve()
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            n += 1;
        }
        assert!(n >= 2);
    }
}
