//! Cart-pole: the track with the ±2.4 m limits, the cart, the pole, and an arrow for the push
//! the agent proposes. Sizes are those of Gymnasium's renderer (a 50 × 30 px cart at 125 px/m,
//! the pole drawn at its full length, twice the half length 0.5 m of the physics).

use iil_envs::Action;
use ratatui::{buffer::Buffer, layout::Rect, style::Color};

use super::{Viewport, filled_rect, indices, line, values};

/// Half width and half height of the cart (m).
pub const CART_HALF: [f64; 2] = [0.2, 0.12];
/// Height of the pole's pivot above the cart's centre (Gymnasium's axle offset, m).
pub const AXLE: f64 = 0.06;
/// The pole's full length (m).
pub const POLE_LENGTH: f64 = 1.0;
/// The cart position at which an episode ends (m).
pub const X_LIMIT: f64 = 2.4;

/// The colour of the pole.
pub const POLE_COLOR: Color = Color::Yellow;
/// The colour of the cart.
pub const CART_COLOR: Color = Color::White;
/// The colour of the proposed push.
pub const PUSH_COLOR: Color = Color::Cyan;

/// Draws cart-pole from `x` and `theta` (radians from upright, positive leaning towards +x).
#[derive(Clone, Debug, PartialEq)]
pub struct CartPoleScene {
    index: [usize; 2],
}

impl CartPoleScene {
    /// The scene for a state with components `x` and `theta`.
    pub fn new(names: &[String]) -> Option<Self> {
        Some(CartPoleScene {
            index: indices(names, ["x", "theta"])?,
        })
    }

    /// The world region shown in `area`.
    pub fn viewport(area: Rect) -> Viewport {
        Viewport::fit([-2.7, 2.7], [-0.35, 1.15], area)
    }

    /// The pole's pivot and tip for cart position `x` and pole angle `theta`.
    pub fn pole(x: f64, theta: f64) -> [[f64; 2]; 2] {
        let pivot = [x, AXLE];
        let (s, c) = theta.sin_cos();
        [pivot, [x + POLE_LENGTH * s, AXLE + POLE_LENGTH * c]]
    }

    pub(super) fn render(
        &self,
        state: &[f32],
        proposed: &Action,
        area: Rect,
        buf: &mut Buffer,
    ) -> Option<()> {
        let [x, theta] = values(state, &self.index)?;
        let view = Self::viewport(area);
        let per_dot = view.per_dot(area);
        let push = match proposed {
            Action::Discrete(0) => Some(-1.0),
            Action::Discrete(1) => Some(1.0),
            _ => None,
        };
        view.draw(area, buf, |ctx| {
            let ground = -CART_HALF[1];
            line(
                ctx,
                [view.x[0], ground],
                [view.x[1], ground],
                Color::DarkGray,
            );
            for limit in [-X_LIMIT, X_LIMIT] {
                line(ctx, [limit, ground - 0.2], [limit, ground], Color::Red);
            }
            ctx.layer();
            filled_rect(
                ctx,
                [x - CART_HALF[0], -CART_HALF[1]],
                [x + CART_HALF[0], CART_HALF[1]],
                per_dot,
                CART_COLOR,
            );
            if let Some(side) = push {
                let start = x + side * (CART_HALF[0] + 0.05);
                let end = start + side * 0.35;
                line(ctx, [start, 0.0], [end, 0.0], PUSH_COLOR);
                line(ctx, [end, 0.0], [end - side * 0.1, 0.07], PUSH_COLOR);
                line(ctx, [end, 0.0], [end - side * 0.1, -0.07], PUSH_COLOR);
            }
            ctx.layer();
            let [pivot, tip] = Self::pole(x, theta);
            line(ctx, pivot, tip, POLE_COLOR);
            line(
                ctx,
                [pivot[0] + per_dot, pivot[1]],
                [tip[0] + per_dot, tip[1]],
                POLE_COLOR,
            );
        });
        Some(())
    }
}
