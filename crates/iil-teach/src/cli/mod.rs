//! The commands: `run` and `experiment` (a config from a file, or a shipped one listed by
//! `configs`, and flags, then the loop), `serve` and `teacher`, the clients of a person (`tui`
//! and `web`), and `render` (a video of a logged episode).

mod configs;
mod experiment;
mod foxglove;
mod render;
mod run;
mod serve;
mod tui;
mod video;
mod web;

pub use configs::list_configs;
pub use experiment::{ExperimentArgs, experiment};
pub use render::{RenderArgs, render};
pub use run::{RunArgs, RunCommand, run};
pub use serve::{ServeArgs, TeacherArgs, serve, teacher};
pub use tui::{TuiArgs, tui};
pub use web::{WebArgs, web};

use std::{fs::File, io::BufWriter, path::Path};

use anyhow::Context;
use iil_teach::log::RunLog;
use iil_teach::run_config::ResolvedRun;
use iil_teach::session::Session;

/// A session of `run` writing its log to a new file at `run.log_path` (the directory is
/// created; if the file exists, the log goes to a free `<name>-N.mcap`, said on stderr).
fn session(mut run: ResolvedRun) -> anyhow::Result<Session<RunLog<BufWriter<File>>>> {
    let log = run.create_log().context("creating the run's log")?;
    if let Some(note) = log.note() {
        eprintln!("iil-teach: {note}");
    }
    log.start(|file, path| {
        Session::scripted(run, BufWriter::new(file), path)
            .with_context(|| format!("starting the run logged to {}", path.display()))
    })
}

/// `value` with one decimal, or `-`.
fn opt(value: Option<f64>) -> String {
    value.map_or("-".into(), |v| format!("{v:.1}"))
}

/// The display form of a path.
fn shown(path: &Path) -> String {
    path.display().to_string()
}
