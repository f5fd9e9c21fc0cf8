//! `iil-teach tui`: the terminal client for a person teaching an agent (`docs/teachers.md`, "A
//! person at the keyboard"; `docs/teaching.md`, "Teaching as a person").
//!
//! It connects to `iil-teach serve --socket PATH`, reads `ready` (env, key map, clock), asks
//! for the env's scene in every observation and to start each training episode itself
//! (`hello.scenes`, `hello.wait_for_start`), and draws each observation's scene in the
//! terminal ([`scene`]: the same for every env, an observation without one as its state
//! values) with the state's numbers beside it and status lines; at the end it shows the run's
//! summary (`finished`) until a key is pressed. The keyboard becomes
//! `key` press/release messages: terminals report typed keys but no releases, so
//! [`releases`] turns taps into press + release and key repeat into a held key released when
//! the repeat stops (real releases with the kitty keyboard protocol). Pure terminal I/O, no
//! GUI: it works over ssh and in tmux.
//!
//! The pieces: [`App`] (the state: daemon messages and keys in, teacher messages out),
//! [`view`] (the screen, drawn into a ratatui buffer), [`keymap`] (which terminal key means
//! what), [`Connection`] (the socket) and the loop of [`run`].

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
pub use app::{App, KeyedSteps, Pacing, STATUS_PERIOD, Waiting};
pub use error::TuiError;
use releases::{Releases, TerminalKey};

use crate::protocol::{FinishedMessage, PROTOCOL_VERSION, TeacherMessage};

/// The longest the loop waits between two looks at the socket and the timers.
const POLL: Duration = Duration::from_millis(5);
/// The shortest time between two frames drawn (60 frames per second at most).
const FRAME: Duration = Duration::from_micros(16_667);
/// The longest a screen stays as drawn: a countdown and a fading correction move on their own.
const STILL: Duration = Duration::from_millis(250);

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
    /// With the lockstep clock: the steps per second the client answers a taught or watched
    /// step at.
    pub lockstep_hz: f64,
    /// Start each training episode by itself after this long (`None`: Enter starts it).
    pub countdown: Option<Duration>,
    /// How long to wait for the daemon's `ready`.
    pub ready_timeout: Duration,
}

/// How a session of the client ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// The person quit; the client asked the daemon to shut the session down.
    Quit,
    /// The run was over (its summary), and the person left it.
    Finished(FinishedMessage),
    /// The daemon closed the connection without a summary.
    DaemonClosed,
}

/// Runs the client on this terminal until the person quits or the daemon goes away.
pub fn run(options: &TuiOptions) -> Result<Outcome, TuiError> {
    let mut connection = Connection::connect(&options.socket)?;
    let ready = connection.ready(options.ready_timeout)?;
    connection.send(&[TeacherMessage::Hello {
        protocol: PROTOCOL_VERSION,
        client: Some("iil-teach tui".into()),
        scenes: true,
        wait_for_start: true,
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
    let pacing = Pacing {
        lockstep_period: Duration::from_secs_f64(1.0 / options.lockstep_hz),
        countdown: options.countdown,
    };
    let mut screen = terminal::Screen::enter(report)?;
    let mut app = App::new(ready, releases, pacing);
    let start = Instant::now();
    let mut drawn: Option<Instant> = None;
    let mut dirty = true;
    loop {
        while let Some(item) = connection.try_next() {
            match item {
                Incoming::Message(message) => app.daemon(*message, start.elapsed()),
                Incoming::Unreadable(problem) => app.notify(problem),
                Incoming::Closed => return summary_shown(&mut screen, &app),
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
        if drawn.is_some_and(|t| t.elapsed() >= STILL) {
            dirty = true;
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

/// The daemon closed the connection: after a `finished`, its summary stays on the screen
/// until the person presses a key.
fn summary_shown(screen: &mut terminal::Screen, app: &App) -> Result<Outcome, TuiError> {
    let Some(finished) = app.finished() else {
        return Ok(Outcome::DaemonClosed);
    };
    loop {
        screen
            .terminal
            .draw(|frame| view::render(app, frame.area(), frame.buffer_mut()))?;
        if let Event::Key(key) = event::read()?
            && key.kind == KeyEventKind::Press
        {
            return Ok(Outcome::Finished(finished.clone()));
        }
    }
}
