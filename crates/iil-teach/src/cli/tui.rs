//! `iil-teach tui`: the terminal client for a person, on a daemon's socket.

use std::{io::Write, path::PathBuf, time::Duration};

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use iil_teach::tui::{self, Outcome, ReleaseChoice, TuiOptions, releases::DEFAULT_REPEAT_GAP};

/// How the client learns that a key went up.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum ReleasesArg {
    /// Releases reported by the terminal if it speaks the kitty keyboard protocol, else the
    /// repeat timeout.
    Auto,
    /// A key held by key repeat is released `--repeat-gap` ms after its last repeat.
    Timeout,
    /// The terminal reports releases (kitty keyboard protocol).
    Reported,
}

/// The options of `tui`.
#[derive(Args, Clone, Debug)]
pub struct TuiArgs {
    /// The daemon's Unix socket (`iil-teach serve --socket PATH`).
    #[arg(long, value_name = "PATH")]
    pub connect: PathBuf,
    /// How key releases are learnt.
    #[arg(long, value_enum, default_value_t = ReleasesArg::Auto)]
    pub releases: ReleasesArg,
    /// With the repeat timeout: the longest gap (ms) between two key-repeat events of a held
    /// key; a held key is released this long after its last repeat. Must exceed the
    /// terminal's repeat interval.
    #[arg(long, value_name = "MS", default_value_t = DEFAULT_REPEAT_GAP.as_millis() as u64)]
    pub repeat_gap: u64,
    /// With the lockstep clock: steps per second the client answers a taught or watched step
    /// at (with `step`); the others are answered at once.
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    pub hz: f64,
    /// Start each training episode by itself S seconds after the daemon is ready with it
    /// (shown counting down; Enter starts it sooner). Without it, Enter starts it.
    #[arg(long, value_name = "S")]
    pub countdown: Option<f64>,
    /// Seconds to wait for the daemon's `ready`.
    #[arg(long, value_name = "S", default_value_t = 30.0)]
    pub ready_timeout: f64,
}

/// Runs the client; says how it ended on `out` once the terminal is restored.
pub fn tui(args: &TuiArgs, out: &mut impl Write) -> anyhow::Result<()> {
    if !(args.hz.is_finite() && args.hz > 0.0) {
        bail!("--hz {} must be a positive number", args.hz);
    }
    if args.repeat_gap == 0 {
        bail!("--repeat-gap 0 would release every key at once; give milliseconds > 0");
    }
    if !(args.ready_timeout.is_finite() && args.ready_timeout > 0.0) {
        bail!(
            "--ready-timeout {} must be a positive number",
            args.ready_timeout
        );
    }
    if let Some(s) = args.countdown
        && !(s.is_finite() && s >= 0.0)
    {
        bail!("--countdown {s} must be a number of seconds >= 0");
    }
    let options = TuiOptions {
        socket: args.connect.clone(),
        releases: match args.releases {
            ReleasesArg::Auto => ReleaseChoice::Auto,
            ReleasesArg::Timeout => ReleaseChoice::Timeout,
            ReleasesArg::Reported => ReleaseChoice::Reported,
        },
        repeat_gap: Duration::from_millis(args.repeat_gap),
        lockstep_hz: args.hz,
        countdown: args.countdown.map(Duration::from_secs_f64),
        ready_timeout: Duration::from_secs_f64(args.ready_timeout),
    };
    let outcome = tui::run(&options)
        .with_context(|| format!("teaching through {}", args.connect.display()))?;
    let said = match &outcome {
        Outcome::Quit => "quit; asked the daemon to shut the session down",
        Outcome::Finished(_) => "the run is over",
        Outcome::DaemonClosed => "the daemon closed the connection",
    };
    writeln!(out, "iil-teach tui: {said}")?;
    // The summary stays in the terminal's scrollback once the screen is gone.
    if let Outcome::Finished(finished) = &outcome {
        for line in tui::view::summary(finished) {
            writeln!(out, "  {line}")?;
        }
    }
    Ok(())
}
