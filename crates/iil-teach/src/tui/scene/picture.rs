//! A scene's picture (a camera's view) with half blocks: each cell shows two pixels, the upper
//! as the foreground of `▀`, the lower as its background — as near to the picture as a
//! terminal cell gets (braille dots would give one colour per cell).

use iil_envs::Image;
use ratatui::{buffer::Buffer, layout::Rect, style::Color};

use super::Viewport;

/// Draws `image` filling the world rectangle at `origin` of `size` (row 0 at the top), each
/// half cell taking the nearest pixel.
pub(super) fn draw(
    view: &Viewport,
    origin: [f32; 2],
    size: [f32; 2],
    image: &Image,
    area: Rect,
    buf: &mut Buffer,
) {
    let cell_w = (view.x[1] - view.x[0]) / f64::from(area.width);
    let cell_h = (view.y[1] - view.y[0]) / f64::from(area.height);
    let [x0, y0] = origin.map(f64::from);
    let [w, h] = size.map(f64::from);
    let pixel = |x: f64, y: f64| -> Option<Color> {
        let (u, v) = ((x - x0) / w, (y0 + h - y) / h);
        if !(0.0..1.0).contains(&u) || !(0.0..1.0).contains(&v) {
            return None;
        }
        let (col, row) = (
            (u * image.width as f64) as usize,
            (v * image.height as f64) as usize,
        );
        let i = 3 * (row * image.width + col);
        let rgb = image.rgb.get(i..i + 3)?;
        Some(Color::Rgb(rgb[0], rgb[1], rgb[2]))
    };
    for j in 0..area.height {
        for i in 0..area.width {
            let x = view.x[0] + (f64::from(i) + 0.5) * cell_w;
            let y = |half: f64| view.y[1] - (f64::from(j) + half) * cell_h;
            let cell = &mut buf[(area.x + i, area.y + j)];
            match (pixel(x, y(0.25)), pixel(x, y(0.75))) {
                (Some(upper), Some(lower)) => cell.set_symbol("▀").set_fg(upper).set_bg(lower),
                (Some(upper), None) => cell.set_symbol("▀").set_fg(upper),
                (None, Some(lower)) => cell.set_symbol("▄").set_fg(lower),
                (None, None) => continue,
            };
        }
    }
}
