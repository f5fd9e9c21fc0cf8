//! The video files of `render`: MP4 through ffmpeg (raw RGB frames piped to it), GIF with the
//! `gif` crate and animated lossless WebP with `image-webp`, both pure Rust.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use anyhow::{Context, bail};
use iil_envs::Image;

/// A video format, by the output file's extension.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Format {
    /// H.264 (or ffmpeg's default MP4 codec), through ffmpeg.
    Mp4,
    /// An animated GIF (256 colours a frame).
    Gif,
    /// An animated lossless WebP.
    Webp,
}

impl Format {
    /// The format of `path`'s extension.
    pub fn of(path: &Path) -> anyhow::Result<Format> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_lowercase);
        Ok(match extension.as_deref() {
            Some("mp4") => Format::Mp4,
            Some("gif") => Format::Gif,
            Some("webp") => Format::Webp,
            _ => bail!(
                "{}: the video's name must end in .mp4, .gif or .webp",
                path.display()
            ),
        })
    }
}

/// Frames going into a video file.
pub trait Encoder {
    /// Adds the next frame (every frame has the video's size).
    fn frame(&mut self, image: &Image) -> anyhow::Result<()>;
    /// Writes what is left and closes the file.
    fn finish(self: Box<Self>) -> anyhow::Result<()>;
}

/// An encoder of `format` writing `path`: `width` × `height` frames at `fps`. For MP4 ffmpeg
/// must be on PATH; its absence is said before anything is replayed.
pub fn encoder(
    format: Format,
    path: &Path,
    (width, height): (usize, usize),
    fps: f64,
) -> anyhow::Result<Box<dyn Encoder>> {
    let create = || File::create(path).with_context(|| format!("creating {}", path.display()));
    Ok(match format {
        Format::Mp4 => Box::new(Mp4::start(path, width, height, fps)?),
        Format::Gif => {
            let too_large = || {
                format!("GIF frames are at most 65535 pixels wide and high, not {width}x{height}")
            };
            let w = u16::try_from(width).with_context(too_large)?;
            let h = u16::try_from(height).with_context(too_large)?;
            let mut gif = gif::Encoder::new(BufWriter::new(create()?), w, h, &[])?;
            gif.set_repeat(gif::Repeat::Infinite)?;
            Box::new(Gif {
                gif,
                delay: (100.0 / fps).round().clamp(1.0, f64::from(u16::MAX)) as u16,
            })
        }
        Format::Webp => {
            if !(1..=WEBP_MAX_SIDE).contains(&width) || !(1..=WEBP_MAX_SIDE).contains(&height) {
                bail!(
                    "WebP frames are at most {WEBP_MAX_SIDE} pixels wide and high, not {width}x{height}"
                );
            }
            Box::new(Webp {
                file: create()?,
                path: path.to_path_buf(),
                size: (width, height),
                duration_ms: (1000.0 / fps).round().clamp(1.0, f64::from(0xff_ffff)) as u32,
                frames: Vec::new(),
            })
        }
    })
}

struct Gif {
    gif: gif::Encoder<BufWriter<File>>,
    /// Each frame's time, centiseconds.
    delay: u16,
}

/// NeuQuant's sampling: 1 (best) to 30 (fastest); 10 is the gif crate's advised compromise.
const GIF_QUANTISER_SPEED: i32 = 10;

impl Encoder for Gif {
    fn frame(&mut self, image: &Image) -> anyhow::Result<()> {
        let (w, h) = (image.width as u16, image.height as u16);
        let mut frame = gif::Frame::from_rgb_speed(w, h, &image.rgb, GIF_QUANTISER_SPEED);
        frame.delay = self.delay;
        self.gif.write_frame(&frame)?;
        Ok(())
    }

    fn finish(self: Box<Self>) -> anyhow::Result<()> {
        let mut out = self.gif.into_inner()?;
        out.flush()?;
        Ok(())
    }
}

/// The largest side of a WebP image.
const WEBP_MAX_SIDE: usize = 16384;

/// An animated WebP: a VP8X header with the animation flag, an ANIM chunk and one ANMF chunk
/// a frame holding its lossless VP8L bitstream (the WebP container specification). The
/// frames are kept in memory until the file is written, since RIFF's size comes first.
struct Webp {
    file: File,
    path: PathBuf,
    size: (usize, usize),
    duration_ms: u32,
    /// The ANMF chunks.
    frames: Vec<u8>,
}

impl Encoder for Webp {
    fn frame(&mut self, image: &Image) -> anyhow::Result<()> {
        let mut still = Vec::new();
        image_webp::WebPEncoder::new(&mut still).encode(
            &image.rgb,
            image.width as u32,
            image.height as u32,
            image_webp::ColorType::Rgb8,
        )?;
        // A still lossless WebP is RIFF, its size, WEBP, then the VP8L chunk.
        let vp8l = still.get(12..).filter(|c| c.starts_with(b"VP8L"));
        let vp8l = vp8l.context("image-webp wrote no VP8L chunk")?;
        let mut anmf = Vec::with_capacity(16 + vp8l.len());
        anmf.extend_from_slice(&[0; 6]); // frame x / 2, y / 2: the canvas' corner
        anmf.extend_from_slice(&u24(self.size.0 as u32 - 1));
        anmf.extend_from_slice(&u24(self.size.1 as u32 - 1));
        anmf.extend_from_slice(&u24(self.duration_ms));
        anmf.push(0b10); // no blending with the frame before, no disposal
        anmf.extend_from_slice(vp8l);
        chunk(&mut self.frames, b"ANMF", &anmf);
        Ok(())
    }

    fn finish(mut self: Box<Self>) -> anyhow::Result<()> {
        let mut vp8x = vec![0b10, 0, 0, 0]; // the animation flag, reserved bytes
        vp8x.extend_from_slice(&u24(self.size.0 as u32 - 1));
        vp8x.extend_from_slice(&u24(self.size.1 as u32 - 1));
        let mut body = b"WEBP".to_vec();
        chunk(&mut body, b"VP8X", &vp8x);
        // Background black (B, G, R, A), looping for ever.
        chunk(&mut body, b"ANIM", &[0, 0, 0, 255, 0, 0]);
        body.append(&mut self.frames);
        let mut out = BufWriter::new(&self.file);
        out.write_all(b"RIFF")?;
        out.write_all(&(body.len() as u32).to_le_bytes())?;
        out.write_all(&body)?;
        out.flush()
            .with_context(|| format!("writing {}", self.path.display()))
    }
}

/// A 24-bit little-endian field.
fn u24(v: u32) -> [u8; 3] {
    let [a, b, c, _] = v.to_le_bytes();
    [a, b, c]
}

/// Appends a RIFF chunk: its tag, size and data, padded to an even size.
fn chunk(out: &mut Vec<u8>, tag: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(tag);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
    if data.len() % 2 == 1 {
        out.push(0);
    }
}

/// ffmpeg reading raw RGB frames on its stdin.
struct Mp4 {
    child: Child,
    stdin: Option<BufWriter<ChildStdin>>,
}

impl Mp4 {
    fn start(path: &Path, width: usize, height: usize, fps: f64) -> anyhow::Result<Mp4> {
        let Some(ffmpeg) = on_path("ffmpeg") else {
            bail!(
                "writing MP4 needs ffmpeg, which is not on PATH: install it (Debian: apt-get \
                 install ffmpeg), or write a .gif or .webp, which need nothing else"
            );
        };
        let mut child = Command::new(ffmpeg)
            .args(["-hide_banner", "-loglevel", "error", "-y"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24"])
            .args([
                "-s",
                &format!("{width}x{height}"),
                "-framerate",
                &fps.to_string(),
            ])
            .args(["-i", "-"])
            // yuv420p, which every player takes, wants an even width and height.
            .args([
                "-vf",
                "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                "-pix_fmt",
                "yuv420p",
            ])
            .args(["-movflags", "+faststart"])
            .arg(path)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .context("starting ffmpeg")?;
        let stdin = child.stdin.take().map(BufWriter::new);
        Ok(Mp4 { child, stdin })
    }
}

impl Encoder for Mp4 {
    fn frame(&mut self, image: &Image) -> anyhow::Result<()> {
        let stdin = self.stdin.as_mut().context("ffmpeg's input is closed")?;
        stdin
            .write_all(&image.rgb)
            .context("piping a frame to ffmpeg (its message is above)")
    }

    fn finish(mut self: Box<Self>) -> anyhow::Result<()> {
        if let Some(mut stdin) = self.stdin.take() {
            stdin.flush().context("piping the frames to ffmpeg")?;
        }
        let status = self.child.wait().context("waiting for ffmpeg")?;
        if !status.success() {
            bail!("ffmpeg failed ({status}; its message is above)");
        }
        Ok(())
    }
}

/// The program `name` in a directory of PATH.
fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(name))
        .find(|candidate| candidate.is_file())
}
