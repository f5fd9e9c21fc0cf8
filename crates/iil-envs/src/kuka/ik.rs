//! Inverse kinematics: damped least squares on the 6-D pose error (position and tool
//! orientation), a null-space pull towards a rest posture for the seventh degree of freedom,
//! and every iterate projected into the joint limits.

use nalgebra::{Isometry3, Matrix6, SMatrix, Vector6};

use super::chain::{DOF, Joints, KinematicChain};

/// The tuning of the solver.
#[derive(Clone, Debug)]
pub struct IkSolver {
    /// Damping λ of the least squares (m): large near singularities, small elsewhere.
    pub damping: f64,
    /// Weight of the orientation error (m per rad) against the position error.
    pub orientation_weight: f64,
    /// Gain of the null-space pull towards the rest posture, per iteration.
    pub rest_gain: f64,
    /// Largest joint change per iteration (rad).
    pub max_joint_step: f64,
    /// Iteration budget per solve.
    pub max_iterations: usize,
    /// Stop when the position error is below this (m).
    pub tolerance: f64,
}

impl Default for IkSolver {
    fn default() -> Self {
        IkSolver {
            damping: 0.02,
            orientation_weight: 0.3,
            rest_gain: 0.05,
            max_joint_step: 0.2,
            max_iterations: 30,
            tolerance: 1e-5,
        }
    }
}

impl IkSolver {
    /// Joint angles within the limits of `chain` that bring the end effector as close as it can
    /// to `target`, starting from `seed`; `rest` resolves the redundancy.
    pub fn solve(
        &self,
        chain: &KinematicChain,
        seed: &Joints,
        target: &Isometry3<f64>,
        rest: &Joints,
    ) -> Joints {
        let mut q = chain.clamp(seed);
        for _ in 0..self.max_iterations {
            let (ee, jac) = chain.jacobian(&q);
            let error = self.pose_error(&ee, target);
            let position_error = error.fixed_rows::<3>(0).norm();
            let done = position_error < self.tolerance && error.norm() < 3.0 * self.tolerance;
            if done {
                break;
            }
            let mut weighted = jac;
            weighted
                .fixed_rows_mut::<3>(3)
                .scale_mut(self.orientation_weight);
            let j = SMatrix::<f64, 6, DOF>::from_iterator(weighted.iter().copied());
            let damped = j * j.transpose() + Matrix6::identity() * self.damping.powi(2);
            let Some(inverse) = damped.try_inverse() else {
                break;
            };
            let pseudo_inverse = j.transpose() * inverse;
            let null_space = SMatrix::<f64, DOF, DOF>::identity() - pseudo_inverse * j;
            let mut dq = pseudo_inverse * error + null_space * ((rest - q) * self.rest_gain);
            let largest = dq.amax();
            if largest > self.max_joint_step {
                dq *= self.max_joint_step / largest;
            }
            q = chain.clamp(&(q + dq));
        }
        q
    }

    /// The weighted 6-D error from `ee` to `target`: position, then rotation vector.
    fn pose_error(&self, ee: &Isometry3<f64>, target: &Isometry3<f64>) -> Vector6<f64> {
        let dp = target.translation.vector - ee.translation.vector;
        let dr = (target.rotation * ee.rotation.inverse()).scaled_axis() * self.orientation_weight;
        Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
    }
}
