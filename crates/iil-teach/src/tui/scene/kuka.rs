//! KUKA reach: the end effector (tip) and the targets in two views side by side — from above
//! (x to the right, y up: `left`/`right` move the tip along x, `forward`/`back` along y) and
//! from the side (x to the right, z up: `up`/`down` move it along z). The workspace box is
//! outlined, the four places a target can be at are circles, the current target is filled, and
//! a line joins the robot's base to the tip.

use iil_envs::kuka::{TARGET_POSITIONS, TARGET_RADIUS, WORKSPACE};
use ratatui::{
    buffer::Buffer,
    layout::{Constraint, Layout, Rect},
    style::Color,
    widgets::canvas::{Circle, Context},
};

use super::{Viewport, disc, indices, line, polygon, values};

/// The colour of the tip.
pub const TIP_COLOR: Color = Color::Green;
/// The colour of the current target.
pub const TARGET_COLOR: Color = Color::Red;

/// One of the two views: which world axes are the screen's x and y.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Projection {
    /// From above: x, y.
    Top,
    /// From the side: x, z.
    Side,
}

impl Projection {
    fn axes(self) -> [usize; 2] {
        match self {
            Projection::Top => [0, 1],
            Projection::Side => [0, 2],
        }
    }

    /// The view's caption.
    pub fn label(self) -> &'static str {
        match self {
            Projection::Top => "from above: x →, y ↑ (forward)",
            Projection::Side => "from the side: x →, z ↑ (up)",
        }
    }

    fn project(self, p: [f64; 3]) -> [f64; 2] {
        let [a, b] = self.axes();
        [p[a], p[b]]
    }
}

/// Draws the KUKA reach task from the tip and target positions.
#[derive(Clone, Debug, PartialEq)]
pub struct KukaScene {
    index: [usize; 6],
}

impl KukaScene {
    /// The scene for a state with `tip_x/y/z` and `target_x/y/z`.
    pub fn new(names: &[String]) -> Option<Self> {
        Some(KukaScene {
            index: indices(
                names,
                [
                    "tip_x", "tip_y", "tip_z", "target_x", "target_y", "target_z",
                ],
            )?,
        })
    }

    /// The two views' areas and viewports: the top view on the left, the side view on the right.
    pub fn panels(area: Rect) -> [(Projection, Rect, Viewport); 2] {
        let [left, right] =
            Layout::horizontal([Constraint::Fill(1), Constraint::Fill(1)]).areas(area);
        [(Projection::Top, left), (Projection::Side, right)].map(|(projection, rect)| {
            let [a, b] = projection.axes();
            // The base of the robot at the origin and the workspace, with a margin.
            let x = [WORKSPACE[a][0].min(0.0) - 0.05, WORKSPACE[a][1] + 0.05];
            let y = [WORKSPACE[b][0].min(0.0) - 0.05, WORKSPACE[b][1] + 0.05];
            (projection, rect, Viewport::fit(x, y, rect))
        })
    }

    pub(super) fn render(&self, state: &[f32], area: Rect, buf: &mut Buffer) -> Option<()> {
        let [tx, ty, tz, gx, gy, gz] = values(state, &self.index)?;
        for (projection, rect, view) in Self::panels(area) {
            let per_dot = view.per_dot(rect);
            view.draw(rect, buf, |ctx| {
                draw_view(ctx, projection, [tx, ty, tz], [gx, gy, gz], per_dot);
                ctx.print(view.x[0], view.y[1], projection.label());
            });
        }
        Some(())
    }
}

fn draw_view(
    ctx: &mut Context,
    projection: Projection,
    tip: [f64; 3],
    goal: [f64; 3],
    per_dot: f64,
) {
    let [a, b] = projection.axes();
    let (lo, hi) = (
        [WORKSPACE[a][0], WORKSPACE[b][0]],
        [WORKSPACE[a][1], WORKSPACE[b][1]],
    );
    polygon(
        ctx,
        &[lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]],
        Color::DarkGray,
    );
    for place in TARGET_POSITIONS {
        let [x, y] = projection.project(place.map(f64::from));
        ctx.draw(&Circle {
            x,
            y,
            radius: f64::from(TARGET_RADIUS).max(2.0 * per_dot),
            color: Color::Gray,
        });
    }
    ctx.layer();
    disc(
        ctx,
        projection.project(goal),
        f64::from(TARGET_RADIUS),
        per_dot,
        TARGET_COLOR,
    );
    ctx.layer();
    let tip = projection.project(tip);
    line(ctx, [0.0, 0.0], tip, Color::White);
    let arm = 2.5 * per_dot;
    line(
        ctx,
        [tip[0] - arm, tip[1]],
        [tip[0] + arm, tip[1]],
        TIP_COLOR,
    );
    line(
        ctx,
        [tip[0], tip[1] - arm],
        [tip[0], tip[1] + arm],
        TIP_COLOR,
    );
}
