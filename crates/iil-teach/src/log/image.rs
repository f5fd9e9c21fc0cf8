//! Image observations as Foxglove's `foxglove.RawImage`, JSON-encoded (pixels in base64).

use iil_envs::Image;
use serde::{Deserialize, Serialize};

/// `foxglove.RawImage`'s timestamp.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: u64,
    /// Nanoseconds past `sec`.
    pub nsec: u32,
}

impl Time {
    /// The time `ns` nanoseconds after the epoch of the log (its start).
    pub fn from_nanos(ns: u64) -> Self {
        Time {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// A `foxglove.RawImage` message: Foxglove shows it as a camera image.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawImage {
    /// The log time of the image.
    pub timestamp: Time,
    /// Always `"camera"`.
    pub frame_id: String,
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Always `"rgb8"` here.
    pub encoding: String,
    /// Bytes per row.
    pub step: u32,
    /// The pixels, base64.
    pub data: String,
}

impl RawImage {
    /// The message for an env's RGB image at `log_time` nanoseconds.
    pub fn rgb8(log_time: u64, image: &Image) -> Self {
        RawImage {
            timestamp: Time::from_nanos(log_time),
            frame_id: "camera".into(),
            width: image.width as u32,
            height: image.height as u32,
            encoding: "rgb8".into(),
            step: 3 * image.width as u32,
            data: base64(&image.rgb),
        }
    }
}

const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard base64 with padding (RFC 4648 §4), as JSON schemas' `contentEncoding: base64`.
pub fn base64(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = u32::from(b[0]) << 16 | u32::from(b[1]) << 8 | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// The bytes of standard base64 with padding ([`base64()`]'s); anything else is an error.
pub fn base64_decode(text: &str) -> Result<Vec<u8>, String> {
    let text = text.as_bytes();
    if !text.len().is_multiple_of(4) {
        return Err(format!(
            "{} base64 characters are not groups of 4",
            text.len()
        ));
    }
    let sextet = |c: u8| match c {
        b'A'..=b'Z' => Some(c - b'A'),
        b'a'..=b'z' => Some(c - b'a' + 26),
        b'0'..=b'9' => Some(c - b'0' + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    };
    let mut out = Vec::with_capacity(text.len() / 4 * 3);
    let groups = text.len() / 4;
    for (g, group) in text.chunks(4).enumerate() {
        // Padding only at the end: `xx==` or `xxx=`.
        let pad = if g + 1 == groups {
            group.iter().rev().take_while(|&&c| c == b'=').count()
        } else {
            0
        };
        if pad > 2 {
            return Err("a base64 group of padding only".into());
        }
        let mut n = 0u32;
        for (i, &c) in group.iter().enumerate() {
            let v = if i >= 4 - pad {
                0
            } else {
                sextet(c).ok_or(format!("{:?} is not a base64 character", c as char))?
            };
            n = n << 6 | u32::from(v);
        }
        out.extend_from_slice(&n.to_be_bytes()[1..4 - pad]);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_test_vectors() {
        let cases = [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ];
        for (plain, encoded) in cases {
            assert_eq!(base64(plain.as_bytes()), encoded);
        }
        assert_eq!(base64(&[0xff, 0xfe, 0xfd]), "//79");
        for (plain, encoded) in cases {
            assert_eq!(base64_decode(encoded).unwrap(), plain.as_bytes());
        }
        let bytes: Vec<u8> = (0..=255).collect();
        assert_eq!(base64_decode(&base64(&bytes)).unwrap(), bytes);
        for bad in ["Zg=", "Z===", "Zg==Zg==", "Zm9*"] {
            assert!(base64_decode(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn raw_image_fields() {
        let image = Image {
            height: 2,
            width: 3,
            rgb: vec![7; 18],
        };
        let m = RawImage::rgb8(2_500_000_000, &image);
        assert_eq!(
            m.timestamp,
            Time {
                sec: 2,
                nsec: 500_000_000
            }
        );
        assert_eq!((m.width, m.height, m.step), (3, 2, 9));
        assert_eq!(m.data.len(), 24);
    }
}
