//! The state's values by name, one a line, in as many columns as fit: beside a scene, or in
//! its place for an observation without one.

use ratatui::{buffer::Buffer, layout::Rect, style::Style};

/// Width of one `name = value` column.
pub const COLUMN: u16 = 28;

/// Lists `state` in `area`, each value by its name in `names` (`?` past their end).
pub fn draw(names: &[String], state: &[f32], area: Rect, buf: &mut Buffer) {
    if area.is_empty() {
        return;
    }
    let columns = usize::from((area.width / COLUMN).max(1));
    let rows = usize::from(area.height);
    for (i, value) in state.iter().enumerate().take(columns * rows) {
        let (column, row) = (i / rows, i % rows);
        let name = names.get(i).map_or("?", String::as_str);
        let text = format!("{name:>16} = {value:>9.4}");
        let x = area.x + column as u16 * COLUMN;
        let width = COLUMN.min(area.right() - x);
        buf.set_stringn(
            x,
            area.y + row as u16,
            text,
            usize::from(width),
            Style::default(),
        );
    }
}
