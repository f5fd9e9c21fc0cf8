//! Drawing an env in the terminal from what the daemon streams: the `state` vector of each
//! `observation` (component names from `ready.state_names`) and the agent's `proposed` action.
//!
//! One scene per env family, chosen by the env id and checked against the state names; an env
//! without a scene, or whose state lacks a name a scene needs, is shown as its list of state
//! values. Scenes draw with braille dots (2 × 4 per cell) on a [`Viewport`] that keeps the
//! world's proportions (a terminal cell is about twice as tall as wide).

mod cartpole;
mod kuka;
mod lander;
mod reacher;
mod state_list;
#[cfg(test)]
mod tests;

use iil_envs::Action;
use ratatui::{
    buffer::Buffer,
    layout::Rect,
    style::Color,
    symbols::Marker,
    widgets::{
        Widget,
        canvas::{Canvas, Circle, Context, Line, Points},
    },
};

use crate::protocol::Ready;
use cartpole::CartPoleScene;
use kuka::KukaScene;
use lander::LanderScene;
use reacher::ReacherScene;
use state_list::StateList;

/// How the client draws one env.
#[derive(Clone, Debug, PartialEq)]
pub enum Scene {
    /// Cart, pole and track.
    CartPole(CartPoleScene),
    /// The two links, the fingertip and the target.
    Reacher(ReacherScene),
    /// The pad, the lander's hull, legs and engine flames.
    Lander(LanderScene),
    /// The end effector and the targets, seen from above and from the side.
    Kuka(KukaScene),
    /// Every state component by name (envs without a drawing).
    State(StateList),
}

impl Scene {
    /// The scene for the env of `ready`.
    pub fn for_env(ready: &Ready) -> Scene {
        let names = &ready.state_names;
        let id = ready.env.as_str();
        let drawn = if id.starts_with("CartPole") {
            CartPoleScene::new(names).map(Scene::CartPole)
        } else if id.starts_with("Reacher") {
            ReacherScene::new(names).map(Scene::Reacher)
        } else if id.starts_with("LunarLander") {
            LanderScene::new(names).map(Scene::Lander)
        } else if id.starts_with("KukaReach") {
            KukaScene::new(names).map(Scene::Kuka)
        } else {
            None
        };
        drawn.unwrap_or_else(|| Scene::State(StateList::new(names)))
    }

    /// Draws `state` (and the agent's `proposed` action) into `area` of `buf`. A state too short
    /// for the scene is shown as the list of its values.
    pub fn render(&self, state: &[f32], proposed: &Action, area: Rect, buf: &mut Buffer) {
        let drawn = match self {
            Scene::CartPole(s) => s.render(state, proposed, area, buf),
            Scene::Reacher(s) => s.render(state, area, buf),
            Scene::Lander(s) => s.render(state, proposed, area, buf),
            Scene::Kuka(s) => s.render(state, area, buf),
            Scene::State(s) => {
                s.render(state, area, buf);
                Some(())
            }
        };
        if drawn.is_none() {
            StateList::numbered(state.len()).render(state, area, buf);
        }
    }
}

/// The indices of `wanted` in `names`, or `None` if one is missing.
fn indices<const N: usize>(names: &[String], wanted: [&str; N]) -> Option<[usize; N]> {
    let mut out = [0; N];
    for (slot, name) in out.iter_mut().zip(wanted) {
        *slot = names.iter().position(|n| n == name)?;
    }
    Some(out)
}

/// The state components at `indices`, or `None` if the state is too short.
fn values<const N: usize>(state: &[f32], indices: &[usize; N]) -> Option<[f64; N]> {
    let mut out = [0.0; N];
    for (slot, &i) in out.iter_mut().zip(indices) {
        *slot = f64::from(*state.get(i)?);
    }
    Some(out)
}

/// The world rectangle a canvas shows: bounds that contain the wanted region and keep its
/// proportions on the braille grid.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Viewport {
    /// Left and right bound.
    pub x: [f64; 2],
    /// Bottom and top bound.
    pub y: [f64; 2],
}

impl Viewport {
    /// The smallest viewport showing `x` × `y` centred in `area` with square dots.
    pub fn fit(x: [f64; 2], y: [f64; 2], area: Rect) -> Viewport {
        let dots_x = f64::from(area.width.max(1)) * 2.0;
        let dots_y = f64::from(area.height.max(1)) * 4.0;
        let per_dot = ((x[1] - x[0]) / dots_x).max((y[1] - y[0]) / dots_y);
        let (cx, cy) = ((x[0] + x[1]) / 2.0, (y[0] + y[1]) / 2.0);
        let (hw, hh) = (per_dot * dots_x / 2.0, per_dot * dots_y / 2.0);
        Viewport {
            x: [cx - hw, cx + hw],
            y: [cy - hh, cy + hh],
        }
    }

    /// World units per braille dot (the same along both axes).
    pub fn per_dot(&self, area: Rect) -> f64 {
        (self.x[1] - self.x[0]) / (f64::from(area.width.max(1)) * 2.0)
    }

    /// Paints `paint` into `area` with this viewport.
    fn draw(&self, area: Rect, buf: &mut Buffer, paint: impl Fn(&mut Context)) {
        Canvas::default()
            .marker(Marker::Braille)
            .x_bounds(self.x)
            .y_bounds(self.y)
            .paint(paint)
            .render(area, buf);
    }
}

/// A line from `a` to `b`.
fn line(ctx: &mut Context, a: [f64; 2], b: [f64; 2], color: Color) {
    ctx.draw(&Line::new(a[0], a[1], b[0], b[1], color));
}

/// A closed polygon through `points`.
fn polygon(ctx: &mut Context, points: &[[f64; 2]], color: Color) {
    for (i, &a) in points.iter().enumerate() {
        line(ctx, a, points[(i + 1) % points.len()], color);
    }
}

/// A filled axis-aligned rectangle, one horizontal line per dot row.
fn filled_rect(ctx: &mut Context, low: [f64; 2], high: [f64; 2], per_dot: f64, color: Color) {
    let rows = ((high[1] - low[1]) / per_dot).ceil().max(1.0) as usize;
    for r in 0..=rows {
        let y = (low[1] + r as f64 * per_dot).min(high[1]);
        line(ctx, [low[0], y], [high[0], y], color);
    }
}

/// A small disc of radius `r` (at least two dots), drawn as concentric circles.
fn disc(ctx: &mut Context, centre: [f64; 2], r: f64, per_dot: f64, color: Color) {
    let r = r.max(2.0 * per_dot);
    let mut radius = r;
    while radius > 0.0 {
        ctx.draw(&Circle {
            x: centre[0],
            y: centre[1],
            radius,
            color,
        });
        radius -= per_dot;
    }
    ctx.draw(&Points {
        coords: &[(centre[0], centre[1])],
        color,
    });
}

/// `p` rotated counter-clockwise by `angle` and moved to `origin`.
fn placed(origin: [f64; 2], angle: f64, p: [f64; 2]) -> [f64; 2] {
    let (s, c) = angle.sin_cos();
    [
        origin[0] + c * p[0] - s * p[1],
        origin[1] + s * p[0] + c * p[1],
    ]
}
