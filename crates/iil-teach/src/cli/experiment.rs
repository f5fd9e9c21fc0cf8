//! `iil-teach experiment`: one config, several seeds in parallel, one log per run, a summary.

use std::io::Write;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, bail};
use clap::Args;
use iil_teach::results::{ExperimentSummary, Spread};
use iil_teach::run_config::{ResolvedRun, RunConfig};
use iil_teach::session::RunSummary;

use super::{RunArgs, opt, session, shown};

/// The options of `experiment`.
#[derive(Args, Clone, Debug)]
pub struct ExperimentArgs {
    /// The experiment's config: a TOML file, or the name of a shipped config (`iil-teach
    /// configs`, e.g. cartpole_dcoach); a file that exists wins.
    #[arg(value_name = "CONFIG")]
    pub config: PathBuf,
    /// Runs, with seeds SEED, SEED + 1, ... (SEED from the config or --seed).
    #[arg(long, default_value_t = 6)]
    pub seeds: u64,
    /// Runs at once (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Also write the experiment's summary (per run: learning curve, feedback rates, test
    /// distribution; over the runs: median and range) to this JSON file.
    #[arg(long, value_name = "FILE")]
    pub summary: Option<PathBuf>,
    /// Overrides of the config's keys, as for `run`.
    #[command(flatten)]
    pub run: RunArgs,
}

/// Runs every seed; prints one line per finished run and the summary.
pub fn experiment(
    args: &ExperimentArgs,
    out: &mut (dyn Write + Send),
) -> anyhow::Result<Vec<RunSummary>> {
    if args.run.config.is_some() {
        bail!("give the config as the CONFIG argument, not --config");
    }
    if args.seeds == 0 {
        bail!("--seeds must be >= 1");
    }
    let base = RunArgs {
        config: Some(args.config.clone()),
        ..args.run.clone()
    }
    .config()?;
    let runs: Vec<ResolvedRun> = base
        .seeds(args.seeds)
        .iter()
        .map(RunConfig::resolve)
        .collect::<Result<_, _>>()?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = args.jobs.unwrap_or(cores).clamp(1, runs.len());
    writeln!(
        out,
        "{} runs of {} on {jobs} threads",
        runs.len(),
        shown(&args.config)
    )?;
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<anyhow::Result<RunSummary>>>> =
        Mutex::new((0..runs.len()).map(|_| None).collect());
    let out = Mutex::new(out);
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                loop {
                    let index = next.fetch_add(1, Ordering::Relaxed);
                    let Some(run) = runs.get(index) else { break };
                    let name = run.name.clone();
                    let result = session(run.clone())
                        .and_then(|s| s.run().map(|(summary, _)| summary).map_err(Into::into))
                        .with_context(|| format!("run {name}"));
                    if let (Ok(s), Ok(mut out)) = (&result, out.lock()) {
                        let _ = writeln!(
                            out,
                            "seed {:>3}: solved at {:>4}, final eval {:>6}, test {:>6}  {}",
                            run.seed,
                            s.solved_at.map_or("-".into(), |e| e.to_string()),
                            opt(s.final_eval_mean()),
                            opt(s.test_mean()),
                            shown(&s.log_path)
                        );
                    }
                    if let Ok(mut results) = results.lock() {
                        results[index] = Some(result);
                    }
                }
            });
        }
    });
    let summaries: Vec<RunSummary> = results
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a run panicked"))?
        .into_iter()
        .flatten()
        .collect::<anyhow::Result<_>>()?;
    let out = out
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a run panicked"))?;
    let summary = ExperimentSummary::new(&shown(&args.config), &summaries);
    write_summary(&summary, out)?;
    if let Some(path) = &args.summary {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        let file =
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        serde_json::to_writer_pretty(std::io::BufWriter::new(file), &summary)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(summaries)
}

fn write_summary(s: &ExperimentSummary, out: &mut dyn Write) -> std::io::Result<()> {
    let num = |v: f64| match v.fract() {
        0.0 => format!("{v}"),
        _ => format!("{v:.1}"),
    };
    let range = |x: &Spread| match (x.min, x.max) {
        (Some(lo), Some(hi)) => format!("{}–{}", num(lo), num(hi)),
        _ => "-".into(),
    };
    writeln!(out)?;
    writeln!(
        out,
        "solved            {} of {} runs",
        s.solved_at.n,
        s.runs.len()
    )?;
    writeln!(
        out,
        "solved at median  {} (range {})",
        opt(s.solved_at.median),
        range(&s.solved_at)
    )?;
    writeln!(
        out,
        "final eval mean   median {} (range {})",
        opt(s.final_eval_mean.median),
        range(&s.final_eval_mean)
    )?;
    writeln!(
        out,
        "test mean median  {} (range {})",
        opt(s.test_mean.median),
        range(&s.test_mean)
    )
}
