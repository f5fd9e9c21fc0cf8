//! The server's side of a browser's requests: the page, its WebSocket, and the refusals. A
//! request must carry the session's token (`?token=`); a WebSocket must also come from the
//! page's own origin, so another site open in the browser cannot speak for the person.

use std::io::{self, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use tungstenite::WebSocket;

/// The page: one file of HTML, CSS and plain JavaScript drawing on canvases.
pub const PAGE: &str = include_str!("page.html");

/// The longest request head read (a browser's is well under 8 KiB).
const MAX_HEAD: usize = 16 * 1024;
/// How long a connection may take to send its request head.
const HEAD_TIMEOUT: Duration = Duration::from_secs(5);

/// What a browser asked for, as far as the server cares.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Request {
    /// The path without its query.
    pub path: String,
    /// The `token` of the query.
    pub token: Option<String>,
    /// It asks to open a WebSocket.
    pub upgrade: bool,
    /// The `Origin` header.
    pub origin: Option<String>,
    /// The `Host` header.
    pub host: Option<String>,
}

/// What the server does with a request.
#[derive(Debug, PartialEq, Eq)]
pub enum Route {
    /// Send the page.
    Page,
    /// Open the WebSocket.
    Socket,
    /// Refuse with this status and reason.
    Refuse(u16, &'static str),
}

impl Request {
    /// Parses a request head (through its blank line); `None` while it is incomplete.
    pub fn parse(head: &[u8]) -> Result<Option<(Request, usize)>, httparse::Error> {
        let mut headers = [httparse::EMPTY_HEADER; 64];
        let mut request = httparse::Request::new(&mut headers);
        let length = match request.parse(head)? {
            httparse::Status::Complete(n) => n,
            httparse::Status::Partial => return Ok(None),
        };
        let header = |name: &str| {
            request
                .headers
                .iter()
                .find(|h| h.name.eq_ignore_ascii_case(name))
                .map(|h| String::from_utf8_lossy(h.value).into_owned())
        };
        let target = request.path.unwrap_or("/");
        let (path, query) = target.split_once('?').unwrap_or((target, ""));
        let token = query
            .split('&')
            .find_map(|pair| pair.strip_prefix("token="))
            .map(str::to_string);
        let upgrade = header("upgrade").is_some_and(|u| u.eq_ignore_ascii_case("websocket"));
        let parsed = Request {
            path: path.to_string(),
            token,
            upgrade,
            origin: header("origin"),
            host: header("host"),
        };
        Ok(Some((parsed, length)))
    }

    /// Where the request goes, for a session whose token is `token`.
    pub fn route(&self, token: &str) -> Route {
        if self.token.as_deref() != Some(token) {
            return Route::Refuse(
                403,
                "a request needs the session's token: open the URL iil-teach web printed",
            );
        }
        match (self.path.as_str(), self.upgrade) {
            ("/" | "/index.html", false) => Route::Page,
            ("/ws", true) if self.same_origin() => Route::Socket,
            ("/ws", true) => Route::Refuse(403, "the WebSocket is only for the page's own origin"),
            _ => Route::Refuse(404, "no such page"),
        }
    }

    /// The `Origin` is the page's own: `http://` and the host the browser asked for.
    fn same_origin(&self) -> bool {
        match (&self.origin, &self.host) {
            (Some(origin), Some(host)) => origin.strip_prefix("http://") == Some(host.as_str()),
            _ => false,
        }
    }
}

/// Reads a connection's request head without consuming it (a WebSocket's handshake reads it
/// again).
pub fn peek_request(stream: &TcpStream) -> io::Result<Request> {
    let deadline = Instant::now() + HEAD_TIMEOUT;
    let mut buffer = vec![0u8; MAX_HEAD];
    stream.set_read_timeout(Some(HEAD_TIMEOUT))?;
    loop {
        let n = stream.peek(&mut buffer)?;
        if n == 0 {
            return Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                "closed before its request",
            ));
        }
        match Request::parse(&buffer[..n]) {
            Ok(Some((request, _))) => return Ok(request),
            Ok(None) if n < MAX_HEAD && Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(2));
            }
            Ok(None) => {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidData,
                    "request head too long or too slow",
                ));
            }
            Err(e) => return Err(io::Error::new(io::ErrorKind::InvalidData, e)),
        }
    }
}

/// Answers a plain request: consumes its head, writes `status` with `body`, closes.
pub fn respond(
    mut stream: TcpStream,
    status: u16,
    content_type: &str,
    body: &str,
) -> io::Result<()> {
    let mut head = [0u8; MAX_HEAD];
    let n = stream.peek(&mut head)?;
    if let Ok(Some((_, length))) = Request::parse(&head[..n]) {
        let mut consumed = vec![0u8; length];
        stream.read_exact(&mut consumed)?;
    }
    let reason = match status {
        200 => "OK",
        403 => "Forbidden",
        404 => "Not Found",
        _ => "Error",
    };
    write!(
        stream,
        "HTTP/1.1 {status} {reason}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\n\
         Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )?;
    stream.flush()
}

/// Opens the WebSocket of a request routed to [`Route::Socket`].
pub fn open_socket(stream: TcpStream) -> io::Result<WebSocket<TcpStream>> {
    stream.set_read_timeout(Some(HEAD_TIMEOUT))?;
    tungstenite::accept(stream).map_err(|e| io::Error::other(format!("WebSocket handshake: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(head: &str) -> Request {
        Request::parse(head.as_bytes()).unwrap().unwrap().0
    }

    #[test]
    fn the_page_needs_the_token() {
        let page = request("GET /?token=abc HTTP/1.1\r\nHost: 127.0.0.1:8765\r\n\r\n");
        assert_eq!(page.route("abc"), Route::Page);
        assert!(matches!(page.route("abd"), Route::Refuse(403, _)));
        let bare = request("GET / HTTP/1.1\r\nHost: 127.0.0.1:8765\r\n\r\n");
        assert!(matches!(bare.route("abc"), Route::Refuse(403, _)));
        let other = request("GET /x?token=abc HTTP/1.1\r\nHost: h\r\n\r\n");
        assert!(matches!(other.route("abc"), Route::Refuse(404, _)));
    }

    #[test]
    fn the_socket_is_only_for_the_pages_origin() {
        let head = |origin: &str| {
            request(&format!(
                "GET /ws?token=abc HTTP/1.1\r\nHost: localhost:9000\r\nUpgrade: websocket\r\n\
                 Connection: Upgrade\r\nOrigin: {origin}\r\n\r\n"
            ))
        };
        // Through an ssh tunnel the host is the tunnel's: the same origin all the same.
        assert_eq!(head("http://localhost:9000").route("abc"), Route::Socket);
        assert!(matches!(
            head("http://evil.example").route("abc"),
            Route::Refuse(403, _)
        ));
        assert!(matches!(
            head("http://localhost:9001").route("abc"),
            Route::Refuse(403, _)
        ));
    }

    #[test]
    fn a_partial_head_is_none_and_garbage_an_error() {
        assert_eq!(
            Request::parse(b"GET / HTTP/1.1\r\nHost: x\r\n").unwrap(),
            None
        );
        assert!(Request::parse(b"\x00\x01 nonsense\r\n\r\n").is_err());
    }
}
