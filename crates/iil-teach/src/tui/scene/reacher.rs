//! Reacher: the arm seen from above — the shoulder at the origin, the first link to the elbow,
//! the second to the fingertip — and the target. The elbow is at `LINK0_LENGTH` along `q0`; the
//! fingertip and the target come from the state (`fingertip_x/y`, `goal_x/y`).

use ratatui::{buffer::Buffer, layout::Rect, style::Color};

use super::{Viewport, disc, indices, line, values};

/// The first link's length (m), `reacher.xml`'s 0.1.
pub const LINK0_LENGTH: f64 = 0.1;
/// Drawn radius of the fingertip and the target (m).
const MARK_RADIUS: f64 = 0.012;

/// The colour of the links.
pub const ARM_COLOR: Color = Color::White;
/// The colour of the fingertip.
pub const FINGERTIP_COLOR: Color = Color::Green;
/// The colour of the target.
pub const TARGET_COLOR: Color = Color::Red;

/// Draws the reacher from `q0`, the fingertip and the goal.
#[derive(Clone, Debug, PartialEq)]
pub struct ReacherScene {
    index: [usize; 5],
}

impl ReacherScene {
    /// The scene for a state with `q0`, `goal_x`, `goal_y`, `fingertip_x`, `fingertip_y`.
    pub fn new(names: &[String]) -> Option<Self> {
        Some(ReacherScene {
            index: indices(
                names,
                ["q0", "goal_x", "goal_y", "fingertip_x", "fingertip_y"],
            )?,
        })
    }

    /// The world region shown in `area`: the arm's reach and the target's range.
    pub fn viewport(area: Rect) -> Viewport {
        Viewport::fit([-0.23, 0.23], [-0.23, 0.23], area)
    }

    /// The elbow's position for shoulder angle `q0`.
    pub fn elbow(q0: f64) -> [f64; 2] {
        let (s, c) = q0.sin_cos();
        [LINK0_LENGTH * c, LINK0_LENGTH * s]
    }

    pub(super) fn render(&self, state: &[f32], area: Rect, buf: &mut Buffer) -> Option<()> {
        let [q0, gx, gy, fx, fy] = values(state, &self.index)?;
        let view = Self::viewport(area);
        let per_dot = view.per_dot(area);
        view.draw(area, buf, |ctx| {
            let (lo, hi) = (view.x[0], view.x[1]);
            line(ctx, [lo, 0.0], [hi, 0.0], Color::DarkGray);
            line(ctx, [0.0, view.y[0]], [0.0, view.y[1]], Color::DarkGray);
            ctx.layer();
            disc(ctx, [gx, gy], MARK_RADIUS, per_dot, TARGET_COLOR);
            ctx.layer();
            let elbow = Self::elbow(q0);
            line(ctx, [0.0, 0.0], elbow, ARM_COLOR);
            line(ctx, elbow, [fx, fy], ARM_COLOR);
            ctx.layer();
            disc(ctx, [fx, fy], MARK_RADIUS, per_dot, FINGERTIP_COLOR);
        });
        Some(())
    }
}
