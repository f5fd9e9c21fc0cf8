//! What a person sees of an env: a [`Scene`], a few shapes in world coordinates (polygons,
//! circles, segments; a colour and a layer each) inside a view box, built by the env from its
//! own bodies and constants, so a picture cannot disagree with the physics. Every viewer draws
//! from it ([`Scene::raster`]: Gymnasium's `rgb_array`, videos).

mod raster;

use crate::Image;

/// An sRGB colour with alpha.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct Rgba(pub u8, pub u8, pub u8, pub u8);

impl Rgba {
    /// An opaque colour.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Rgba(r, g, b, 255)
    }
}

/// The world rectangle a scene shows (x to the right, y up).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ViewBox {
    /// Left edge.
    pub x0: f32,
    /// Bottom edge.
    pub y0: f32,
    /// Right edge.
    pub x1: f32,
    /// Top edge.
    pub y1: f32,
}

impl ViewBox {
    /// Width over height.
    pub fn aspect(&self) -> f32 {
        (self.x1 - self.x0) / (self.y1 - self.y0)
    }
}

/// A shape's geometry, in world coordinates.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// A closed polygon.
    Polygon {
        /// Its corners in order.
        points: Vec<[f32; 2]>,
    },
    /// A circle.
    Circle {
        /// Its centre.
        center: [f32; 2],
        /// Its radius.
        radius: f32,
    },
    /// An open line through points (a segment when there are two).
    Line {
        /// Its points in order.
        points: Vec<[f32; 2]>,
    },
    /// A picture filling a rectangle (a camera's view).
    Picture {
        /// The rectangle's lower-left corner.
        origin: [f32; 2],
        /// Its width and height.
        size: [f32; 2],
        /// The picture, row 0 at the top.
        image: Image,
    },
}

/// One shape of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    /// What it is and where.
    pub geometry: Geometry,
    /// Its fill (closed shapes).
    pub fill: Option<Rgba>,
    /// Its outline or line colour, with the width in world units.
    pub stroke: Option<(Rgba, f32)>,
    /// Shapes of a higher layer are drawn over lower ones (in order within a layer).
    pub layer: u8,
}

/// The layer of overlays the teaching loop adds over an env's shapes.
pub const OVERLAY_LAYER: u8 = 200;

/// What a person sees of an env now.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The world rectangle shown.
    pub view: ViewBox,
    /// Behind every shape.
    pub background: Rgba,
    /// The shapes, drawn by layer.
    pub shapes: Vec<Shape>,
}

impl Scene {
    /// An empty scene of `view` on `background`.
    pub fn new(view: ViewBox, background: Rgba) -> Self {
        Scene {
            view,
            background,
            shapes: Vec::new(),
        }
    }

    /// Adds a filled polygon.
    pub fn polygon(&mut self, layer: u8, points: Vec<[f32; 2]>, fill: Rgba) -> &mut Shape {
        self.push(layer, Geometry::Polygon { points }, Some(fill), None)
    }

    /// Adds a filled circle.
    pub fn circle(&mut self, layer: u8, center: [f32; 2], radius: f32, fill: Rgba) -> &mut Shape {
        self.push(layer, Geometry::Circle { center, radius }, Some(fill), None)
    }

    /// Adds a line of `width` world units through `points`.
    pub fn line(&mut self, layer: u8, points: Vec<[f32; 2]>, color: Rgba, width: f32) {
        self.push(layer, Geometry::Line { points }, None, Some((color, width)));
    }

    /// Adds a picture filling the rectangle at `origin` of `size`.
    pub fn picture(&mut self, layer: u8, origin: [f32; 2], size: [f32; 2], image: Image) {
        let geometry = Geometry::Picture {
            origin,
            size,
            image,
        };
        self.push(layer, geometry, None, None);
    }

    fn push(
        &mut self,
        layer: u8,
        geometry: Geometry,
        fill: Option<Rgba>,
        stroke: Option<(Rgba, f32)>,
    ) -> &mut Shape {
        self.shapes.push(Shape {
            geometry,
            fill,
            stroke,
            layer,
        });
        let last = self.shapes.len() - 1;
        &mut self.shapes[last]
    }

    /// The scene drawn anti-aliased into a `width` × `height` RGB image; the view box is
    /// scaled to fit and centred.
    pub fn raster(&self, width: usize, height: usize) -> Image {
        raster::draw(self, width, height)
    }
}

/// A rectangle of `width` × `height` centred at `center`, turned by `angle` (radians,
/// counter-clockwise), as a polygon.
pub fn rectangle(center: [f32; 2], width: f32, height: f32, angle: f32) -> Vec<[f32; 2]> {
    let (s, c) = angle.sin_cos();
    let (w, h) = (width / 2.0, height / 2.0);
    [[-w, -h], [w, -h], [w, h], [-w, h]]
        .iter()
        .map(|[x, y]| [center[0] + c * x - s * y, center[1] + s * x + c * y])
        .collect()
}
