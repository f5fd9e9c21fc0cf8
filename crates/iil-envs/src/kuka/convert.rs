//! The one place where rapier's glam types (f32) meet the nalgebra types (f64) of the
//! kinematics and inverse kinematics.

use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d::math::{Pose, Rotation, Vector};

/// A rapier point or vector as a nalgebra point.
pub fn point_to_na(v: Vector) -> Point3<f64> {
    Point3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// A nalgebra point as a rapier vector.
pub fn point_from_na(p: &Point3<f64>) -> Vector {
    Vector::new(p.x as f32, p.y as f32, p.z as f32)
}

/// A nalgebra vector as a rapier vector.
pub fn vector_from_na(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// A nalgebra isometry as a rapier pose.
pub fn pose_from_na(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        vector_from_na(&iso.translation.vector),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_move_points_alike() {
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let pose = pose_from_na(&iso);
        for p in [
            Point3::origin(),
            Point3::new(0.3, 0.2, 0.1),
            Point3::new(-1.0, 2.0, 0.5),
        ] {
            let moved = pose * point_from_na(&p);
            assert!((point_to_na(moved) - iso * p).norm() < 1e-6);
        }
    }
}
