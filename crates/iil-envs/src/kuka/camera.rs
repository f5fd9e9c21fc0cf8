//! A pinhole camera at a fixed pose: one ray per pixel, and the projection of points to pixels.

use rapier3d::math::Vector;

/// A pinhole camera looking from `eye` at `look_at`, z up, with a vertical field of view.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// The camera position.
    pub eye: Vector,
    /// Image size in pixels.
    pub width: usize,
    pub height: usize,
    forward: Vector,
    right: Vector,
    up: Vector,
    /// tan(fov_y / 2).
    tan_half_y: f32,
    /// tan(fov_x / 2).
    tan_half_x: f32,
}

impl Camera {
    /// A camera at `eye` looking at `look_at` with a vertical field of view in degrees.
    pub fn new(
        eye: Vector,
        look_at: Vector,
        fov_y_degrees: f32,
        width: usize,
        height: usize,
    ) -> Self {
        let forward = (look_at - eye).normalize();
        let right = forward.cross(Vector::Z).normalize();
        let up = right.cross(forward);
        let tan_half_y = (0.5 * fov_y_degrees.to_radians()).tan();
        Camera {
            eye,
            width,
            height,
            forward,
            right,
            up,
            tan_half_y,
            tan_half_x: tan_half_y * width as f32 / height as f32,
        }
    }

    /// The unit direction of the ray through the centre of each pixel, row-major from the top
    /// left.
    pub fn ray_directions(&self) -> Vec<Vector> {
        let mut rays = Vec::with_capacity(self.width * self.height);
        for row in 0..self.height {
            let y = (1.0 - 2.0 * (row as f32 + 0.5) / self.height as f32) * self.tan_half_y;
            for col in 0..self.width {
                let x = (2.0 * (col as f32 + 0.5) / self.width as f32 - 1.0) * self.tan_half_x;
                rays.push((self.forward + self.right * x + self.up * y).normalize());
            }
        }
        rays
    }

    /// The (column, row) pixel coordinates of `p` (pixel centres at integers), or `None` if `p`
    /// is not in front of the camera.
    pub fn project(&self, p: Vector) -> Option<[f32; 2]> {
        let d = p - self.eye;
        let depth = d.dot(self.forward);
        if depth < 1e-3 {
            return None;
        }
        let x = d.dot(self.right) / (depth * self.tan_half_x);
        let y = d.dot(self.up) / (depth * self.tan_half_y);
        Some([
            0.5 * (x + 1.0) * self.width as f32 - 0.5,
            0.5 * (1.0 - y) * self.height as f32 - 0.5,
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_inverts_the_pixel_rays() {
        let camera = Camera::new(Vector::new(1.0, 0.5, 0.8), Vector::ZERO, 50.0, 16, 12);
        let rays = camera.ray_directions();
        for (i, dir) in rays.iter().enumerate() {
            let [col, row] = camera.project(camera.eye + *dir * 2.0).unwrap();
            assert!((col - (i % 16) as f32).abs() < 1e-3 && (row - (i / 16) as f32).abs() < 1e-3);
        }
        assert!(camera.project(camera.eye - rays[0]).is_none());
    }
}
