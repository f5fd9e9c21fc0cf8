//! A scene drawn into pixels with tiny-skia (anti-aliased paths, premultiplied RGBA), then
//! flattened to RGB.

use tiny_skia::{
    FillRule, FilterQuality, IntSize, LineCap, LineJoin, Paint, PathBuilder, Pixmap, PixmapPaint,
    Stroke, Transform,
};

use super::{Geometry, Rgba, Scene, Shape};
use crate::Image;

/// `scene` in a `width` × `height` RGB image (a 1 × 1 minimum).
pub(super) fn draw(scene: &Scene, width: usize, height: usize) -> Image {
    let (w, h) = (width.max(1), height.max(1));
    let Some(mut pixmap) = Pixmap::new(w as u32, h as u32) else {
        return blank(w, h, scene.background);
    };
    let Rgba(r, g, b, a) = scene.background;
    pixmap.fill(tiny_skia::Color::from_rgba8(r, g, b, a));
    let world = to_pixels(scene, w as f32, h as f32);
    let mut order: Vec<&Shape> = scene.shapes.iter().collect();
    order.sort_by_key(|s| s.layer);
    for shape in order {
        paint_shape(&mut pixmap, shape, world);
    }
    flatten(&pixmap, w, h)
}

/// The transform from world coordinates to pixels: the view box scaled to fit, centred, y down.
fn to_pixels(scene: &Scene, w: f32, h: f32) -> Transform {
    let v = scene.view;
    let scale = (w / (v.x1 - v.x0)).min(h / (v.y1 - v.y0));
    let dx = (w - scale * (v.x1 - v.x0)) / 2.0;
    let dy = (h - scale * (v.y1 - v.y0)) / 2.0;
    Transform::from_row(
        scale,
        0.0,
        0.0,
        -scale,
        dx - scale * v.x0,
        dy + scale * v.y1,
    )
}

fn paint_of(color: Rgba) -> Paint<'static> {
    let mut paint = Paint::default();
    paint.set_color_rgba8(color.0, color.1, color.2, color.3);
    paint.anti_alias = true;
    paint
}

fn paint_shape(pixmap: &mut Pixmap, shape: &Shape, world: Transform) {
    let path = match &shape.geometry {
        Geometry::Polygon { points } => polyline(points, true),
        Geometry::Line { points } => polyline(points, false),
        Geometry::Circle { center, radius } => {
            PathBuilder::from_circle(center[0], center[1], *radius)
        }
        Geometry::Picture {
            origin,
            size,
            image,
        } => {
            paint_picture(pixmap, *origin, *size, image, world);
            return;
        }
    };
    let Some(path) = path else {
        return;
    };
    if let Some(fill) = shape.fill {
        pixmap.fill_path(&path, &paint_of(fill), FillRule::Winding, world, None);
    }
    if let Some((color, width)) = shape.stroke {
        let stroke = Stroke {
            width,
            line_cap: LineCap::Round,
            line_join: LineJoin::Round,
            ..Stroke::default()
        };
        pixmap.stroke_path(&path, &paint_of(color), &stroke, world, None);
    }
}

fn polyline(points: &[[f32; 2]], closed: bool) -> Option<tiny_skia::Path> {
    let (first, rest) = points.split_first()?;
    let mut pb = PathBuilder::new();
    pb.move_to(first[0], first[1]);
    for p in rest {
        pb.line_to(p[0], p[1]);
    }
    if closed {
        pb.close();
    }
    pb.finish()
}

/// An RGB picture stretched over its world rectangle (bilinear).
fn paint_picture(
    pixmap: &mut Pixmap,
    origin: [f32; 2],
    size: [f32; 2],
    image: &Image,
    world: Transform,
) {
    let Some(source) = pixmap_of(image) else {
        return;
    };
    let (iw, ih) = (image.width as f32, image.height as f32);
    // Picture pixels → world: x right over `size[0]`, rows down from the top edge.
    let place = Transform::from_row(
        size[0] / iw,
        0.0,
        0.0,
        -size[1] / ih,
        origin[0],
        origin[1] + size[1],
    );
    let paint = PixmapPaint {
        quality: FilterQuality::Bilinear,
        ..PixmapPaint::default()
    };
    pixmap.draw_pixmap(0, 0, source.as_ref(), &paint, world.pre_concat(place), None);
}

fn pixmap_of(image: &Image) -> Option<Pixmap> {
    let size = IntSize::from_wh(image.width as u32, image.height as u32)?;
    let rgba = image
        .rgb
        .chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], 255])
        .collect();
    Pixmap::from_vec(rgba, size)
}

/// Premultiplied RGBA → RGB over black (every scene has an opaque background).
fn flatten(pixmap: &Pixmap, w: usize, h: usize) -> Image {
    let rgb = pixmap
        .data()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    Image {
        height: h,
        width: w,
        rgb,
    }
}

fn blank(w: usize, h: usize, color: Rgba) -> Image {
    Image {
        height: h,
        width: w,
        rgb: [color.0, color.1, color.2].repeat(w * h),
    }
}
