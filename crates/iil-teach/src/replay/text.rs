//! Text on a frame: lines in a translucent panel at the top left, drawn with the bundled font
//! (Inconsolata, SIL Open Font License, `data/fonts/`), rasterised by fontdue. No system font
//! is read.

use std::collections::HashMap;
use std::sync::OnceLock;

use fontdue::{Font, FontSettings, Metrics};
use iil_envs::Image;

/// The bundled font's file.
const FONT_FILE: &[u8] = include_bytes!("../../../../data/fonts/Inconsolata.otf");

/// The bundled font, parsed once.
fn font() -> &'static Font {
    static FONT: OnceLock<Font> = OnceLock::new();
    FONT.get_or_init(|| {
        Font::from_bytes(FONT_FILE, FontSettings::default())
            .expect("the bundled font (data/fonts/Inconsolata.otf) parses")
    })
}

/// The panel's margin and padding, in text heights.
const MARGIN: f32 = 0.4;
/// How much of a pixel under the panel shows through.
const SHOW_THROUGH: f32 = 0.2;

/// Writes lines of text at one size, keeping the glyphs it has rasterised.
pub(crate) struct Painter {
    px: f32,
    ascent: f32,
    line_height: f32,
    glyphs: HashMap<char, (Metrics, Vec<u8>)>,
}

impl Painter {
    /// Text `px` pixels high.
    pub(crate) fn new(px: f32) -> Self {
        let lines = font().horizontal_line_metrics(px);
        let (ascent, line_height) = lines.map_or((px, px * 1.2), |m| (m.ascent, m.new_line_size));
        Painter {
            px,
            ascent,
            line_height,
            glyphs: HashMap::new(),
        }
    }

    /// A painter whose text suits a frame `height` pixels high (at least 12 px).
    pub(crate) fn for_height(height: usize) -> Self {
        Painter::new((height as f32 / 26.0).round().max(12.0))
    }

    fn glyph(&mut self, c: char) -> &(Metrics, Vec<u8>) {
        let px = self.px;
        self.glyphs
            .entry(c)
            .or_insert_with(|| font().rasterize(c, px))
    }

    /// The width of `text` in pixels.
    fn width(&mut self, text: &str) -> f32 {
        text.chars().map(|c| self.glyph(c).0.advance_width).sum()
    }

    /// Draws `lines` (text, colour) in a dark translucent panel at the top left of `image`.
    pub(crate) fn panel(&mut self, image: &mut Image, lines: &[(String, [u8; 3])]) {
        let pad = MARGIN * self.px;
        let widest = lines
            .iter()
            .map(|(text, _)| self.width(text))
            .fold(0.0, f32::max);
        let right = (pad + widest + pad).ceil() as usize;
        let bottom = (pad + self.line_height * lines.len() as f32 + pad).ceil() as usize;
        darken(image, right.min(image.width), bottom.min(image.height));
        for (i, (text, color)) in lines.iter().enumerate() {
            let baseline = pad + self.ascent + self.line_height * i as f32;
            self.line(image, pad, baseline, text, *color);
        }
    }

    /// Draws `text` from `x` on the baseline `baseline`.
    fn line(&mut self, image: &mut Image, x: f32, baseline: f32, text: &str, color: [u8; 3]) {
        let mut pen = x;
        for c in text.chars() {
            let (metrics, coverage) = self.glyph(c);
            let left = pen.round() as i64 + i64::from(metrics.xmin);
            let top = (baseline.round() as i64) - i64::from(metrics.ymin) - metrics.height as i64;
            blend(image, left, top, metrics.width, coverage, color);
            pen += metrics.advance_width;
        }
    }
}

/// Dims the pixels of the rectangle from the top left to (`right`, `bottom`).
fn darken(image: &mut Image, right: usize, bottom: usize) {
    let row = 3 * image.width;
    for y in 0..bottom {
        for v in &mut image.rgb[y * row..y * row + 3 * right] {
            *v = (f32::from(*v) * SHOW_THROUGH) as u8;
        }
    }
}

/// Paints `color` over `image` through a glyph's `coverage` (rows of `width`), its top left at
/// (`left`, `top`); what falls outside the image is left out.
fn blend(image: &mut Image, left: i64, top: i64, width: usize, coverage: &[u8], color: [u8; 3]) {
    if width == 0 {
        return;
    }
    for (dy, row) in coverage.chunks_exact(width).enumerate() {
        let y = top + dy as i64;
        if y < 0 || y >= image.height as i64 {
            continue;
        }
        for (dx, &a) in row.iter().enumerate() {
            let x = left + dx as i64;
            if a == 0 || x < 0 || x >= image.width as i64 {
                continue;
            }
            let at = 3 * (y as usize * image.width + x as usize);
            let a = f32::from(a) / 255.0;
            for (v, c) in image.rgb[at..at + 3].iter_mut().zip(color) {
                *v = (f32::from(*v) * (1.0 - a) + f32::from(c) * a).round() as u8;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn black(width: usize, height: usize) -> Image {
        Image {
            height,
            width,
            rgb: vec![0; 3 * width * height],
        }
    }

    #[test]
    fn the_bundled_font_writes_legible_text_in_its_panel() {
        let mut image = black(200, 60);
        let mut painter = Painter::new(16.0);
        painter.panel(&mut image, &[("step 12".into(), [255, 255, 255])]);
        let lit: Vec<(usize, usize)> = (0..60)
            .flat_map(|y| (0..200).map(move |x| (x, y)))
            .filter(|&(x, y)| image.rgb[3 * (y * 200 + x)] > 128)
            .collect();
        // Seven characters of ink, all inside the panel at the top left.
        assert!(lit.len() > 100, "{}", lit.len());
        assert!(lit.iter().all(|&(x, y)| x < 80 && y < 30), "{lit:?}");
        // A wider text takes more room: glyphs have advances.
        assert!(painter.width("step 123") > painter.width("step 12"));
    }

    #[test]
    fn the_panel_dims_what_is_under_it_and_text_is_clipped_at_the_edges() {
        let mut image = Image {
            height: 20,
            width: 20,
            rgb: vec![200; 3 * 20 * 20],
        };
        Painter::new(30.0).panel(&mut image, &[("a long line of text".into(), [0, 0, 0])]);
        assert!(image.rgb[0] < 200);
        assert_eq!(image.rgb.len(), 3 * 20 * 20);
    }
}
