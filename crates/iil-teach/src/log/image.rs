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
