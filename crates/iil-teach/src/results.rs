//! The small, versionable summary of an experiment (`iil-teach experiment --summary FILE`):
//! per run its learning curve, feedback rates and the test phase's distribution, and the
//! aggregate over the seeds (median and range, never a best seed). The MCAP logs hold
//! everything; this is what `docs/results.md` is written from.

use serde::Serialize;

use crate::session::{RunSummary, mean};

/// Quantiles and a histogram of a set of returns.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Distribution {
    /// How many values.
    pub n: usize,
    /// Their mean.
    pub mean: f64,
    /// Smallest, 5%, 25%, 50%, 75%, 95% quantile, largest (nearest rank).
    pub quantiles: [f64; 7],
    /// The fraction at or above the threshold.
    pub solved_fraction: f64,
    /// Ten equal bins from the smallest to the largest value: (lower edge, count).
    pub histogram: Vec<(f64, usize)>,
}

impl Distribution {
    /// The distribution of `values` against `threshold` (`None` if empty).
    pub fn of(values: &[f64], threshold: f64) -> Option<Self> {
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let quantile = |q: f64| sorted[((q * (n - 1) as f64).round() as usize).min(n - 1)];
        let (lo, hi) = (*sorted.first()?, *sorted.last()?);
        let width = (hi - lo) / 10.0;
        let mut histogram: Vec<(f64, usize)> =
            (0..10).map(|i| (lo + i as f64 * width, 0)).collect();
        for &v in &sorted {
            let bin = if width > 0.0 {
                (((v - lo) / width) as usize).min(9)
            } else {
                0
            };
            histogram[bin].1 += 1;
        }
        if width == 0.0 {
            histogram.truncate(1);
        }
        Some(Distribution {
            n,
            mean: mean(&sorted)?,
            quantiles: [0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0].map(quantile),
            solved_fraction: sorted.iter().filter(|&&v| v >= threshold).count() as f64 / n as f64,
            histogram,
        })
    }
}

/// One run of the experiment.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunResult {
    /// The run's name (its log is `<out>/<name>.mcap`).
    pub name: String,
    /// The first training episode (from 1) whose evaluation mean reached the threshold.
    pub solved_at: Option<u64>,
    /// Training steps up to and including that episode.
    pub solved_after_steps: Option<u64>,
    /// Random-policy transitions before training (TIPS).
    pub pretraining_steps: usize,
    /// The evaluation mean after each training episode (the learning curve).
    pub eval_means: Vec<f64>,
    /// The return of each training episode.
    pub training_returns: Vec<f64>,
    /// The feedback rate of each training episode.
    pub feedback_rates: Vec<f64>,
    /// Training steps in all.
    pub training_steps: u64,
    /// The test phase.
    pub test: Option<Distribution>,
}

/// The median and range of some per-run values.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// How many runs have a value.
    pub n: usize,
    /// Their median.
    pub median: Option<f64>,
    /// The smallest.
    pub min: Option<f64>,
    /// The largest.
    pub max: Option<f64>,
}

impl Spread {
    /// The spread of `values`.
    pub fn of(mut values: Vec<f64>) -> Self {
        values.sort_by(f64::total_cmp);
        let n = values.len();
        Spread {
            n,
            median: (n > 0).then(|| (values[(n - 1) / 2] + values[n / 2]) / 2.0),
            min: values.first().copied(),
            max: values.last().copied(),
        }
    }
}

/// An experiment: one config over several seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExperimentSummary {
    /// The config file.
    pub config: String,
    /// The env's solved threshold.
    pub threshold: f64,
    /// Every run, in seed order.
    pub runs: Vec<RunResult>,
    /// The solved-at episode over the runs that solved (`n` of `runs`).
    pub solved_at: Spread,
    /// Training steps to the solving episode, over the runs that solved.
    pub solved_after_steps: Spread,
    /// The last evaluation mean of every run.
    pub final_eval_mean: Spread,
    /// The test mean of every run.
    pub test_mean: Spread,
    /// The fraction of test episodes at or above the threshold, per run.
    pub test_solved_fraction: Spread,
}

impl ExperimentSummary {
    /// The summary of `runs` of `config`.
    pub fn new(config: &str, runs: &[RunSummary]) -> Self {
        let results: Vec<RunResult> = runs.iter().map(run_result).collect();
        let values = |f: &dyn Fn(&RunSummary) -> Option<f64>| {
            Spread::of(runs.iter().filter_map(f).collect())
        };
        ExperimentSummary {
            config: config.to_string(),
            threshold: runs.first().map_or(f64::NAN, |r| r.threshold),
            solved_at: values(&|r| r.solved_at.map(|e| e as f64)),
            solved_after_steps: values(&|r| r.solved_after_steps.map(|s| s as f64)),
            final_eval_mean: values(&RunSummary::final_eval_mean),
            test_mean: values(&RunSummary::test_mean),
            test_solved_fraction: values(&RunSummary::test_solved_fraction),
            runs: results,
        }
    }
}

fn run_result(r: &RunSummary) -> RunResult {
    RunResult {
        name: r.name.clone(),
        solved_at: r.solved_at,
        solved_after_steps: r.solved_after_steps,
        pretraining_steps: r.pretraining_steps,
        eval_means: r.training.iter().map(|t| t.eval_mean).collect(),
        training_returns: r.training.iter().map(|t| t.episode_return).collect(),
        feedback_rates: r.training.iter().map(|t| t.feedback_rate).collect(),
        training_steps: r.training.iter().map(|t| t.length).sum(),
        test: Distribution::of(&r.test_returns, r.threshold),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distribution_quantiles_and_histogram() {
        let values: Vec<f64> = (0..=100).map(f64::from).collect();
        let d = Distribution::of(&values, 90.0).unwrap();
        assert_eq!(d.quantiles, [0.0, 5.0, 25.0, 50.0, 75.0, 95.0, 100.0]);
        assert_eq!(d.histogram.len(), 10);
        assert_eq!(d.histogram.iter().map(|b| b.1).sum::<usize>(), 101);
        assert_eq!(d.histogram[9], (90.0, 11));
        assert!((d.solved_fraction - 11.0 / 101.0).abs() < 1e-12);
        let constant = Distribution::of(&[200.0; 5], 195.0).unwrap();
        assert_eq!(constant.histogram, vec![(200.0, 5)]);
        assert_eq!(constant.solved_fraction, 1.0);
        assert!(Distribution::of(&[], 1.0).is_none());
    }

    #[test]
    fn spread_is_the_median_and_range() {
        let s = Spread::of(vec![5.0, 1.0, 3.0, 10.0]);
        assert_eq!(
            (s.n, s.median, s.min, s.max),
            (4, Some(4.0), Some(1.0), Some(10.0))
        );
        assert_eq!(Spread::of(vec![]).median, None);
    }
}
