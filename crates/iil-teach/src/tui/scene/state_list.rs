//! Any env: its state components by name, one a line, in as many columns as fit.

use ratatui::{buffer::Buffer, layout::Rect, style::Style};

/// Lists the state's values by name.
#[derive(Clone, Debug, PartialEq)]
pub struct StateList {
    names: Vec<String>,
}

/// Width of one `name = value` column.
const COLUMN: u16 = 28;

impl StateList {
    /// A list of the components `names`.
    pub fn new(names: &[String]) -> Self {
        StateList {
            names: names.to_vec(),
        }
    }

    /// A list of `n` components named by their index.
    pub fn numbered(n: usize) -> Self {
        StateList {
            names: (0..n).map(|i| format!("state[{i}]")).collect(),
        }
    }

    pub(super) fn render(&self, state: &[f32], area: Rect, buf: &mut Buffer) {
        if area.is_empty() {
            return;
        }
        let columns = (area.width / COLUMN).max(1);
        let rows = usize::from(area.height);
        for (i, value) in state.iter().enumerate() {
            let (column, row) = (i / rows, i % rows);
            if column >= usize::from(columns) {
                break;
            }
            let name = self.names.get(i).map_or("?", String::as_str);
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
}
