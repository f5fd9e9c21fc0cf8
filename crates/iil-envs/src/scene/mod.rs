//! What a person sees of an env: a [`Scene`], a few shapes in world coordinates (polygons,
//! circles, segments; a colour and a layer each) inside a view box, built by the env from its
//! own bodies and constants, so a picture cannot disagree with the physics. Every viewer draws
//! from it ([`Scene::raster`]: Gymnasium's `rgb_array`, videos).
//!
//! A scene also says where the env's actions act ([`Scene::actions`], one [`ActionAxis`] per
//! action component), so a viewer can draw an action as arrows ([`Scene::action_arrows`],
//! [`Scene::arrow`]) on the layer of overlays ([`OVERLAY_LAYER`]) without knowing the env.
//!
//! ```
//! use iil_envs::{Action, Options, make, scene::{OVERLAY_LAYER, Rgba}};
//! let mut env = make("CartPole-v0", &Options::new()).unwrap();
//! env.reset(Some(0), None).unwrap();
//! let mut scene = env.scene().unwrap();
//! // CartPole's action 1 pushes the cart to the right: its arrow points along +x.
//! let arrows = scene.action_arrows(&Action::Discrete(1));
//! let [tail, head] = arrows[0].1;
//! assert!(head[0] > tail[0] && head[1] == tail[1]);
//! scene.arrow(OVERLAY_LAYER, tail, head, Rgba::rgb(0, 160, 0), 0.03);
//! let frame = scene.raster(600, 400);
//! assert_eq!((frame.width, frame.height), (600, 400));
//! ```

mod raster;
mod wire;

use serde::{Deserialize, Serialize};

use crate::{Action, Image};

/// An sRGB colour with alpha (in JSON `[r, g, b, a]`).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rgba(pub u8, pub u8, pub u8, pub u8);

impl Rgba {
    /// An opaque colour.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Rgba(r, g, b, 255)
    }
}

/// The world rectangle a scene shows (x to the right, y up).
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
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

/// A shape's geometry, in world coordinates (in JSON tagged by `"kind"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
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
        /// The picture, row 0 at the top (in JSON `{height, width, rgb}`, the bytes in
        /// base64).
        #[serde(with = "wire::picture")]
        image: Image,
    },
}

/// One shape of a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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

/// Where one action component acts in a scene and which way, in world coordinates: the arrow
/// of the value v runs from `origin` to `origin + v · direction`. A box action space has one
/// axis per component (a positive value pushes along `direction`); a discrete one has one per
/// action, drawn at v = 1 for the action taken (a zero `direction` for an action that pushes
/// nothing, as the lander's "do nothing").
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActionAxis {
    /// Where the component acts (the body it moves).
    pub origin: [f32; 2],
    /// The arrow of the value 1 (a box's full scale), sized for a person to see.
    pub direction: [f32; 2],
}

impl ActionAxis {
    /// The arrow of the value `v`: its tail and its head.
    pub fn arrow(&self, v: f32) -> [[f32; 2]; 2] {
        let [x, y] = self.origin;
        let [dx, dy] = self.direction;
        [[x, y], [x + v * dx, y + v * dy]]
    }
}

/// What a person sees of an env now. Its JSON form (serde) is what a viewer outside the
/// process draws (the daemon's `observation.scene`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// The world rectangle shown.
    pub view: ViewBox,
    /// Behind every shape.
    pub background: Rgba,
    /// The shapes, drawn by layer.
    pub shapes: Vec<Shape>,
    /// Where the actions act, one axis per action component (a box) or per action (a
    /// discrete space); empty for an env that does not say. Not drawn by [`Scene::raster`]:
    /// overlays draw actions from them ([`Scene::action_arrows`]).
    pub actions: Vec<ActionAxis>,
}

impl Scene {
    /// An empty scene of `view` on `background`.
    pub fn new(view: ViewBox, background: Rgba) -> Self {
        Scene {
            view,
            background,
            shapes: Vec::new(),
            actions: Vec::new(),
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

    /// Adds an arrow from `tail` to `head`: a line of `width` world units ending in a
    /// triangular head three widths long (shorter on an arrow shorter than that). An arrow of
    /// no length adds nothing.
    pub fn arrow(&mut self, layer: u8, tail: [f32; 2], head: [f32; 2], color: Rgba, width: f32) {
        let (dx, dy) = (head[0] - tail[0], head[1] - tail[1]);
        let length = dx.hypot(dy);
        if length <= 0.0 || !length.is_finite() {
            return;
        }
        let (ux, uy) = (dx / length, dy / length);
        let head_length = (3.0 * width).min(length);
        let base = [head[0] - ux * head_length, head[1] - uy * head_length];
        let half = 0.5 * head_length.max(width);
        if length > head_length {
            self.line(layer, vec![tail, base], color, width);
        }
        let corners = vec![
            head,
            [base[0] - uy * half, base[1] + ux * half],
            [base[0] + uy * half, base[1] - ux * half],
        ];
        self.polygon(layer, corners, color);
    }

    /// The arrows of `action` along the scene's [`Scene::actions`], as (component, [tail,
    /// head]): a discrete action's one arrow, a box action's one per component of non-zero
    /// value (its length the value times the axis). None for an action the axes do not cover
    /// or that pushes nothing.
    pub fn action_arrows(&self, action: &Action) -> Vec<(usize, [[f32; 2]; 2])> {
        let pushes = |axis: &ActionAxis| axis.direction != [0.0, 0.0];
        match action {
            Action::Discrete(k) => self
                .actions
                .get(*k)
                .filter(|axis| pushes(axis))
                .map(|axis| vec![(*k, axis.arrow(1.0))])
                .unwrap_or_default(),
            Action::Continuous(values) => values
                .iter()
                .zip(&self.actions)
                .enumerate()
                .filter(|(_, (v, axis))| **v != 0.0 && pushes(axis))
                .map(|(i, (v, axis))| (i, axis.arrow(*v)))
                .collect(),
        }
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
