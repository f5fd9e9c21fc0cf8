//! `iil-teach`: the command line of the teaching workbench.

use std::{
    io::{self, Write},
    path::PathBuf,
    process::ExitCode,
};

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use iil_teach::{log, replay};

mod cli;

/// Every allocation of the command goes to mimalloc, as the Python extension's do: rapier's
/// multibody solver (the landers' legs, the reacher's arm) allocates and frees small matrices
/// every sub-step, and the log's records allocate a few buffers every step, where glibc's
/// malloc and free took ≈ 5 % of a run (`docs/performance.md`, "Runs per CPU second").
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The iil teaching workbench: teach an agent with a scripted teacher (`run`, `experiment`, the
/// shipped configs `configs`), serve a teaching session to a teacher outside the process
/// (`serve`, `teacher`), read the MCAP logs of teaching runs (`inspect`, `recover`) and make
/// videos of their episodes (`render`).
#[derive(Parser)]
#[command(name = "iil-teach", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Teach one agent in-process with a scripted teacher (default: CartPole-v0, D-COACH, the
    /// action corrector with the oracle preset, seed 0).
    ///
    /// Runs the protocol of docs/experiments.md: pre-training (TIPS), the training episodes each
    /// followed by the evaluation episodes (no teacher, no updates), the test phase. Prints a
    /// line per training episode (return, feedback rate, evaluation mean), a summary (solved-at
    /// episode, final evaluation mean, test mean) and the log's path, `<OUT>/<name>.mcap`
    /// (`<name>-1.mcap`, … if that file exists: no log is ever overwritten). Progress goes to
    /// stderr.
    Run(cli::RunCommand),
    /// Run one config for several seeds in parallel: one log per run, then the median and the
    /// range of the solved-at episode.
    Experiment(cli::ExperimentArgs),
    /// The run configs shipped with iil, which `run --config NAME`, `experiment NAME` and
    /// Python's `iil.teach.run("NAME")` take by name (each is data/experiments/NAME.toml of the
    /// repository, docs/experiments.md).
    ///
    /// Prints a line per config (name, env, algorithm, teacher, training episodes) or, given a
    /// NAME, that config's TOML text (`iil-teach configs cartpole_dcoach > mine.toml` to edit
    /// one).
    Configs {
        /// The shipped config to print.
        name: Option<String>,
    },
    /// The teaching daemon: one session whose teacher speaks the NDJSON protocol
    /// (docs/protocol.md) over stdin/stdout or a Unix socket.
    ///
    /// Sends `ready`, then per step an `observation` and, after the step, `executed`; with the
    /// lockstep clock (default) every step waits for the teacher's answer, with `--hz N` the
    /// loop ticks at N Hz. Every unusable line gets an `error` reply and the session goes on.
    /// `shutdown`, SIGINT, SIGTERM or the teacher hanging up finish the current step and
    /// close the log cleanly. The run options are those of `run`; reports go to stderr.
    Serve(cli::ServeArgs),
    /// The scripted teacher of the run options (as for `run`) as a client of `serve --socket`.
    ///
    /// Mirrors the daemon's env (checking its state at every step) and answers every
    /// observation; with the lockstep clock and one seed the log equals the in-process run's
    /// apart from the feedback source (`protocol`).
    Teacher(cli::TeacherArgs),
    /// The terminal client for a person teaching through a daemon (`serve --socket PATH`).
    ///
    /// Draws the env's scene at every step (braille; the state's numbers beside it, the
    /// proposed action and a correction as arrows) and turns the keyboard into key events:
    /// arrows coarse, Shift+arrows or a/d/w/s fine, f/b forward/back, z hold, x nothing, space
    /// restart. The daemon waits before each training episode until Enter (or the
    /// `--countdown`); v watches the evaluation and test episodes (else they run as fast as
    /// the machine goes); p pause/resume, r reset, c checkpoint, q quit (shuts the session
    /// down: the daemon teaches one session with one teacher). At the end the run's summary
    /// stays until a key is pressed. A typed key is a tap (one tick); key repeat holds it
    /// until the repeat stops (docs/teaching.md, "Teaching as a person").
    Tui(cli::TuiArgs),
    /// The browser client for a person teaching through a daemon (`serve --socket PATH`).
    ///
    /// Serves one page (and its WebSocket) on loopback and prints its URL with a random token;
    /// the page draws the env's scene at every step, sends the keyboard as key events (real
    /// presses and releases), and has the session's controls (start, pause, resume,
    /// checkpoint, watch the evaluations), its numbers and live charts. One browser at a
    /// time; the daemon's session waits before each training episode until the person starts
    /// it (docs/teaching.md, "Teaching from a browser").
    Web(cli::WebArgs),
    /// Summarise a run's MCAP log: runs, episodes, evaluations, feedback, channels.
    ///
    /// Reads the file front to back, so it also works on a log whose writer died (no
    /// footer): it then reports everything up to the last complete chunk and why it stopped.
    /// A damaged chunk or record is skipped and named (`damaged:`), everything intact before
    /// and after it counted.
    ///
    /// Exit status: 0 the file is complete and intact; 3 damaged records were skipped; 4 the
    /// file ends early (cut, as by a writer that died), nothing skipped; 1 an error (not an
    /// MCAP file, unreadable); 2 a usage error.
    Inspect {
        /// The log to read.
        file: PathBuf,
        /// Print the summary as one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// A video of one logged episode (MP4, GIF or WebP), replayed from the log and checked
    /// against it bit for bit.
    ///
    /// The env is rebuilt from the log's `iil.config` record, reset with the run's seed and
    /// stepped with the logged executed actions, every episode before the chosen one included
    /// (the env's random stream runs across them); at every step the observation (or camera
    /// image), the state, the reward and the episode's end must be the logged ones. Each frame
    /// is the env's picture with the proposed action (thin blue arrow), the executed one (wide
    /// green arrow), the teacher's correction (magenta arrows beside them, one per corrected
    /// component) and the phase, episode, step and actions as text; an episode of T steps gives
    /// T + 1 frames. Default: the last training episode, at the env's frame size and control
    /// rate. MP4 is written by ffmpeg (on PATH), GIF and WebP by iil-teach itself. `--mcap
    /// OUT.mcap` writes the log with the frames beside its channels for Foxglove
    /// (`foxglove.CompressedImage` on /iil/render). Progress goes to stderr.
    ///
    /// Exit status: 0 the video is written; 3 the log cannot be replayed exactly (a mismatch,
    /// a resumed session, no config: the reason and the first step that differs on stderr; no
    /// video is written); 1 another error (no such episode, an unreadable file, no ffmpeg for
    /// MP4); 2 a usage error.
    Render(cli::RenderArgs),
    /// Rebuild a log whose writer died into a clean, finished MCAP file.
    ///
    /// Every intact chunk, metadata record and attachment of IN is copied to OUT, in order,
    /// with the chunk boundaries of IN. A damaged chunk or record is skipped and named on
    /// stderr (its byte range and why), and copying goes on at the next intact record; a cut
    /// record ends it (at most the last second of a run, since the writer closes a chunk at
    /// least once a second). OUT gets a summary section and footer, so any MCAP reader opens
    /// it.
    Recover {
        /// The damaged log.
        #[arg(value_name = "IN")]
        input: PathBuf,
        /// Where to write the rebuilt log (must differ from IN).
        #[arg(value_name = "OUT")]
        output: PathBuf,
        /// Overwrite OUT if it exists.
        #[arg(long)]
        force: bool,
    },
}

/// `inspect`'s exit status for a file with damaged records (skipped).
const EXIT_DAMAGED: u8 = 3;
/// `inspect`'s exit status for a file that ends early (cut), with nothing damaged before.
const EXIT_INCOMPLETE: u8 = 4;
/// `render`'s exit status for a log the env does not reproduce exactly.
const EXIT_NOT_REPLAYABLE: u8 = 3;

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    let mut stdout = io::stdout();
    match cli.command {
        Command::Run(args) => {
            cli::run(&args)?;
        }
        Command::Experiment(args) => {
            cli::experiment(&args, &mut stdout)?;
        }
        Command::Configs { name } => cli::list_configs(name.as_deref(), &mut stdout)?,
        Command::Serve(args) => cli::serve(&args)?,
        Command::Teacher(args) => cli::teacher(&args, &mut stdout)?,
        Command::Tui(args) => {
            cli::tui(&args, &mut stdout)?;
        }
        Command::Web(args) => cli::web(&args, &mut stdout)?,
        Command::Render(args) => {
            if let Err(e) = cli::render(&args, &mut stdout) {
                let replay = e.downcast_ref::<replay::ReplayError>();
                if matches!(replay, Some(replay::ReplayError::NotReplayable { .. })) {
                    eprintln!("iil-teach: {}: {}", args.log.display(), report(&e));
                    return Ok(ExitCode::from(EXIT_NOT_REPLAYABLE));
                }
                return Err(e);
            }
        }
        Command::Inspect { file, json } => {
            let inspection =
                log::inspect(&file).with_context(|| format!("inspecting {}", file.display()))?;
            if json {
                serde_json::to_writer_pretty(&mut stdout, &inspection).map_err(io::Error::from)?;
                writeln!(stdout)?;
            } else {
                write!(stdout, "{inspection}")?;
            }
            stdout.flush()?;
            return Ok(inspect_status(&inspection));
        }
        Command::Recover {
            input,
            output,
            force,
        } => {
            if output.exists() && !force {
                bail!("{} exists; pass --force to overwrite it", output.display());
            }
            let r = log::recover(&input, &output).with_context(|| {
                format!("recovering {} into {}", input.display(), output.display())
            })?;
            for damage in &r.end.damaged {
                eprintln!("iil-teach: skipped damaged {damage}");
            }
            writeln!(
                stdout,
                "recovered {} messages, {} metadata records, {} attachments from {} intact chunks into {}",
                r.messages,
                r.metadata,
                r.attachments,
                r.end.chunks,
                output.display()
            )?;
            if !r.end.damaged.is_empty() {
                writeln!(
                    stdout,
                    "skipped {} damaged records (named on stderr)",
                    r.end.damaged.len()
                )?;
            }
            match (&r.end.stopped, r.end.complete) {
                (_, true) => writeln!(stdout, "the input was complete")?,
                (Some(reason), false) => writeln!(stdout, "the input stopped early: {reason}")?,
                (None, false) => {}
            }
        }
    }
    stdout.flush()?;
    Ok(ExitCode::SUCCESS)
}

/// 0 for a complete, intact file, else [`EXIT_DAMAGED`] or [`EXIT_INCOMPLETE`].
fn inspect_status(inspection: &log::Inspection) -> ExitCode {
    if !inspection.damaged.is_empty() {
        ExitCode::from(EXIT_DAMAGED)
    } else if !inspection.complete {
        ExitCode::from(EXIT_INCOMPLETE)
    } else {
        ExitCode::SUCCESS
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("iil-teach: {}", report(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes, `: `-separated, each cause once: an error's message often
/// already ends with its source's (`binding PATH: <the system's reason>`), and anyhow's `{:#}`
/// would repeat it.
fn report(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let message = cause.to_string();
        if text.ends_with(&message) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&message);
    }
    text
}

/// A closed stdout (`iil-teach inspect f.mcap | head`) is not an error.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| {
        cause
            .downcast_ref::<io::Error>()
            .is_some_and(|e| e.kind() == io::ErrorKind::BrokenPipe)
    })
}
