//! `iil-teach serve` and `iil-teach teacher`: the daemon and the scripted teachers as its
//! client.

use std::io::Write;
use std::os::unix::net::UnixStream;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, bail};
use clap::Args;
use iil_teach::daemon::{self, ServeOptions, Transport};
use iil_teach::protocol::{Clock, ErrorCode};
use iil_teach::records::Phase;
use iil_teach::session::realtime_priority;

use super::{RunArgs, opt, shown};

/// The options of `serve`: the run (as for `run`), then where the teacher is and the clock.
#[derive(Args, Clone, Debug)]
pub struct ServeArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Serve on a Unix socket at PATH (created with mode 0600, removed on exit) instead of
    /// stdin/stdout. One teacher at a time: a second client gets a `busy` error.
    #[arg(long, value_name = "PATH")]
    pub socket: Option<PathBuf>,
    /// The realtime clock: tick at N Hz whatever the teacher does (50 suits a person); key
    /// events apply at the next tick. Without it, the lockstep clock: every step waits for
    /// the teacher's answer.
    #[arg(long, value_name = "N")]
    pub hz: Option<f64>,
    /// Continue the session from the last checkpoint of this log (run with the same config);
    /// the new log is `<name>-resumed-<global step>.mcap` next to the run's log.
    #[arg(long, value_name = "FILE.mcap")]
    pub resume: Option<PathBuf>,
    /// Run the daemon under the SCHED_FIFO real-time policy at priority N (1-99), so the
    /// realtime clock ticks on time on a loaded machine (needs root or CAP_SYS_NICE).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(i32).range(1..=99))]
    pub rt_priority: Option<i32>,
    /// Late-feedback credit as a reaction time (a person's ≈ 200 ms): turned into steps by the
    /// clock — the `--hz` rate, or the env's control rate with the lockstep clock — and used as
    /// `--credit-delay`.
    #[arg(long, value_name = "MS", conflicts_with = "credit_delay")]
    pub credit_delay_ms: Option<f64>,
    /// With the realtime clock, pace these phases besides training at the clock too, so a
    /// person watches them (comma-separated: pretrain, eval, test); unwatched phases run as
    /// fast as the machine goes. A client changes it with `watch`.
    #[arg(long, value_name = "PHASES", value_delimiter = ',', value_parser = Phase::from_name, requires = "hz")]
    pub watch: Vec<Phase>,
}

/// `ms` of reaction time in ticks of `hz`, rounded to the nearest.
fn delay_steps(ms: f64, hz: f64) -> anyhow::Result<usize> {
    if !(ms.is_finite() && ms >= 0.0) {
        bail!("--credit-delay-ms {ms}: a reaction time is a finite number of ms ≥ 0");
    }
    Ok((ms * hz / 1000.0).round() as usize)
}

#[cfg(test)]
mod tests {
    use super::delay_steps;

    #[test]
    fn a_reaction_time_becomes_the_nearest_number_of_ticks() {
        assert_eq!(delay_steps(200.0, 50.0).unwrap(), 10);
        assert_eq!(delay_steps(210.0, 50.0).unwrap(), 11);
        assert_eq!(delay_steps(0.0, 50.0).unwrap(), 0);
        assert_eq!(delay_steps(200.0, 20.0).unwrap(), 4);
        let e = delay_steps(f64::NAN, 50.0).unwrap_err().to_string();
        assert!(e.contains("--credit-delay-ms NaN"), "{e}");
        assert!(delay_steps(-5.0, 50.0).is_err());
    }
}

/// The options of `teacher`.
#[derive(Args, Clone, Debug)]
pub struct TeacherArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// The daemon's socket.
    #[arg(long, value_name = "PATH")]
    pub connect: PathBuf,
}

/// SIGINT / SIGTERM set the returned flag (the daemon finishes the step and closes its log);
/// a second SIGINT exits at once.
fn stop_on_signals() -> anyhow::Result<Arc<AtomicBool>> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [SIGINT, SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(signal, 130, Arc::clone(&stop))
            .context("installing the signal handler")?;
        signal_hook::flag::register(signal, Arc::clone(&stop))
            .context("installing the signal handler")?;
    }
    Ok(stop)
}

/// Runs the daemon; its report goes to stderr (stdout may be the protocol).
pub fn serve(args: &ServeArgs) -> anyhow::Result<()> {
    let clock = match args.hz {
        None => Clock::Lockstep,
        Some(hz) if hz.is_finite() && hz > 0.0 && hz <= 10_000.0 => Clock::Realtime { hz },
        Some(hz) => bail!("--hz {hz}: the rate must lie in (0, 10000] Hz"),
    };
    let mut config = args.run.config()?;
    if let Some(ms) = args.credit_delay_ms {
        let hz = match clock {
            Clock::Realtime { hz } => hz,
            Clock::Lockstep => 1.0 / iil_envs::spec(&config.env, &config.env_options)?.control_dt,
        };
        config.credit_delay = delay_steps(ms, hz)?;
    }
    let run = config.resolve()?;
    let transport = match &args.socket {
        Some(path) => Transport::Socket(path.clone()),
        None => Transport::Stdio,
    };
    let options = ServeOptions {
        transport,
        clock,
        resume: args.resume.clone(),
        watch: args.watch.clone(),
    };
    if let Some(priority) = args.rt_priority {
        realtime_priority(priority)
            .with_context(|| format!("--rt-priority {priority}: SCHED_FIFO refused"))?;
    }
    let stop = stop_on_signals()?;
    let summary = daemon::serve(run, &options, stop)?;
    let mut err = std::io::stderr();
    writeln!(
        err,
        "iil-teach serve: {} training episodes, final eval mean {}, log {}",
        summary.training.len(),
        opt(summary.final_eval_mean()),
        shown(&summary.log_path)
    )?;
    Ok(())
}

/// Teaches through the daemon at `--connect` with the run's scripted teacher.
pub fn teacher(args: &TeacherArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let run = args.run.config()?.resolve()?;
    let stream = UnixStream::connect(&args.connect)
        .with_context(|| format!("connecting to {}", args.connect.display()))?;
    let input = stream.try_clone().context("cloning the connection")?;
    let taught = daemon::teach(&run, input, stream)?;
    writeln!(
        out,
        "{}: answered {} steps, {} with feedback, {} episodes",
        run.teacher_kind, taught.steps, taught.feedback, taught.episodes
    )?;
    // With the realtime clock an answer that arrives after its step's tick is refused as
    // `wrong_step`: late, not wrong.
    let late = |e: &&iil_teach::protocol::ErrorReply| e.code == ErrorCode::WrongStep;
    let late_answers = taught.errors.iter().filter(late).count();
    if late_answers > 0 {
        writeln!(out, "{late_answers} answers came after their step's tick")?;
    }
    if let Some(first) = taught.errors.iter().find(|e| !late(e)) {
        bail!(
            "the daemon refused {} of the teacher's lines; the first: {first}",
            taught.errors.len()
        );
    }
    Ok(())
}
