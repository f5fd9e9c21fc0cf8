//! `iil-teach render --mcap OUT.mcap`: the log with the episode's frames beside its channels,
//! as Foxglove's `foxglove.CompressedImage` (PNG), so Foxglove plays the episode with its plots.

use std::path::Path;

use anyhow::Context;
use iil_envs::Image;
use iil_teach::log::{AddedChannel, base64, copy_with_channel};

/// The frames' topic in the output.
pub const TOPIC: &str = "/iil/render";

/// Foxglove's schema of a compressed image (its JSON form).
const COMPRESSED_IMAGE: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"foxglove.CompressedImage","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},"frame_id":{"type":"string"},"data":{"type":"string","contentEncoding":"base64"},"format":{"type":"string"}}}"#;

/// The episode's frames as PNG, kept until the copy is written.
#[derive(Default)]
pub struct Frames(Vec<Vec<u8>>);

impl Frames {
    /// Keeps `image`.
    pub fn push(&mut self, image: &Image) {
        self.0.push(iil_envs::png_bytes(image));
    }

    /// Writes the log at `log` with the frames to `out`: frame k at the log time of the
    /// episode's step k (`step_times`), the frame after its last step one control period
    /// after it.
    pub fn write(
        self,
        log: &Path,
        out: &Path,
        step_times: &[u64],
        control_dt: f64,
    ) -> anyhow::Result<()> {
        let period = (control_dt * 1e9).round() as u64;
        let last = step_times.last().copied().unwrap_or(0);
        let times = step_times
            .iter()
            .copied()
            .chain((1..).map(|k| last + k * period));
        let messages = self
            .0
            .into_iter()
            .zip(times)
            .map(|(png, t)| {
                let message = serde_json::json!({
                    "timestamp": {"sec": t / 1_000_000_000, "nsec": t % 1_000_000_000},
                    "frame_id": "iil",
                    "data": base64(&png),
                    "format": "png",
                });
                (t, message.to_string().into_bytes())
            })
            .collect();
        let channel = AddedChannel {
            topic: TOPIC.into(),
            schema_name: "foxglove.CompressedImage".into(),
            schema: COMPRESSED_IMAGE.into(),
            messages,
        };
        copy_with_channel(log, out, channel)
            .with_context(|| format!("writing {}", out.display()))?;
        Ok(())
    }
}
