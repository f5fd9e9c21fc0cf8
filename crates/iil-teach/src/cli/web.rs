//! `iil-teach web`: the browser client for a person, on a daemon's socket.

use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, bail};
use clap::Args;
use iil_teach::web::{self, Outcome, WebOptions};

/// The options of `web`.
#[derive(Args, Clone, Debug)]
pub struct WebArgs {
    /// The daemon's Unix socket (`iil-teach serve --socket PATH`).
    #[arg(long, value_name = "PATH")]
    pub connect: PathBuf,
    /// Where to serve the page (loopback; port 0 takes any free port). A person on another
    /// machine uses an ssh tunnel (`ssh -L 8765:127.0.0.1:8765 HOST`), not an open port.
    #[arg(long, value_name = "ADDR:PORT", default_value = "127.0.0.1:8765")]
    pub listen: SocketAddr,
    /// Seconds to wait for the daemon's `ready`.
    #[arg(long, value_name = "S", default_value_t = 30.0)]
    pub ready_timeout: f64,
}

/// Runs the relay; prints the page's URL (with its token) on `out`, and how it ended.
pub fn web(args: &WebArgs, out: &mut impl Write) -> anyhow::Result<()> {
    if !(args.ready_timeout.is_finite() && args.ready_timeout > 0.0) {
        bail!(
            "--ready-timeout {} must be a positive number",
            args.ready_timeout
        );
    }
    if !args.listen.ip().is_loopback() {
        eprintln!(
            "iil-teach web: listening on {}, not loopback: anyone who can reach it and has the \
             URL's token teaches this session; an ssh tunnel to 127.0.0.1 is safer",
            args.listen
        );
    }
    let options = WebOptions {
        socket: args.connect.clone(),
        listen: args.listen,
        ready_timeout: Duration::from_secs_f64(args.ready_timeout),
    };
    let mut announce = |url: &str| {
        let _ = writeln!(out, "iil-teach web: open {url}");
        let _ = out.flush();
    };
    let outcome = web::run(&options, &mut announce)
        .with_context(|| format!("teaching through {}", args.connect.display()))?;
    match outcome {
        Outcome::DaemonClosed => writeln!(out, "iil-teach web: the daemon closed the connection")?,
    }
    Ok(())
}
