//! The `run` and `experiment` commands: a config from a file and flags, then the loop.

mod experiment;
mod run;
mod serve;
mod tui;

pub use experiment::{ExperimentArgs, experiment};
pub use run::{RunArgs, run};
pub use serve::{ServeArgs, TeacherArgs, serve, teacher};
pub use tui::{TuiArgs, tui};

use std::{fs::File, io::BufWriter, path::Path};

use anyhow::Context;
use iil_teach::run_config::ResolvedRun;
use iil_teach::session::Session;

/// A session of `run` writing its log to `run.log_path` (the directory is created).
fn session(run: ResolvedRun) -> anyhow::Result<Session<BufWriter<File>>> {
    let path = run.log_path.clone();
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let file = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
    Session::scripted(run, BufWriter::new(file), &path)
        .with_context(|| format!("starting the run logged to {}", path.display()))
}

/// `value` with one decimal, or `-`.
fn opt(value: Option<f64>) -> String {
    value.map_or("-".into(), |v| format!("{v:.1}"))
}

/// The display form of a path.
fn shown(path: &Path) -> String {
    path.display().to_string()
}
