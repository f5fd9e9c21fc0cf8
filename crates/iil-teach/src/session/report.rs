//! What a run reports: its summary (the training records are `records::TrainingRecord`).

use std::path::PathBuf;

use serde::Serialize;

use crate::records::TrainingRecord;

/// A finished run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunSummary {
    /// The run's name.
    pub name: String,
    /// Where its log is.
    pub log_path: PathBuf,
    /// The env's solved threshold.
    pub threshold: f64,
    /// Random-policy transitions of the pre-training stage.
    pub pretraining_steps: usize,
    /// Every training episode.
    pub training: Vec<TrainingRecord>,
    /// The first training episode (from 1) whose evaluation mean reached the threshold.
    pub solved_at: Option<u64>,
    /// Training steps up to and including the solving episode.
    pub solved_after_steps: Option<u64>,
    /// The returns of the test phase.
    pub test_returns: Vec<f64>,
}

impl RunSummary {
    /// The last evaluation mean.
    pub fn final_eval_mean(&self) -> Option<f64> {
        self.training.last().map(|r| r.eval_mean)
    }

    /// The test phase's mean return.
    pub fn test_mean(&self) -> Option<f64> {
        mean(&self.test_returns)
    }

    /// The fraction of test episodes at or above the threshold.
    pub fn test_solved_fraction(&self) -> Option<f64> {
        let n = self.test_returns.len();
        (n > 0).then(|| {
            self.test_returns
                .iter()
                .filter(|&&r| r >= self.threshold)
                .count() as f64
                / n as f64
        })
    }
}

/// The mean of `values` (`None` if empty).
pub fn mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}
