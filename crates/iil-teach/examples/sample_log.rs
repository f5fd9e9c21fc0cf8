//! Writes sample logs of a synthetic CartPole run, for readers outside Rust
//! (`tests/python/read_mcap.py`):
//!
//! ```text
//! cargo run -p iil-teach --example sample_log -- DIR
//! ```
//!
//! `DIR/complete.mcap` is a finished log (3 episodes of 120 steps with feedback events,
//! summaries, evaluations, two camera images and an attachment); `DIR/cut.mcap` is the same
//! file cut at 60% of its length, as a writer that died would leave it.

use std::path::PathBuf;

use anyhow::Context;
use iil_envs::Image;
use iil_teach::log::{ChunkPolicy, RunLog};

#[path = "../tests/common/mod.rs"]
mod common;

fn main() -> anyhow::Result<()> {
    let dir = PathBuf::from(std::env::args().nth(1).context("usage: sample_log DIR")?);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let complete = dir.join("complete.mcap");
    let mut log = RunLog::create(&complete, &common::info(), ChunkPolicy::default())?;
    let transitions = common::write_run(&mut log, 1, 3, 120, |_, _| {})?;
    let image = Image {
        height: 4,
        width: 4,
        rgb: (0..48).collect(),
    };
    let end = transitions.len() as u64 * common::DT_NS;
    log.camera(end, &image)?;
    log.camera(end + common::DT_NS, &image)?;
    log.finish()?;
    let bytes = std::fs::read(&complete)?;
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10])?;
    println!("{}\n{}", complete.display(), cut.display());
    Ok(())
}
