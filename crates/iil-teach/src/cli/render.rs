//! `iil-teach render`: a video of one logged episode, replayed from the log
//! (`iil_teach::replay`) and encoded here (`video`).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::Args;
use iil_teach::records::Phase;
use iil_teach::replay::{Choice, Replay};
use indicatif::{ProgressBar, ProgressStyle};

use super::foxglove::Frames;
use super::shown;
use super::video::{Format, encoder};

/// The options of `render`.
#[derive(Args, Clone, Debug)]
pub struct RenderArgs {
    /// The run's log (`iil-teach run` writes `runs/<name>.mcap`).
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
    /// The episode: its index within the phase, the log's `episode` (from 0; default the
    /// phase's last finished episode).
    #[arg(long, value_name = "N")]
    pub episode: Option<u64>,
    /// The episode's phase: train, eval, test or pretrain (default train).
    #[arg(long, value_parser = Phase::from_name, conflicts_with = "solved")]
    pub phase: Option<Phase>,
    /// The training episode at which the run was solved: the first whose evaluation reached
    /// the env's threshold.
    #[arg(long, conflicts_with = "episode")]
    pub solved: bool,
    /// The video to write, by its extension: .mp4 (through ffmpeg, which must be on PATH),
    /// .gif or .webp (animated, lossless; both without any other program).
    #[arg(
        short = 'o',
        long = "output",
        value_name = "FILE",
        required_unless_present = "mcap"
    )]
    pub output: Option<PathBuf>,
    /// Also (or instead) write a copy of the log with the episode's frames beside its
    /// channels, as `foxglove.CompressedImage` (PNG) on `/iil/render` at the steps' log
    /// times: Foxglove then plays the episode with its plots.
    #[arg(long, value_name = "OUT.mcap")]
    pub mcap: Option<PathBuf>,
    /// Frames per second (default the env's control rate: real time, e.g. 50 for CartPole).
    #[arg(long, value_name = "F", value_parser = parse_fps)]
    pub fps: Option<f64>,
    /// The frames' width and height in pixels (default the env's frame size, e.g. 600x400
    /// for CartPole and the landers, 480x480 for Reacher).
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(usize, usize)>,
    /// Overwrite FILE if it exists.
    #[arg(long)]
    pub force: bool,
}

fn parse_fps(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(f) if f.is_finite() && f > 0.0 => Ok(f),
        _ => Err(format!(
            "{s:?} is not a positive number of frames per second"
        )),
    }
}

fn parse_size(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("{s:?} is not a size WxH, e.g. 600x400");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    match (w.trim().parse::<usize>(), h.trim().parse::<usize>()) {
        (Ok(w), Ok(h)) if w > 0 && h > 0 => Ok((w, h)),
        _ => Err(bad()),
    }
}

impl RenderArgs {
    fn choice(&self) -> Choice {
        let phase = self.phase.unwrap_or(Phase::Train);
        match (self.solved, self.episode) {
            (true, _) => Choice::Solved,
            (false, Some(n)) => Choice::Episode(phase, n),
            (false, None) => Choice::Last(phase),
        }
    }
}

/// Replays the chosen episode and writes its video (and with `--mcap` the log with its
/// frames); a line on `out` says what was written.
pub fn render(args: &RenderArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let outputs: Vec<&PathBuf> = args.output.iter().chain(&args.mcap).collect();
    let format = args.output.as_deref().map(Format::of).transpose()?;
    for path in &outputs {
        if path.exists() && !args.force {
            bail!("{} exists; pass --force to overwrite it", shown(path));
        }
    }
    let replay = Replay::open(&args.log, args.choice(), args.size)?;
    let fps = args.fps.unwrap_or_else(|| replay.control_rate());
    let mut video = match (format, &args.output) {
        (Some(format), Some(path)) => Some(encoder(format, path, replay.frame_size(), fps)?),
        _ => None,
    };
    let mut pictures = args.mcap.as_ref().map(|_| Frames::default());
    let bar = ProgressBar::new(replay.steps());
    bar.set_style(
        ProgressStyle::with_template("{msg:>9} [{bar:30}] {pos}/{len} steps, {elapsed}")
            .map_err(anyhow::Error::msg)?
            .progress_chars("=> "),
    );
    bar.set_message("replay");
    let episode = replay.episode();
    let mut frames = 0u64;
    let replayed = replay.run(
        |frame| {
            frames += 1;
            if let Some(pictures) = &mut pictures {
                pictures.push(&frame);
            }
            video.as_mut().map_or(Ok(()), |v| v.frame(&frame))
        },
        |steps| {
            if steps == episode.steps_before + 1 {
                bar.set_message("render");
            }
            bar.set_position(steps);
        },
    );
    bar.finish_and_clear();
    let written = replayed
        .and_then(|()| video.map_or(Ok(()), |v| v.finish()))
        .and_then(|()| match (pictures, &args.mcap) {
            (Some(pictures), Some(path)) => {
                let times = replay.step_log_times()?;
                pictures.write(&args.log, path, &times, 1.0 / replay.control_rate())
            }
            _ => Ok(()),
        });
    if let Err(e) = written {
        // Nothing of a failed render is kept.
        for path in &outputs {
            let _ = std::fs::remove_file(path);
        }
        return Err(e);
    }
    let names: Vec<String> = outputs.iter().map(|p| shown(p)).collect();
    writeln!(
        out,
        "{}: {} episode {} of {} ({} steps, {frames} frames at {fps} fps, {}x{})",
        names.join(" and "),
        episode.phase.name(),
        episode.episode,
        replay.env_id(),
        episode.length,
        replay.frame_size().0,
        replay.frame_size().1,
    )
    .context("writing the summary line")?;
    Ok(())
}
