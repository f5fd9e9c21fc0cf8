//! Image observations as Foxglove's `foxglove.RawImage`, JSON-encoded (pixels in base64).

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD;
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

/// Standard base64 with padding (RFC 4648 §4), as JSON schemas' `contentEncoding: base64`.
pub fn base64(bytes: &[u8]) -> String {
    STANDARD.encode(bytes)
}

/// The bytes of standard base64 with padding ([`base64()`]'s); anything else is an error.
pub fn base64_decode(text: &str) -> Result<Vec<u8>, String> {
    STANDARD
        .decode(text)
        .map_err(|e| format!("not base64: {e}"))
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
