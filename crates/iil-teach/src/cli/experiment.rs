//! `iil-teach experiment`: one config, several seeds in parallel, one log per run, a summary.

use std::io::Write;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, bail};
use clap::Args;
use iil_teach::run_config::{ResolvedRun, RunConfig};
use iil_teach::session::RunSummary;

use super::{RunArgs, opt, session, shown};

/// The options of `experiment`.
#[derive(Args, Clone, Debug)]
pub struct ExperimentArgs {
    /// The experiment's config (`data/experiments/*.toml`).
    #[arg(value_name = "CONFIG")]
    pub config: PathBuf,
    /// Runs, with seeds SEED, SEED + 1, ... (SEED from the config or --seed).
    #[arg(long, default_value_t = 6)]
    pub seeds: u64,
    /// Runs at once (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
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
    write_summary(&summaries, out)?;
    Ok(summaries)
}

/// The median of sorted `values`.
fn median(values: &[f64]) -> Option<f64> {
    let n = values.len();
    (n > 0).then(|| (values[(n - 1) / 2] + values[n / 2]) / 2.0)
}

fn write_summary(runs: &[RunSummary], out: &mut dyn Write) -> std::io::Result<()> {
    let mut solved: Vec<f64> = runs
        .iter()
        .filter_map(|r| r.solved_at)
        .map(|e| e as f64)
        .collect();
    solved.sort_by(f64::total_cmp);
    writeln!(out)?;
    writeln!(
        out,
        "solved            {} of {} runs",
        solved.len(),
        runs.len()
    )?;
    let spread = match (solved.first(), solved.last()) {
        (Some(lo), Some(hi)) => format!("{lo}–{hi}"),
        _ => "-".into(),
    };
    writeln!(
        out,
        "solved at median  {} (range {spread})",
        opt(median(&solved))
    )?;
    let mut tests: Vec<f64> = runs.iter().filter_map(RunSummary::test_mean).collect();
    tests.sort_by(f64::total_cmp);
    writeln!(out, "test mean median  {}", opt(median(&tests)))
}
