//! The camera image: one ray per pixel cast against the rapier colliders, flat colours per
//! body, Lambert shading with one directional light. Deterministic: no sampling, no threads.
//!
//! Each collider is cast only against the pixels inside the projection of its bounding box,
//! with the nearest depth so far as the ray's length, so a frame costs about one ray cast per
//! pixel per overlapping collider. The colliders of fixed bodies (table, floor, target) are
//! drawn once into a background layer, kept while they stay where they are; each frame starts
//! from it and casts only the moving colliders (the arm).

use rapier3d::math::{Pose, Vector};
use rapier3d::parry::query::Ray;
use rapier3d::parry::shape::{Cylinder, Shape};

use super::camera::Camera;
use super::scene::{Drawable, Scene};
use crate::Image;

/// Direction towards the light (unnormalised): above, in front and to the side of the arm.
const LIGHT: [f32; 3] = [0.5, 0.3, 1.0];
/// Fraction of a surface's colour lit by ambient light.
const AMBIENT: f32 = 0.35;
/// Colour of a pixel whose ray hits nothing.
const SKY: [u8; 3] = [200, 215, 235];

/// The fixed colliders drawn alone: what they were, and their depth and colour per pixel.
#[derive(Clone, Debug)]
struct Background {
    key: Vec<(Pose, [f32; 3], usize)>,
    depth: Vec<f32>,
    rgb: Vec<u8>,
}

/// Renders frames of one camera; keeps its rays and background between frames.
#[derive(Clone, Debug)]
pub struct Renderer {
    camera: Camera,
    rays: Vec<Vector>,
    light: Vector,
    background: Option<Background>,
}

impl Renderer {
    /// A renderer for `camera`'s images.
    pub fn new(camera: Camera) -> Self {
        let rays = camera.ray_directions();
        Renderer {
            rays,
            camera,
            light: Vector::from(LIGHT).normalize(),
            background: None,
        }
    }

    /// The camera it renders from.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The image of `scene` from the camera.
    pub fn render(&mut self, scene: &Scene) -> Image {
        let fixed: Vec<Drawable> = scene.drawables(false).collect();
        let key: Vec<_> = fixed
            .iter()
            .map(|d| {
                (
                    d.pose,
                    d.colour,
                    d.shape as *const dyn Shape as *const () as usize,
                )
            })
            .collect();
        if self.background.as_ref().is_none_or(|b| b.key != key) {
            let (depth, rgb) = self.draw(fixed.into_iter(), None);
            self.background = Some(Background { key, depth, rgb });
        }
        let background = self.background.as_ref().expect("just drawn");
        let (_, rgb) = self.draw(scene.drawables(true), Some(background));
        Image {
            height: self.camera.height,
            width: self.camera.width,
            rgb,
        }
    }

    /// The image of `scene` drawn in one pass, without the background layer: the same image
    /// as [`Renderer::render`], at the cost of casting the fixed colliders too.
    pub fn render_all(&self, scene: &Scene) -> Image {
        let all = scene.drawables(false).chain(scene.drawables(true));
        let (_, rgb) = self.draw(all, None);
        Image {
            height: self.camera.height,
            width: self.camera.width,
            rgb,
        }
    }

    /// Draws `drawables` over `background` (or the sky): the depth and colour per pixel.
    fn draw<'a>(
        &self,
        drawables: impl Iterator<Item = Drawable<'a>>,
        background: Option<&Background>,
    ) -> (Vec<f32>, Vec<u8>) {
        let (width, height) = (self.camera.width, self.camera.height);
        let (mut depth, mut rgb) = match background {
            Some(b) => (b.depth.clone(), b.rgb.clone()),
            None => (
                vec![f32::INFINITY; width * height],
                SKY.iter()
                    .copied()
                    .cycle()
                    .take(3 * width * height)
                    .collect(),
            ),
        };
        for Drawable {
            pose,
            shape,
            colour,
        } in drawables
        {
            let Some([c0, c1, r0, r1]) = self.screen_rect(&pose, shape) else {
                continue;
            };
            for row in r0..=r1 {
                for col in c0..=c1 {
                    let i = row * width + col;
                    let ray = Ray::new(self.camera.eye, self.rays[i]);
                    let Some((toi, normal)) = cast(shape, &pose, &ray, depth[i]) else {
                        continue;
                    };
                    if toi >= depth[i] {
                        continue;
                    }
                    depth[i] = toi;
                    let normal = if normal.dot(ray.dir) > 0.0 {
                        -normal
                    } else {
                        normal
                    };
                    let light = AMBIENT + (1.0 - AMBIENT) * normal.dot(self.light).max(0.0);
                    for (k, c) in colour.iter().enumerate() {
                        rgb[3 * i + k] = (c * light * 255.0).round().clamp(0.0, 255.0) as u8;
                    }
                }
            }
        }
        (depth, rgb)
    }

    /// The pixel rectangle [col0, col1, row0, row1] covering the projection of the shape's
    /// bounding box; the whole image if part of the box is behind the camera; `None` if the
    /// box projects outside the image.
    fn screen_rect(&self, pose: &Pose, shape: &dyn Shape) -> Option<[usize; 4]> {
        let (width, height) = (self.camera.width, self.camera.height);
        let aabb = shape.compute_aabb(pose);
        let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
        for corner in 0..8 {
            let pick = |bit: usize, a: f32, b: f32| if corner & bit == 0 { a } else { b };
            let p = Vector::new(
                pick(1, aabb.mins.x, aabb.maxs.x),
                pick(2, aabb.mins.y, aabb.maxs.y),
                pick(4, aabb.mins.z, aabb.maxs.z),
            );
            let Some(pixel) = self.camera.project(p) else {
                return Some([0, width - 1, 0, height - 1]);
            };
            for k in 0..2 {
                lo[k] = lo[k].min(pixel[k]);
                hi[k] = hi[k].max(pixel[k]);
            }
        }
        let span = |lo: f32, hi: f32, n: usize| {
            let (a, b) = (
                (lo - 1.0).floor().max(0.0),
                (hi + 1.0).ceil().min(n as f32 - 1.0),
            );
            (a <= b).then_some((a as usize, b as usize))
        };
        let (c0, c1) = span(lo[0], hi[0], width)?;
        let (r0, r1) = span(lo[1], hi[1], height)?;
        Some([c0, c1, r0, r1])
    }
}

/// The first hit of `ray` on `shape` at `pose` within `max_toi`: distance and world normal.
/// Cylinders use the closed-form intersection (parry's is a general iterative one).
fn cast(shape: &dyn Shape, pose: &Pose, ray: &Ray, max_toi: f32) -> Option<(f32, Vector)> {
    if let Some(cylinder) = shape.as_cylinder() {
        let local = ray.inverse_transform_by(pose);
        let (toi, normal) = cast_cylinder(cylinder, &local, max_toi)?;
        return Some((toi, pose.rotation * normal));
    }
    let hit = shape.cast_ray_and_get_normal(pose, ray, max_toi, true)?;
    Some((hit.time_of_impact, hit.normal))
}

/// Ray (from outside) against a y-axis cylinder in its local frame: the nearest entry through
/// the side or a cap within `max_toi`, with the outward normal.
fn cast_cylinder(cylinder: &Cylinder, ray: &Ray, max_toi: f32) -> Option<(f32, Vector)> {
    let (o, d) = (ray.origin, ray.dir);
    let (h, r) = (cylinder.half_height, cylinder.radius);
    let mut best: Option<(f32, Vector)> = None;
    let mut consider = |t: f32, normal: Vector| {
        if t >= 0.0 && t <= max_toi && best.is_none_or(|(b, _)| t < b) {
            best = Some((t, normal));
        }
    };
    let a = d.x * d.x + d.z * d.z;
    if a > 1e-12 {
        let b = o.x * d.x + o.z * d.z;
        let c = o.x * o.x + o.z * o.z - r * r;
        let disc = b * b - a * c;
        if disc >= 0.0 {
            let t = (-b - disc.sqrt()) / a;
            let p = o + d * t;
            if p.y.abs() <= h {
                consider(t, Vector::new(p.x, 0.0, p.z) / r);
            }
        }
    }
    if d.y.abs() > 1e-12 {
        for side in [-1.0f32, 1.0] {
            let t = (side * h - o.y) / d.y;
            let p = o + d * t;
            if p.x * p.x + p.z * p.z <= r * r {
                consider(t, Vector::new(0.0, side, 0.0));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64;
    use rapier3d::parry::query::RayCast;

    #[test]
    fn closed_form_cylinder_finds_the_first_surface_hit() {
        let (h, r) = (0.1, 0.05);
        let cylinder = Cylinder::new(h, r);
        let pose = Pose::new(Vector::new(0.2, -0.1, 0.3), Vector::new(0.3, -0.7, 0.2));
        let inside = |p: Vector| p.y.abs() < h && p.x * p.x + p.z * p.z < r * r;
        let mut rng = Pcg64::seed_from_u64(7);
        let mut hits = 0;
        for _ in 0..2000 {
            let origin = Vector::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                1.5,
            );
            let aim = pose.translation
                + Vector::new(
                    rng.random_range(-0.15..0.15),
                    rng.random_range(-0.15..0.15),
                    rng.random_range(-0.15..0.15),
                );
            let ray = Ray::new(origin, (aim - origin).normalize());
            let local = |t: f32| pose.inverse_transform_point(ray.origin + ray.dir * t);
            let ours = cast(&cylinder, &pose, &ray, 10.0);
            let parry = cylinder.cast_ray_and_get_normal(&pose, &ray, 10.0, true);
            if let Some((t, _)) = ours {
                hits += 1;
                let p = local(t);
                let radial = (p.x * p.x + p.z * p.z).sqrt();
                let on_side = (radial - r).abs() < 1e-4 && p.y.abs() <= h + 1e-4;
                let on_cap = (p.y.abs() - h).abs() < 1e-4 && radial <= r + 1e-4;
                assert!(on_side || on_cap, "hit off the surface: {p:?}");
                assert!(
                    (0..50).all(|k| !inside(local(t * k as f32 / 50.0))),
                    "missed an earlier hit"
                );
            }
            match (ours, parry) {
                // parry's general (iterative) ray cast is within millimetres of the surface.
                (Some((t, _)), Some(hit)) => assert!((t - hit.time_of_impact).abs() < 1e-2),
                (None, _) => {
                    let entered = (0..4000).any(|k| inside(local(k as f32 * 0.001)));
                    assert!(!entered, "missed a cylinder the ray enters");
                }
                (Some(_), None) => {}
            }
        }
        assert!(hits > 200, "only {hits} hits");
    }
}
