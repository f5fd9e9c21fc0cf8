//! KUKA reach (thesis 5.6): a 7-DoF LBR iiwa from a URDF on rapier3d, end-effector actions
//! through inverse kinematics, and a ray-cast camera image as the observation.
//!
//! - `model`: the URDF (urdf-rs), checked; `chain`: its kinematics on nalgebra; `ik`: damped
//!   least squares; `convert`: the one place glam (rapier) meets nalgebra.
//! - `scene`: the rapier3d world (arm multibody with joint motors, table, target);
//!   `camera` and `render`: the ray-cast image.
//! - [`KukaReach`]: the env; `feedback`: its key mapping.

mod camera;
mod chain;
mod convert;
pub mod feedback;
mod ik;
mod model;
mod options;
mod reach;
mod render;
mod scene;

pub use chain::{DOF, Joints};
pub use feedback::KukaFeedback;
pub use options::{KukaExpert, KukaObservation, KukaReachOptions};
pub use reach::{
    CONTROL_SUBSTEPS, HOME, KukaReach, MAX_EPISODE_STEPS, OUT_OF_BOX_PENALTY, SOLVED_THRESHOLD,
    SUCCESS_DISTANCE, WORKSPACE,
};
pub use scene::{TARGET_POSITIONS, TARGET_RADIUS};

#[cfg(test)]
mod tests;
