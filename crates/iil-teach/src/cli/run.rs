//! `iil-teach run`: one teaching run in-process with a scripted teacher.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use iil_envs::Options;
use iil_teach::algorithm::AlgorithmName;
use iil_teach::contract::{Observer, Requests, RunError, SessionEvent};
use iil_teach::credit::CreditKernel;
use iil_teach::person::Preset;
use iil_teach::records::{Phase, TrainingRecord};
use iil_teach::run_config::{RunConfig, preset_name};
use iil_teach::session::RunSummary;
use iil_teach::teacher::TeacherKind;
use indicatif::{ProgressBar, ProgressStyle};

use super::{opt, session, shown};

/// The options of `run` (and of `experiment`): a config file, then flags that override it.
#[derive(Args, Clone, Debug, Default)]
pub struct RunArgs {
    /// A TOML run config: a file, or the name of a shipped config (`iil-teach configs`: each
    /// `data/experiments/<name>.toml`, e.g. cartpole_dcoach); a file that exists wins. Flags
    /// override its keys.
    #[arg(long, value_name = "FILE|NAME")]
    pub config: Option<PathBuf>,
    /// The env id (default CartPole-v0).
    #[arg(long)]
    pub env: Option<String>,
    /// The algorithm: d-coach, tips, hg-dagger or bc (default d-coach).
    #[arg(long, value_parser = parse_algorithm)]
    pub algo: Option<AlgorithmName>,
    /// The scripted teacher: action_corrector, naive_keyboard, state_corrector, intervener or
    /// direct_controller (default: the kind the algorithm learns from).
    #[arg(long, value_parser = parse_teacher)]
    pub teacher: Option<TeacherKind>,
    /// The person-model preset: oracle or person (default oracle).
    #[arg(long, value_parser = parse_preset)]
    pub preset: Option<Preset>,
    /// Training episodes (default 50).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Evaluation episodes after each training episode (default 9).
    #[arg(long)]
    pub eval_episodes: Option<usize>,
    /// Test-phase episodes with the frozen policy (default 100).
    #[arg(long)]
    pub test_episodes: Option<usize>,
    /// Late-feedback credit: learn each correction at the step this many steps before it
    /// arrived (default 0; the `person` preset reacts 10 steps late).
    #[arg(long, value_name = "STEPS")]
    pub credit_delay: Option<usize>,
    /// Late-feedback credit window: also learn each correction at the steps up to this many
    /// steps either side of the credited one (default 0).
    #[arg(long, value_name = "STEPS")]
    pub credit_window: Option<usize>,
    /// How the credit window weights its steps: uniform (each learned once) or triangular
    /// (the centre w + 1 times, one fewer per step away; default uniform).
    #[arg(long, value_parser = parse_kernel)]
    pub credit_kernel: Option<CreditKernel>,
    /// The person model's error rate ε, overriding the preset's (`teacher.person.error_rate`).
    #[arg(long, value_name = "P")]
    pub error_rate: Option<f64>,
    /// The person model's reaction delay in steps, overriding the preset's
    /// (`teacher.person.delay`).
    #[arg(long, value_name = "STEPS")]
    pub delay: Option<usize>,
    /// Env options of the test phase only, a JSON object replacing keys of `env_options`
    /// (`test_env_options`), e.g. '{"init_range": 0.01}'.
    #[arg(long, value_name = "JSON", value_parser = parse_options)]
    pub test_env_options: Option<Options>,
    /// The run's seed (default 0).
    #[arg(long)]
    pub seed: Option<u64>,
    /// The directory of the log, written as `<OUT>/<name>.mcap` (default runs). An existing
    /// file is never replaced: the log then goes to `<name>-1.mcap` (`-2`, …), and a line on
    /// stderr says so.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// The run's name (default `<env>-<algorithm>-<teacher>-<preset>-s<seed>`).
    #[arg(long)]
    pub name: Option<String>,
}

/// The options of `run`: the run's, and how its evaluations run.
#[derive(Args, Clone, Debug, Default)]
pub struct RunCommand {
    #[command(flatten)]
    pub run: RunArgs,
    /// Runs the evaluation and test episodes one after another even where the env runs them
    /// as batches (the log is the same, byte for byte): the path the batches replace, kept for
    /// the side-by-side benchmark `benchmarks/runs_per_cpu.py`.
    #[arg(long, hide = true)]
    pub serial_eval: bool,
}

fn parse_algorithm(s: &str) -> Result<AlgorithmName, String> {
    let all = AlgorithmName::ALL.iter().copied();
    all.clone().find(|a| a.name() == s).ok_or_else(|| {
        let names: Vec<&str> = all.map(AlgorithmName::name).collect();
        format!("unknown algorithm {s:?}; one of {}", names.join(", "))
    })
}

fn parse_teacher(s: &str) -> Result<TeacherKind, String> {
    let names: Vec<&str> = TeacherKind::ALL.iter().map(|k| k.name()).collect();
    TeacherKind::ALL
        .into_iter()
        .find(|k| k.name() == s)
        .ok_or_else(|| format!("unknown teacher {s:?}; one of {}", names.join(", ")))
}

fn parse_kernel(s: &str) -> Result<CreditKernel, String> {
    CreditKernel::try_from(s.to_string())
}

fn parse_options(s: &str) -> Result<Options, String> {
    serde_json::from_str(s).map_err(|e| format!("{s:?} is not a JSON object: {e}"))
}

fn parse_preset(s: &str) -> Result<Preset, String> {
    match s {
        "oracle" => Ok(Preset::Oracle),
        "person" => Ok(Preset::Person),
        _ => Err(format!("unknown preset {s:?}; one of oracle, person")),
    }
}

impl RunArgs {
    /// The config file (or the defaults) with the flags applied.
    pub fn config(&self) -> anyhow::Result<RunConfig> {
        let mut c = match &self.config {
            Some(path) => {
                RunConfig::load(path).with_context(|| format!("reading {}", path.display()))?
            }
            None => RunConfig::default(),
        };
        if let Some(env) = &self.env {
            c.env.clone_from(env);
        }
        if let Some(algo) = self.algo {
            if algo != c.algorithm.name {
                c.algorithm.config = serde_json::json!({});
                c.teacher.kind = None;
            }
            c.algorithm.name = algo;
        }
        if let Some(teacher) = self.teacher {
            c.teacher.kind = Some(teacher);
        }
        if let Some(preset) = self.preset {
            c.teacher.preset = preset;
        }
        if self.error_rate.is_some() {
            c.teacher.person.error_rate = self.error_rate;
        }
        if self.delay.is_some() {
            c.teacher.person.delay = self.delay;
        }
        if let Some(options) = &self.test_env_options {
            c.test_env_options.clone_from(options);
        }
        c.episodes = self.episodes.unwrap_or(c.episodes);
        c.eval_episodes = self.eval_episodes.unwrap_or(c.eval_episodes);
        c.test_episodes = self.test_episodes.unwrap_or(c.test_episodes);
        c.seed = self.seed.unwrap_or(c.seed);
        c.credit_delay = self.credit_delay.unwrap_or(c.credit_delay);
        c.credit_window = self.credit_window.unwrap_or(c.credit_window);
        c.credit_kernel = self.credit_kernel.unwrap_or(c.credit_kernel);
        if let Some(out) = &self.out {
            c.out_dir.clone_from(out);
        }
        if self.name.is_some() {
            c.name.clone_from(&self.name);
        }
        Ok(c)
    }
}

/// Runs one session, printing a line per training episode and a summary table on stdout.
pub fn run(args: &RunCommand) -> anyhow::Result<RunSummary> {
    let run = args.run.config()?.resolve()?;
    let mut out = std::io::stdout();
    writeln!(
        out,
        "{}: {} on {} taught by {} ({} preset), seed {}",
        run.name,
        run.algorithm.name(),
        run.env,
        run.teacher_kind,
        preset_name(&run.teacher),
        run.seed
    )?;
    let progress = EpisodeLines::new(run.episodes + run.test_episodes, std::io::stdout())?;
    let mut session = session(run)?;
    if args.serial_eval {
        session.evaluate_serially();
    }
    session.observe(Box::new(progress));
    session.pretrain()?;
    writeln!(
        out,
        "{:>7} {:>8} {:>8} {:>10} {:>9}",
        "episode", "return", "feedback", "eval mean", "updates"
    )?;
    let (episodes, tests) = {
        let run = session.run_config();
        (run.episodes, run.test_episodes)
    };
    for _ in 0..episodes {
        session.train_episode()?;
    }
    for _ in 0..tests {
        session.test_episode()?;
    }
    let (summary, _) = session.finish()?;
    write_summary(&summary, &mut out)?;
    Ok(summary)
}

/// The run's progress as an observer: a bar over the training and test episodes (on stderr,
/// when it is a terminal) and a line per training episode on `out`.
struct EpisodeLines<W> {
    bar: ProgressBar,
    out: W,
}

impl<W: Write + Send> EpisodeLines<W> {
    fn new(episodes: usize, out: W) -> anyhow::Result<Self> {
        let bar = ProgressBar::new(episodes as u64);
        bar.set_style(
            ProgressStyle::with_template("{msg:>9} [{bar:30}] {pos}/{len} episodes, {elapsed}")
                .map_err(anyhow::Error::msg)?
                .progress_chars("=> "),
        );
        bar.set_message("pretrain");
        Ok(EpisodeLines { bar, out })
    }

    fn line(&mut self, r: &TrainingRecord) -> std::io::Result<()> {
        let out = &mut self.out;
        self.bar.suspend(|| {
            writeln!(
                out,
                "{:>7} {:>8.1} {:>7.1}% {:>10.1} {:>9}{}",
                r.episode,
                r.episode_return,
                100.0 * r.feedback_rate,
                r.eval_mean,
                r.policy_updates,
                if r.numerical_trouble > 0 {
                    "  (non-finite loss: last good weights restored)"
                } else {
                    ""
                }
            )
        })
    }
}

impl<W: Write + Send> Observer for EpisodeLines<W> {
    fn notify(&mut self, _now_ns: u64, event: &SessionEvent<'_>) -> Result<Requests, RunError> {
        match event {
            SessionEvent::Step { at, .. } if at.step == 0 => {
                self.bar.set_message(at.phase.name());
            }
            SessionEvent::Trained(record) => {
                self.line(record).map_err(|source| RunError::Output {
                    what: "the episode lines",
                    source,
                })?;
                self.bar.inc(1);
            }
            SessionEvent::EpisodeEnd { summary, .. } if summary.phase == Phase::Test => {
                self.bar.inc(1);
            }
            SessionEvent::Finished { .. } => self.bar.finish_and_clear(),
            _ => {}
        }
        Ok(Requests::default())
    }
}

fn write_summary(s: &RunSummary, out: &mut dyn Write) -> std::io::Result<()> {
    let solved = match (s.solved_at, s.solved_after_steps) {
        (Some(e), Some(steps)) => format!("episode {e} ({steps} training steps)"),
        _ => format!("not solved (threshold {})", s.threshold),
    };
    writeln!(out)?;
    writeln!(out, "{:<16} {solved}", "solved at")?;
    writeln!(
        out,
        "{:<16} {}",
        "final eval mean",
        opt(s.final_eval_mean())
    )?;
    let test = match s.test_solved_fraction() {
        Some(f) => format!(
            "{} over {} episodes, {:.1}% ≥ {}",
            opt(s.test_mean()),
            s.test_returns.len(),
            100.0 * f,
            s.threshold
        ),
        None => "- (no test episodes)".into(),
    };
    writeln!(out, "{:<16} {test}", "test mean")?;
    writeln!(out, "{:<16} {}", "log", shown(&s.log_path))
}
