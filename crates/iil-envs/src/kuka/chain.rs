//! The arm's kinematic chain on nalgebra: forward kinematics and the geometric Jacobian,
//! built from the URDF joints between the base and the end effector.

use nalgebra::{
    Isometry3, Matrix6xX, Point3, SVector, Translation3, Unit, UnitQuaternion, Vector3,
};

/// Number of actuated joints of the LBR iiwa.
pub const DOF: usize = 7;

/// Joint angles, one per actuated joint, base to flange (rad).
pub type Joints = SVector<f64, DOF>;

/// One URDF joint on the path from the base to the end effector.
#[derive(Clone, Debug)]
pub struct ChainJoint {
    /// The joint frame in its parent link's frame (the URDF `<origin>`).
    pub origin: Isometry3<f64>,
    /// The rotation axis in the joint frame; `None` for a fixed joint.
    pub axis: Option<Unit<Vector3<f64>>>,
    /// Joint limits (rad); unused for a fixed joint.
    pub lower: f64,
    pub upper: f64,
}

/// The serial chain base → end effector with exactly [`DOF`] revolute joints.
#[derive(Clone, Debug)]
pub struct KinematicChain {
    joints: Vec<ChainJoint>,
    lower: Joints,
    upper: Joints,
}

impl KinematicChain {
    /// A chain of `joints` in order from the base; the caller checked that exactly [`DOF`] of
    /// them are revolute.
    pub fn new(joints: Vec<ChainJoint>) -> Self {
        let revolute = || joints.iter().filter(|j| j.axis.is_some());
        let lower = Joints::from_iterator(revolute().map(|j| j.lower));
        let upper = Joints::from_iterator(revolute().map(|j| j.upper));
        KinematicChain {
            joints,
            lower,
            upper,
        }
    }

    /// Lower joint limits.
    pub fn lower(&self) -> &Joints {
        &self.lower
    }

    /// Upper joint limits.
    pub fn upper(&self) -> &Joints {
        &self.upper
    }

    /// `q` clamped into the joint limits.
    pub fn clamp(&self, q: &Joints) -> Joints {
        q.zip_zip_map(&self.lower, &self.upper, |q, lo, hi| q.clamp(lo, hi))
    }

    /// The end-effector pose in the base frame.
    pub fn forward(&self, q: &Joints) -> Isometry3<f64> {
        self.walk(q, |_, _| ())
    }

    /// The end-effector pose and the 6×DOF geometric Jacobian (rows: linear velocity, then
    /// angular velocity of the end effector, in the base frame).
    pub fn jacobian(&self, q: &Joints) -> (Isometry3<f64>, Matrix6xX<f64>) {
        let mut axes: Vec<(Point3<f64>, Vector3<f64>)> = Vec::with_capacity(DOF);
        let ee = self.walk(q, |origin, axis| axes.push((origin, axis)));
        let p = ee.translation.vector;
        let mut jac = Matrix6xX::zeros(DOF);
        for (i, (origin, axis)) in axes.into_iter().enumerate() {
            let lin = axis.cross(&(p - origin.coords));
            jac.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, i).copy_from(&axis);
        }
        (ee, jac)
    }

    /// Composes the chain at `q`, calling `at_joint(origin, axis)` (base frame) for each
    /// revolute joint, and returns the end-effector pose.
    fn walk(
        &self,
        q: &Joints,
        mut at_joint: impl FnMut(Point3<f64>, Vector3<f64>),
    ) -> Isometry3<f64> {
        let mut pose = Isometry3::identity();
        let mut i = 0;
        for joint in &self.joints {
            pose *= joint.origin;
            if let Some(axis) = joint.axis {
                at_joint(
                    Point3::from(pose.translation.vector),
                    pose.rotation * axis.into_inner(),
                );
                pose *= Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&axis, q[i]),
                );
                i += 1;
            }
        }
        pose
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn planar_two_link() -> KinematicChain {
        let z = Some(Vector3::z_axis());
        let joint = |x: f64, axis| ChainJoint {
            origin: Isometry3::translation(x, 0.0, 0.0),
            axis,
            lower: -1.0,
            upper: 1.0,
        };
        let mut joints = vec![joint(0.0, z), joint(1.0, z)];
        joints.extend((0..DOF - 2).map(|_| joint(0.0, Some(Vector3::x_axis()))));
        joints.push(joint(0.5, None));
        KinematicChain::new(joints)
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let chain = planar_two_link();
        let q = Joints::from_fn(|i, _| 0.1 * i as f64 - 0.2);
        let (ee, jac) = chain.jacobian(&q);
        for i in 0..DOF {
            let mut dq = q;
            dq[i] += 1e-6;
            let moved = chain.forward(&dq).translation.vector;
            let numeric = (moved - ee.translation.vector) / 1e-6;
            let analytic = jac.fixed_view::<3, 1>(0, i);
            assert!((numeric - analytic).norm() < 1e-5, "joint {i}");
        }
    }

    #[test]
    fn clamp_respects_limits() {
        let chain = planar_two_link();
        let q = chain.clamp(&Joints::repeat(5.0));
        assert_eq!(q, Joints::repeat(1.0));
    }
}
