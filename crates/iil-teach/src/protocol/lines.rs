//! Splitting the input stream into lines, with the line-length limit and the UTF-8 check.

use std::io::{self, BufRead};

use super::{ErrorCode, ErrorReply, MAX_LINE_BYTES};

/// Reads newline-terminated lines (a final line without newline counts too; a trailing `\r`
/// is dropped, and not counted: the limit is on the line's text, `\n` and `\r\n` ended
/// alike). A line longer than the limit is skipped to its end and answered with one
/// `line_too_long` error; memory stays bounded by the limit whatever the input.
pub struct LineReader<R> {
    inner: R,
    buf: Vec<u8>,
    number: u64,
    limit: usize,
}

impl<R: BufRead> LineReader<R> {
    /// A reader with the protocol's limit of [`MAX_LINE_BYTES`].
    pub fn new(inner: R) -> Self {
        Self::with_limit(inner, MAX_LINE_BYTES)
    }

    /// A reader refusing lines longer than `limit` bytes (without the newline).
    pub fn with_limit(inner: R, limit: usize) -> Self {
        LineReader {
            inner,
            buf: Vec::new(),
            number: 0,
            limit,
        }
    }

    /// The number of lines read so far.
    pub fn line_number(&self) -> u64 {
        self.number
    }

    /// The next line and its 1-based number: its text, or the error reply for it. `Ok(None)` at
    /// the end of the input; `Err` only for an I/O error of the input itself.
    #[allow(clippy::type_complexity)]
    pub fn next_line(&mut self) -> io::Result<Option<(u64, Result<&str, ErrorReply>)>> {
        self.buf.clear();
        let mut length = 0usize;
        let mut last = None;
        let mut any = false;
        loop {
            let available = match self.inner.fill_buf() {
                Ok(bytes) => bytes,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            };
            if available.is_empty() {
                if !any {
                    return Ok(None);
                }
                break;
            }
            any = true;
            let newline = available.iter().position(|&b| b == b'\n');
            let content = &available[..newline.unwrap_or(available.len())];
            length += content.len();
            last = content.last().copied().or(last);
            // One byte over the limit is kept: it may be the `\r` of a CRLF line.
            if length <= self.limit + 1 {
                self.buf.extend_from_slice(content);
            }
            let used = newline.map_or(available.len(), |i| i + 1);
            self.inner.consume(used);
            if newline.is_some() {
                break;
            }
        }
        self.number += 1;
        let line = self.number;
        if last == Some(b'\r') {
            length -= 1;
        }
        if length > self.limit {
            let message = format!(
                "line of {length} bytes is longer than the limit of {} bytes",
                self.limit
            );
            return Ok(Some((
                line,
                Err(ErrorReply::at(line, ErrorCode::LineTooLong, message)),
            )));
        }
        if last == Some(b'\r') {
            self.buf.pop();
        }
        let text = std::str::from_utf8(&self.buf).map_err(|e| {
            let message = format!("invalid UTF-8 at byte {}", e.valid_up_to());
            ErrorReply::at(line, ErrorCode::InvalidUtf8, message)
        });
        Ok(Some((line, text)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(input: &[u8], limit: usize) -> Vec<Result<String, ErrorCode>> {
        let mut r = LineReader::with_limit(io::BufReader::with_capacity(7, input), limit);
        let mut out = Vec::new();
        while let Some((n, line)) = r.next_line().unwrap() {
            assert_eq!(n as usize, out.len() + 1);
            out.push(line.map(str::to_string).map_err(|e| e.code));
        }
        out
    }

    #[test]
    fn splits_lines_across_buffer_refills() {
        let got = all(b"{\"a\":1}\r\nsecond line here\n\nlast", 100);
        let want = ["{\"a\":1}", "second line here", "", "last"];
        assert_eq!(got, want.map(|s| Ok(s.to_string())));
        assert!(all(b"", 10).is_empty());
    }

    #[test]
    fn long_lines_are_refused_once_and_skipped() {
        let mut input = vec![b'x'; 50];
        input.extend_from_slice(b"\nok\n");
        input.extend_from_slice(&[b'y'; 11]);
        let got = all(&input, 10);
        assert_eq!(
            got,
            vec![
                Err(ErrorCode::LineTooLong),
                Ok("ok".into()),
                Err(ErrorCode::LineTooLong)
            ]
        );
        assert_eq!(all(&[b'z'; 10], 10), vec![Ok("z".repeat(10))]);
    }

    #[test]
    fn the_limit_counts_the_text_without_a_crlf_ending() {
        let line = |ending: &[u8]| [&[b'c'; 10][..], ending].concat();
        let want = || Ok("c".repeat(10));
        let input = [line(b"\r\n"), line(b"\n"), line(b"\r")].concat();
        assert_eq!(all(&input, 10), vec![want(), want(), want()]);
        // One byte more is too long, however the line ends.
        let input = [line(b"c\r\n"), b"ok\n".to_vec(), line(b"c\r")].concat();
        assert_eq!(
            all(&input, 10),
            vec![
                Err(ErrorCode::LineTooLong),
                Ok("ok".into()),
                Err(ErrorCode::LineTooLong)
            ]
        );
    }

    #[test]
    fn invalid_utf8_is_refused_and_reading_goes_on() {
        let got = all(b"ab\xff\xfe\n\xc3\xa9t\xc3\xa9\n", 100);
        assert_eq!(got, vec![Err(ErrorCode::InvalidUtf8), Ok("été".into())]);
    }
}
