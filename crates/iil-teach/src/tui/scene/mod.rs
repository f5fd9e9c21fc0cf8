//! Drawing an env's [`Scene`] (`observation.scene`: what the env says a person sees) in the
//! terminal: the view box fitted into an area with the world's proportions, the shapes by
//! layer — polygons and circles filled and lines drawn with braille dots (2 × 4 per cell),
//! pictures with half blocks (`picture`) — and actions as arrows along the scene's action
//! axes. Nothing here knows an env: every env that has a scene is drawn the same way. An
//! observation without a scene is shown as its state values ([`state_list`]).

mod picture;
pub mod state_list;
#[cfg(test)]
mod tests;

use iil_envs::{
    Action,
    scene::{Geometry, Rgba, Scene, Shape},
};
use ratatui::{
    buffer::Buffer,
    layout::Rect,
    style::{Color, Style},
    symbols::Marker,
    widgets::{
        Widget,
        canvas::{Canvas, Circle, Context, Line},
    },
};

/// An action drawn as arrows along a scene's action axes.
#[derive(Copy, Clone, Debug)]
pub struct Arrows<'a> {
    /// The action.
    pub action: &'a Action,
    /// The arrows' colour.
    pub color: Color,
    /// Parallel lines one dot apart: a wider arrow.
    pub width: u8,
}

/// Draws `scene` and `arrows` over it into `area` of `buf`.
pub fn draw(scene: &Scene, arrows: &[Arrows], area: Rect, buf: &mut Buffer) {
    if area.is_empty() {
        return;
    }
    let v = scene.view;
    let view = Viewport::fit(
        [f64::from(v.x0), f64::from(v.x1)],
        [f64::from(v.y0), f64::from(v.y1)],
        area,
    );
    buf.set_style(area, Style::default().bg(color(scene.background)));
    let mut shapes: Vec<&Shape> = scene.shapes.iter().collect();
    shapes.sort_by_key(|s| s.layer);
    let is_picture = |s: &Shape| matches!(s.geometry, Geometry::Picture { .. });
    // Pictures go straight into the buffer; the lines and fills between them, on a canvas.
    for run in shapes.chunk_by(|a, b| is_picture(a) == is_picture(b)) {
        if is_picture(run[0]) {
            for shape in run {
                if let Geometry::Picture {
                    origin,
                    size,
                    image,
                } = &shape.geometry
                {
                    picture::draw(&view, *origin, *size, image, area, buf);
                }
            }
            continue;
        }
        view.overlay(area, buf, |ctx| {
            // One canvas layer per scene layer: a cell shows the upper shape's dots only.
            for layer in run.chunk_by(|a, b| a.layer == b.layer) {
                for shape in layer {
                    draw_shape(ctx, shape, &view, area);
                }
                ctx.layer();
            }
        });
    }
    let per_dot = view.per_dot(area);
    view.overlay(area, buf, |ctx| {
        for a in arrows {
            for (_, [tail, head]) in scene.action_arrows(a.action) {
                arrow(ctx, point(tail), point(head), per_dot, a);
            }
        }
    });
}

/// The terminal colour of a scene colour (its alpha is ignored: cells are opaque).
pub fn color(c: Rgba) -> Color {
    Color::Rgb(c.0, c.1, c.2)
}

fn point(p: [f32; 2]) -> [f64; 2] {
    [f64::from(p[0]), f64::from(p[1])]
}

fn draw_shape(ctx: &mut Context, shape: &Shape, view: &Viewport, area: Rect) {
    let points = |ps: &[[f32; 2]]| ps.iter().copied().map(point).collect::<Vec<_>>();
    match &shape.geometry {
        Geometry::Polygon { points: ps } => {
            let ps = points(ps);
            if let Some(fill) = shape.fill {
                fill_rows(ctx, view, area, color(fill), |y| polygon_spans(&ps, y));
                outline(ctx, &ps, true, color(fill));
            }
            if let Some((stroke, _)) = shape.stroke {
                outline(ctx, &ps, true, color(stroke));
            }
        }
        Geometry::Line { points: ps } => {
            if let Some((stroke, _)) = shape.stroke {
                outline(ctx, &points(ps), false, color(stroke));
            }
        }
        Geometry::Circle { center, radius } => {
            let ([x, y], r) = (point(*center), f64::from(*radius));
            let ring = |ctx: &mut Context, c| {
                ctx.draw(&Circle {
                    x,
                    y,
                    radius: r,
                    color: c,
                })
            };
            if let Some(fill) = shape.fill {
                fill_rows(ctx, view, area, color(fill), |row| {
                    let half = (r * r - (row - y).powi(2)).sqrt();
                    (half > 0.0)
                        .then_some([x - half, x + half])
                        .into_iter()
                        .collect()
                });
                ring(ctx, color(fill));
                // A disc smaller than a dot is still a dot.
                line(ctx, [x, y], [x, y], color(fill));
            }
            if let Some((stroke, _)) = shape.stroke {
                ring(ctx, color(stroke));
            }
        }
        Geometry::Picture { .. } => {}
    }
}

/// Fills a shape one braille dot row at a time: `spans(y)` are the world x intervals the
/// shape covers on the row at height y.
fn fill_rows(
    ctx: &mut Context,
    view: &Viewport,
    area: Rect,
    c: Color,
    spans: impl Fn(f64) -> Vec<[f64; 2]>,
) {
    let rows = usize::from(area.height) * 4;
    let step = (view.y[1] - view.y[0]) / (rows.max(2) - 1) as f64;
    for row in 0..rows {
        let y = view.y[1] - row as f64 * step;
        for [a, b] in spans(y) {
            line(ctx, [a, y], [b, y], c);
        }
    }
}

/// Where the horizontal line at height `y` is inside the polygon `points` (even-odd rule).
fn polygon_spans(points: &[[f64; 2]], y: f64) -> Vec<[f64; 2]> {
    let mut xs: Vec<f64> = points
        .iter()
        .zip(points.iter().cycle().skip(1))
        .filter(|(a, b)| (a[1] <= y) != (b[1] <= y))
        .map(|(a, b)| a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]))
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.chunks_exact(2).map(|p| [p[0], p[1]]).collect()
}

/// The line through `points`, back to the first one when `closed`.
fn outline(ctx: &mut Context, points: &[[f64; 2]], closed: bool, c: Color) {
    for pair in points.windows(2) {
        line(ctx, pair[0], pair[1], c);
    }
    if let (true, [first, .., last]) = (closed, points) {
        line(ctx, *last, *first, c);
    }
}

fn line(ctx: &mut Context, a: [f64; 2], b: [f64; 2], c: Color) {
    ctx.draw(&Line::new(a[0], a[1], b[0], b[1], c));
}

/// An arrow from `tail` to `head`: its shaft (`width` lines one dot apart) and two barbs.
fn arrow(ctx: &mut Context, tail: [f64; 2], head: [f64; 2], per_dot: f64, a: &Arrows) {
    let (dx, dy) = (head[0] - tail[0], head[1] - tail[1]);
    let length = dx.hypot(dy);
    if length < per_dot || !length.is_finite() {
        return;
    }
    let (ux, uy) = (dx / length, dy / length);
    for k in 0..a.width {
        let off = (f64::from(k) - f64::from(a.width - 1) / 2.0) * per_dot;
        let shift = |p: [f64; 2]| [p[0] - uy * off, p[1] + ux * off];
        line(ctx, shift(tail), shift(head), a.color);
    }
    let barb = (4.0 * per_dot).min(length / 2.0);
    for side in [-1.0, 1.0] {
        let back = [
            head[0] - barb * (ux + side * uy * 0.6),
            head[1] - barb * (uy - side * ux * 0.6),
        ];
        line(ctx, head, back, a.color);
    }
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
    /// The smallest viewport showing `x` × `y` centred in `area` with square dots (a terminal
    /// cell is about twice as tall as wide, and has 2 × 4 dots).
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

    /// Paints `paint` with this viewport over what `area` of `buf` shows: the cells it draws
    /// dots in take its dots and colour, and keep their background.
    fn overlay(&self, area: Rect, buf: &mut Buffer, paint: impl Fn(&mut Context)) {
        let mut canvas = Buffer::empty(area);
        Canvas::default()
            .marker(Marker::Braille)
            .x_bounds(self.x)
            .y_bounds(self.y)
            .paint(paint)
            .render(area, &mut canvas);
        for y in area.top()..area.bottom() {
            for x in area.left()..area.right() {
                let dots = &canvas[(x, y)];
                if dots.symbol() != " " {
                    let fg = dots.fg;
                    buf[(x, y)].set_symbol(dots.symbol()).set_fg(fg);
                }
            }
        }
    }
}
