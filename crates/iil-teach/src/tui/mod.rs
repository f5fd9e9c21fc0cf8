//! `iil-teach tui`: the terminal client for a person teaching an agent (`docs/teachers.md`, "A
//! person at the keyboard"; `docs/teaching.md`, "Teaching as a person").
//!
//! It connects to `iil-teach serve --socket PATH`, reads `ready` (env, key map, clock) and
//! draws every `observation`'s state in the terminal ([`scene`]: cart-pole, reacher, lunar
//! lander, KUKA, any other env as its state values), with a status line. The keyboard becomes
//! `key` press/release messages: terminals report typed keys but no releases, so
//! [`releases`] turns taps into press + release and key repeat into a held key released when
//! the repeat stops (real releases with the kitty keyboard protocol). Pure terminal I/O, no
//! GUI: it works over ssh and in tmux.
//!
//! The pieces: [`App`] (the state: daemon messages and keys in, teacher messages out),
//! [`view`] (the screen, drawn into a ratatui buffer), [`keymap`] (which terminal key means
//! what), [`Connection`](crate::connection::Connection) (the socket) and the loop of [`run`].

mod app;
mod error;
pub mod keymap;
pub mod releases;
pub mod scene;
mod terminal;
pub mod view;

use std::{
    path::PathBuf,
    time::{Duration, Instant},
};

use ratatui::crossterm::{
    event::{self, Event, KeyEventKind},
    terminal::supports_keyboard_enhancement,
};

use crate::connection::{Connection, Incoming};
pub use app::{App, KeyedSteps, STATUS_PERIOD};
pub use error::TuiError;
use releases::{Releases, TerminalKey};

use crate::protocol::{PROTOCOL_VERSION, TeacherMessage};

/// The longest the loop waits between two looks at the socket and the timers.
const POLL: Duration = Duration::from_millis(5);
/// The shortest time between two frames drawn (60 frames per second at most).
const FRAME: Duration = Duration::from_micros(16_667);

/// How the client learns that a key went up.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum ReleaseChoice {
    /// Ask the terminal: reported releases if it speaks the kitty keyboard protocol, else the
    /// repeat timeout.
    Auto,
    /// Always the repeat timeout ([`Releases::Timeout`]).
    Timeout,
    /// Always the terminal's releases ([`Releases::Reported`]).
    Reported,
}

/// The options of `iil-teach tui`.
#[derive(Clone, Debug, PartialEq)]
pub struct TuiOptions {
    /// The daemon's socket (`serve --socket PATH`).
    pub socket: PathBuf,
    /// How key releases are learnt.
    pub releases: ReleaseChoice,
    /// With the timeout: the longest gap between key-repeat events of a held key.
    pub repeat_gap: Duration,
    /// With the lockstep clock: the steps per second the client answers at.
    pub lockstep_hz: f64,
    /// How long to wait for the daemon's `ready`.
    pub ready_timeout: Duration,
}

/// How a session of the client ended.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The person quit; the client asked the daemon to shut the session down.
    Quit,
    /// The daemon closed the connection.
    DaemonClosed,
}

/// Runs the client on this terminal until the person quits or the daemon goes away.
pub fn run(options: &TuiOptions) -> Result<Outcome, TuiError> {
    let mut connection = Connection::connect(&options.socket)?;
    let ready = connection.ready(options.ready_timeout)?;
    connection.send(&[TeacherMessage::Hello {
        protocol: PROTOCOL_VERSION,
        client: Some("iil-teach tui".into()),
        scenes: false,
        wait_for_start: false,
    }])?;
    let report = match options.releases {
        ReleaseChoice::Auto => supports_keyboard_enhancement().unwrap_or(false),
        ReleaseChoice::Timeout => false,
        ReleaseChoice::Reported => true,
    };
    let releases = if report {
        Releases::Reported
    } else {
        Releases::Timeout {
            repeat_gap: options.repeat_gap,
        }
    };
    let period = Duration::from_secs_f64(1.0 / options.lockstep_hz);
    let mut screen = terminal::Screen::enter(report)?;
    let mut app = App::new(ready, releases, period);
    let start = Instant::now();
    let mut drawn: Option<Instant> = None;
    let mut dirty = true;
    loop {
        while let Some(item) = connection.try_next() {
            match item {
                Incoming::Message(message) => app.daemon(*message, start.elapsed()),
                Incoming::Unreadable(problem) => app.notify(problem),
                Incoming::Closed => return Ok(Outcome::DaemonClosed),
                Incoming::Failed(e) => return Err(TuiError::Io(e)),
            }
            dirty = true;
        }
        let wait = app
            .next_deadline()
            .saturating_sub(start.elapsed())
            .min(POLL);
        if event::poll(wait)? {
            while event::poll(Duration::ZERO)? {
                match event::read()? {
                    Event::Key(key) => {
                        if let Some(input) = keymap::input(key.code, key.modifiers) {
                            let what = match key.kind {
                                KeyEventKind::Press => TerminalKey::Down,
                                KeyEventKind::Repeat => TerminalKey::Repeat,
                                KeyEventKind::Release => TerminalKey::Up,
                            };
                            connection.send(&app.input(input, what, start.elapsed()))?;
                        }
                    }
                    Event::Resize(..) => {}
                    _ => continue,
                }
                dirty = true;
            }
        }
        connection.send(&app.tick(start.elapsed()))?;
        if app.quitting() {
            return Ok(Outcome::Quit);
        }
        if dirty && drawn.is_none_or(|t| t.elapsed() >= FRAME) {
            screen
                .terminal
                .draw(|frame| view::render(&app, frame.area(), frame.buffer_mut()))?;
            drawn = Some(Instant::now());
            dirty = false;
        }
    }
}
