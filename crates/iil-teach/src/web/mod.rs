//! `iil-teach web`: a person teaches from a browser (`docs/teaching.md`, "Teaching from a
//! browser"). The command connects to `iil-teach serve --socket PATH` as its one teacher,
//! serves one page and its WebSocket, and relays between them: the daemon's messages to the
//! page as they are (each observation with the env's scene: `hello.scenes`), the page's
//! protocol messages to the daemon. The daemon stays GUI-less; like the terminal client this
//! is a client of the protocol (`docs/protocol.md`).
//!
//! The pieces: [`http`] (the page, the token, the origin check) and the relay loop. The
//! page itself ([`http::PAGE`]) draws the scene on a canvas, sends the keyboard as `key`
//! events, and holds the session's controls and charts.
//!
//! Security: the server listens on loopback unless told otherwise; every request needs the
//! random token of the printed URL (403 without), the WebSocket only opens from the page's
//! own origin, and one browser teaches at a time (a second gets `busy`).

pub mod http;

use std::io;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, Sender};
use std::time::Duration;

use tungstenite::{Message, WebSocket};

use crate::connection::{ConnectError, Connection, Incoming};
use crate::keys::{KeyEvent, KeyInput};
use crate::protocol::{DaemonMessage, ErrorCode, ErrorReply, PROTOCOL_VERSION, TeacherMessage};
use crate::records::Phase;
use http::Route;

/// How long the relay waits for the page between two looks at the daemon: the most a
/// daemon message waits to be passed on.
const POLL: Duration = Duration::from_millis(1);
/// A browser that takes longer than this to take a message is gone.
const WRITE_TIMEOUT: Duration = Duration::from_secs(2);
/// What the client calls itself in the log (`iil.client`).
pub const CLIENT_NAME: &str = "iil-teach web";

/// The options of `iil-teach web`.
#[derive(Clone, Debug, PartialEq)]
pub struct WebOptions {
    /// The daemon's socket (`serve --socket PATH`).
    pub socket: PathBuf,
    /// Where the page is served.
    pub listen: SocketAddr,
    /// How long to wait for the daemon's `ready`.
    pub ready_timeout: Duration,
}

/// Why `iil-teach web` could not run.
#[derive(Debug, thiserror::Error)]
pub enum WebError {
    /// The daemon could not be reached, or sent no `ready`.
    #[error(transparent)]
    Connect(#[from] ConnectError),
    /// The page's address could not be listened on.
    #[error("cannot listen on {addr}: {source}")]
    Listen {
        /// The address.
        addr: SocketAddr,
        /// Why.
        #[source]
        source: io::Error,
    },
    /// Writing to the daemon failed.
    #[error("writing to the daemon: {0}")]
    Daemon(io::Error),
}

/// The server, listening: its URL carries the session's token.
pub struct Server {
    listener: TcpListener,
    token: String,
}

impl Server {
    /// Listens on `addr` (port 0: any free port) with a fresh random token.
    pub fn bind(addr: SocketAddr) -> Result<Self, WebError> {
        let listener =
            TcpListener::bind(addr).map_err(|source| WebError::Listen { addr, source })?;
        let token = format!("{:032x}", rand::random::<u128>());
        Ok(Server { listener, token })
    }

    /// The page's URL, token included.
    pub fn url(&self) -> String {
        let addr = self
            .listener
            .local_addr()
            .expect("a bound listener has an address");
        format!("http://{addr}/?token={}", self.token)
    }

    /// Serves the page and hands every opened WebSocket to `arrivals`, in threads of their own.
    fn spawn(self, arrivals: Sender<WebSocket<TcpStream>>) {
        std::thread::spawn(move || {
            for stream in self.listener.incoming().flatten() {
                let (token, arrivals) = (self.token.clone(), arrivals.clone());
                std::thread::spawn(move || answer(stream, &token, &arrivals));
            }
        });
    }
}

/// Answers one connection: the page, a refusal, or a WebSocket for the relay. A connection
/// that fails is dropped: it concerns only its own browser tab.
fn answer(stream: TcpStream, token: &str, arrivals: &Sender<WebSocket<TcpStream>>) {
    let Ok(request) = http::peek_request(&stream) else {
        return;
    };
    let _ = match request.route(token) {
        Route::Page => http::respond(stream, 200, "text/html; charset=utf-8", http::PAGE),
        Route::Refuse(status, why) => {
            http::respond(stream, status, "text/plain; charset=utf-8", why)
        }
        Route::Socket => match http::open_socket(stream) {
            Ok(socket) => {
                let _ = arrivals.send(socket);
                Ok(())
            }
            Err(e) => Err(e),
        },
    };
}

/// How the relay ended.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The daemon closed the connection (the run is over, or it was shut down).
    DaemonClosed,
}

/// Connects to the daemon, listens, tells `listening` the page's URL, and relays until the
/// daemon closes the connection.
pub fn run(options: &WebOptions, listening: impl FnOnce(&str)) -> Result<Outcome, WebError> {
    let mut connection = Connection::connect(&options.socket)?;
    let ready = connection.ready(options.ready_timeout)?;
    let hello = TeacherMessage::Hello {
        protocol: PROTOCOL_VERSION,
        client: Some(CLIENT_NAME.into()),
        scenes: true,
        wait_for_start: true,
    };
    connection.send(&[hello]).map_err(WebError::Daemon)?;
    let server = Server::bind(options.listen)?;
    listening(&server.url());
    let (arrivals, arrived) = mpsc::channel();
    server.spawn(arrivals);
    let mut relay = Relay {
        connection,
        browser: None,
        replay: Replay::new(&DaemonMessage::Ready(ready)),
        held: Vec::new(),
    };
    relay.run(&arrived)
}

/// What a browser that opens the page mid-session is sent first: `ready`, the training
/// episodes' ends and evaluations so far (the charts), the latest observation and whether
/// the daemon waits for a start.
struct Replay {
    ready: String,
    history: Vec<String>,
    observation: Option<String>,
    waiting: Option<String>,
}

impl Replay {
    fn new(ready: &DaemonMessage) -> Self {
        Replay {
            ready: to_json(ready),
            history: Vec::new(),
            observation: None,
            waiting: None,
        }
    }

    /// Notes `message` (sent as `text`).
    fn note(&mut self, message: &DaemonMessage, text: &str) {
        match message {
            DaemonMessage::EpisodeEnd(e) if e.phase == Phase::Train => {
                self.history.push(text.to_string())
            }
            DaemonMessage::Evaluation(_) => self.history.push(text.to_string()),
            DaemonMessage::Observation(_) => {
                self.observation = Some(text.to_string());
                self.waiting = None;
            }
            DaemonMessage::Waiting { .. } => self.waiting = Some(text.to_string()),
            _ => {}
        }
    }

    fn lines(&self) -> impl Iterator<Item = &String> {
        std::iter::once(&self.ready)
            .chain(&self.history)
            .chain(&self.observation)
            .chain(&self.waiting)
    }
}

fn to_json(message: &DaemonMessage) -> String {
    serde_json::to_string(message).expect("protocol messages serialize")
}

/// The relay between the daemon and the one browser teaching.
struct Relay {
    connection: Connection,
    browser: Option<WebSocket<TcpStream>>,
    replay: Replay,
    /// The keys the page holds down: released for it when it goes.
    held: Vec<KeyInput>,
}

impl Relay {
    fn run(&mut self, arrived: &Receiver<WebSocket<TcpStream>>) -> Result<Outcome, WebError> {
        loop {
            while let Some(item) = self.connection.try_next() {
                match item {
                    Incoming::Message(message) => self.pass_to_browser(&message),
                    Incoming::Unreadable(problem) => {
                        let reply = ErrorReply::new(
                            ErrorCode::BadJson,
                            format!("the relay could not read the daemon: {problem}"),
                        );
                        self.pass_to_browser(&DaemonMessage::Error(reply));
                    }
                    Incoming::Closed | Incoming::Failed(_) => {
                        if let Some(mut browser) = self.browser.take() {
                            let _ = browser.close(None);
                            let _ = browser.flush();
                        }
                        return Ok(Outcome::DaemonClosed);
                    }
                }
            }
            while let Ok(socket) = arrived.try_recv() {
                self.welcome(socket);
            }
            match self.browser.is_some() {
                true => self.take_from_browser()?,
                false => std::thread::sleep(POLL),
            }
        }
    }

    /// A browser opened the page's WebSocket: it teaches, unless another one does.
    fn welcome(&mut self, mut socket: WebSocket<TcpStream>) {
        let stream = socket.get_ref();
        let set = stream
            .set_read_timeout(Some(POLL))
            .and_then(|()| stream.set_write_timeout(Some(WRITE_TIMEOUT)))
            .and_then(|()| stream.set_nodelay(true));
        if set.is_err() {
            return;
        }
        if self.browser.is_some() {
            let busy = ErrorReply::new(
                ErrorCode::Busy,
                "another browser is teaching this session; one at a time",
            );
            let _ = socket.send(Message::text(to_json(&DaemonMessage::Error(busy))));
            let _ = socket.close(None);
            let _ = socket.flush();
            return;
        }
        let sent = self
            .replay
            .lines()
            .try_for_each(|line| socket.write(Message::text(line.clone())))
            .and_then(|()| socket.flush());
        if sent.is_ok() {
            self.browser = Some(socket);
        }
    }

    fn pass_to_browser(&mut self, message: &DaemonMessage) {
        let text = to_json(message);
        self.replay.note(message, &text);
        if let Some(browser) = &mut self.browser
            && browser.send(Message::text(text)).is_err()
        {
            self.gone()
        }
    }

    /// Passes on what the page sent (waiting up to [`POLL`] for it).
    fn take_from_browser(&mut self) -> Result<(), WebError> {
        let Some(browser) = &mut self.browser else {
            return Ok(());
        };
        match browser.read() {
            Ok(Message::Text(text)) => self.pass_to_daemon(text.as_str()),
            Ok(Message::Close(_)) => {
                self.gone();
                Ok(())
            }
            Ok(_) => Ok(()),
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                Ok(())
            }
            Err(_) => {
                self.gone();
                Ok(())
            }
        }
    }

    /// One protocol message from the page, as one line to the daemon (which checks it).
    fn pass_to_daemon(&mut self, text: &str) -> Result<(), WebError> {
        if text.contains('\n') {
            let reply = ErrorReply::new(
                ErrorCode::BadJson,
                "one protocol message per WebSocket message, without a newline",
            );
            self.pass_to_browser(&DaemonMessage::Error(reply));
            return Ok(());
        }
        if let Ok(TeacherMessage::Key { key, event }) = serde_json::from_str(text) {
            self.held.retain(|&k| k != key);
            if event == KeyEvent::Press {
                self.held.push(key);
            }
        }
        self.connection.send_line(text).map_err(WebError::Daemon)
    }

    /// The browser went away: the keys it held are released; the next one may teach.
    fn gone(&mut self) {
        self.browser = None;
        let releases: Vec<TeacherMessage> = std::mem::take(&mut self.held)
            .into_iter()
            .map(|key| TeacherMessage::Key {
                key,
                event: KeyEvent::Release,
            })
            .collect();
        let _ = self.connection.send(&releases);
    }
}
