//! Saving an image (an observation, a rendered frame) as PNG, to look at what the agent sees.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use crate::Image;

/// Writes `image` (8-bit RGB) to `path` as a PNG.
pub fn write_png(image: &Image, path: &Path) -> std::io::Result<()> {
    encode_png(image, BufWriter::new(File::create(path)?))
}

/// `image` (8-bit RGB) as the bytes of a PNG file.
pub fn png_bytes(image: &Image) -> Vec<u8> {
    let mut bytes = Vec::new();
    encode_png(image, &mut bytes).expect("writing to memory does not fail");
    bytes
}

fn encode_png(image: &Image, out: impl Write) -> std::io::Result<()> {
    let mut encoder = png::Encoder::new(out, image.width as u32, image.height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
    writer
        .write_image_data(&image.rgb)
        .map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_a_decodable_png() {
        let image = Image {
            height: 2,
            width: 3,
            rgb: (0..18).map(|i| i as u8 * 10).collect(),
        };
        let path = std::env::temp_dir().join(format!("iil_frame_{}.png", std::process::id()));
        write_png(&image, &path).unwrap();
        let decoder = png::Decoder::new(std::io::BufReader::new(File::open(&path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (3, 2));
        assert_eq!(&buf[..info.buffer_size()], &image.rgb[..]);
        std::fs::remove_file(path).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes(&image)));
        let mut reader = decoder.read_info().unwrap();
        reader.next_frame(&mut buf).unwrap();
        assert_eq!(&buf[..info.buffer_size()], &image.rgb[..]);
    }
}
