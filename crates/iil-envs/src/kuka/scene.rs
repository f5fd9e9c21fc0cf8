//! The simulated scene on rapier3d: the arm (a multibody built by rapier3d-urdf with a position
//! motor on each joint), the table, the floor and the target. Built in one function, stepped
//! in another.

use std::path::Path;

use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};

use super::chain::{DOF, Joints};
use nalgebra::Isometry3;

use super::convert::pose_from_na;
use super::model::{ArmModel, EE_LINK, collision_colours, isometry};
use crate::EnvError;

/// Physics time step (s), PyBullet's default.
pub const PHYSICS_DT: f64 = 1.0 / 240.0;
/// The part of a control period over which the joint targets move (see [`Scene::track`]).
const RAMP_FRACTION: f64 = 2.0 / 3.0;
/// Height of the table top (m): the robot stands on the table at the world origin.
pub const TABLE_TOP: f32 = 0.0;
/// The table top spans this box in x and y (m).
pub const TABLE_X: [f32; 2] = [-0.3, 1.0];
pub const TABLE_Y: [f32; 2] = [-0.55, 0.55];
const TABLE_THICKNESS: f32 = 0.04;
const TABLE_HEIGHT: f32 = 0.7;
/// Radius of the target ball (m); it rests on the table.
pub const TARGET_RADIUS: f32 = 0.03;
/// The four places the target can be at, on the table (x, y, z of the ball centre).
pub const TARGET_POSITIONS: [[f32; 3]; 4] = [
    [0.45, -0.2, TABLE_TOP + TARGET_RADIUS],
    [0.45, 0.2, TABLE_TOP + TARGET_RADIUS],
    [0.65, -0.2, TABLE_TOP + TARGET_RADIUS],
    [0.65, 0.2, TABLE_TOP + TARGET_RADIUS],
];
/// Motor stiffness and damping per joint (acceleration based: rad/s² per rad and per rad/s):
/// critically damped at ω = 1000 rad/s, so the joints follow their targets within a few
/// physics steps; the torque stays within the URDF's `effort` limit.
const MOTOR_STIFFNESS: f32 = 1000.0 * 1000.0;
const MOTOR_DAMPING: f32 = 2.0 * 1000.0;

const TABLE_COLOUR: [f32; 3] = [0.62, 0.45, 0.28];
const FLOOR_COLOUR: [f32; 3] = [0.55, 0.55, 0.55];
const TARGET_COLOUR: [f32; 3] = [0.1, 0.85, 0.2];

/// A flat colour, stored in a collider's `user_data`.
pub fn pack_colour(rgb: [f32; 3]) -> u128 {
    rgb.iter().fold(0u128, |acc, &c| {
        (acc << 8) | (c.clamp(0.0, 1.0) * 255.0).round() as u128
    })
}

/// The colour stored by [`pack_colour`].
pub fn unpack_colour(data: u128) -> [f32; 3] {
    [16, 8, 0].map(|shift| ((data >> shift) & 0xff) as f32 / 255.0)
}

/// A collider as the camera sees it.
#[derive(Copy, Clone)]
pub struct Drawable<'a> {
    /// World pose of the shape.
    pub pose: Pose,
    pub shape: &'a dyn Shape,
    /// Flat RGB colour in [0, 1].
    pub colour: [f32; 3],
}

/// rapier's pipeline is workspace only: a clone starts with a fresh one.
struct Pipeline(PhysicsPipeline);

impl Clone for Pipeline {
    fn clone(&self) -> Self {
        Pipeline(PhysicsPipeline::new())
    }
}

/// Everything rapier simulates. `Clone` is a snapshot.
#[derive(Clone)]
pub struct Scene {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    ccd: CCDSolver,
    params: IntegrationParameters,
    pipeline: Pipeline,
    /// The multibody joint of each actuated joint, base to flange.
    joints: [MultibodyJointHandle; DOF],
    /// The largest torque of each joint motor (N m), the URDF's `effort`.
    efforts: Joints,
    /// The body the end effector is fixed to, and the end effector's pose in that body.
    tip_body: RigidBodyHandle,
    tip_offset: Pose,
    target: RigidBodyHandle,
}

impl Scene {
    /// The arm of `model` on the table, its joints at 0, the target at `TARGET_POSITIONS[0]`.
    pub fn build(model: &ArmModel, file: &str) -> Result<Scene, EnvError> {
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let mut multibody_joints = MultibodyJointSet::new();

        let options = UrdfLoaderOptions {
            make_roots_fixed: true,
            // The iiwa's controller compensates gravity; the motors only track positions.
            rigid_body_blueprint: RigidBodyBuilder::dynamic()
                .gravity_scale(0.0)
                .can_sleep(false),
            ..UrdfLoaderOptions::default()
        };
        let robot = UrdfRobot::from_robot(&model.robot, options, Path::new("."));
        let link_sources: Vec<usize> = robot.links.iter().map(|l| l.urdf_link_index).collect();
        let joint_sources: Vec<usize> = robot.joints.iter().map(|j| j.urdf_joint_index).collect();
        let handles = robot.insert_using_multibody_joints(
            &mut bodies,
            &mut colliders,
            &mut multibody_joints,
            UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
        );
        for (link, &source) in handles.links.iter().zip(&link_sources) {
            let colours = collision_colours(&model.robot, &model.robot.links[source]);
            for (collider, colour) in link.colliders.iter().zip(colours) {
                colliders[collider.handle].user_data = pack_colour(colour);
            }
        }
        let mut joints = Vec::with_capacity(DOF);
        for &source in &model.actuated {
            let handle = joint_sources
                .iter()
                .position(|&s| s == source)
                .and_then(|k| handles.joints[k].joint);
            joints.push(handle.ok_or_else(|| EnvError::Model {
                file: file.to_string(),
                message: format!(
                    "rapier3d-urdf built no multibody joint for <joint name=\"{}\">",
                    model.robot.joints[source].name
                ),
            })?);
        }
        let joints: [MultibodyJointHandle; DOF] = joints.try_into().expect("DOF joints");
        let (tip_link, tip_offset) = tip_attachment(model, &link_sources);
        let tip_body = handles.links[tip_link].body;

        let table = bodies.insert(RigidBodyBuilder::fixed());
        let top_centre = Vector::new(
            0.5 * (TABLE_X[0] + TABLE_X[1]),
            0.5 * (TABLE_Y[0] + TABLE_Y[1]),
            TABLE_TOP - 0.5 * TABLE_THICKNESS,
        );
        let half = Vector::new(
            0.5 * (TABLE_X[1] - TABLE_X[0]),
            0.5 * (TABLE_Y[1] - TABLE_Y[0]),
            0.5 * TABLE_THICKNESS,
        );
        let top = ColliderBuilder::cuboid(half.x, half.y, half.z)
            .translation(top_centre)
            .user_data(pack_colour(TABLE_COLOUR));
        colliders.insert_with_parent(top, table, &mut bodies);
        let leg_half = 0.5 * (TABLE_HEIGHT - TABLE_THICKNESS);
        for (x, y) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let inset = |range: [f32; 2], i: usize| range[i] + if i == 0 { 0.05 } else { -0.05 };
            let leg = ColliderBuilder::cuboid(0.03, 0.03, leg_half)
                .translation(Vector::new(
                    inset(TABLE_X, x),
                    inset(TABLE_Y, y),
                    TABLE_TOP - TABLE_THICKNESS - leg_half,
                ))
                .user_data(pack_colour(TABLE_COLOUR));
            colliders.insert_with_parent(leg, table, &mut bodies);
        }
        let floor = ColliderBuilder::cuboid(5.0, 5.0, 0.01)
            .translation(Vector::new(0.0, 0.0, TABLE_TOP - TABLE_HEIGHT - 0.01))
            .user_data(pack_colour(FLOOR_COLOUR));
        colliders.insert_with_parent(floor, table, &mut bodies);

        let target =
            bodies.insert(RigidBodyBuilder::fixed().translation(TARGET_POSITIONS[0].into()));
        let ball = ColliderBuilder::ball(TARGET_RADIUS)
            .sensor(true)
            .user_data(pack_colour(TARGET_COLOUR));
        colliders.insert_with_parent(ball, target, &mut bodies);

        let params = IntegrationParameters {
            dt: PHYSICS_DT as Real,
            ..IntegrationParameters::default()
        };
        let mut scene = Scene {
            bodies,
            colliders,
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints,
            soft_bodies: SoftBodySet::new(),
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            ccd: CCDSolver::new(),
            params,
            pipeline: Pipeline(PhysicsPipeline::new()),
            joints,
            efforts: Joints::from_iterator(
                model
                    .actuated
                    .iter()
                    .map(|&j| model.robot.joints[j].limit.effort),
            ),
            tip_body,
            tip_offset,
            target,
        };
        scene.set_motor_targets(&Joints::zeros(), &Joints::zeros());
        Ok(scene)
    }

    /// The joint angles the simulation is at.
    pub fn joints(&self) -> Joints {
        Joints::from_fn(|i, _| {
            let (multibody, link) = self
                .multibody_joints
                .get(self.joints[i])
                .expect("arm joint");
            multibody.link(link).expect("arm link").joint().coords()[3] as f64
        })
    }

    /// The joint velocities (rad/s).
    pub fn joint_velocities(&self) -> Joints {
        Joints::from_fn(|i, _| {
            let (multibody, link) = self
                .multibody_joints
                .get(self.joints[i])
                .expect("arm joint");
            multibody.joint_velocity(multibody.link(link).expect("arm link"))[0] as f64
        })
    }

    /// Puts the arm at `q` at rest (no dynamics), with the motors holding `q`.
    pub fn set_joints(&mut self, q: &Joints) {
        let current = self.joints();
        let mut displacement = Vec::new();
        for (i, handle) in self.joints.iter().enumerate() {
            let (multibody, link) = self.multibody_joints.get(*handle).expect("arm joint");
            displacement.resize(multibody.ndofs(), 0.0);
            let dof = multibody.link(link).expect("arm link").assembly_id();
            displacement[dof] = (q[i] - current[i]) as Real;
        }
        let (multibody, _) = self
            .multibody_joints
            .get_mut(self.joints[0])
            .expect("arm joint");
        multibody.apply_displacements(&displacement);
        multibody.generalized_velocity_mut().fill(0.0);
        multibody.forward_kinematics(&self.bodies, false);
        multibody.update_rigid_bodies(&mut self.bodies, true);
        self.set_motor_targets(q, &Joints::zeros());
    }

    /// The position (and velocity) each joint motor drives its joint to.
    pub fn set_motor_targets(&mut self, q: &Joints, velocity: &Joints) {
        for (i, handle) in self.joints.iter().enumerate() {
            let (multibody, link) = self.multibody_joints.get_mut(*handle).expect("arm joint");
            let joint = &mut multibody.link_mut(link).expect("arm link").joint;
            joint
                .data
                .set_motor(
                    JointAxis::AngX,
                    q[i] as Real,
                    velocity[i] as Real,
                    MOTOR_STIFFNESS,
                    MOTOR_DAMPING,
                )
                .set_motor_max_force(JointAxis::AngX, self.efforts[i] as Real);
        }
    }

    /// Moves the arm from its posture to `goal` in `substeps` physics steps: the motor targets
    /// follow a smooth-step path in joint space (zero velocity at both ends, its velocity as
    /// feed-forward) over the first [`RAMP_FRACTION`] of the period, then hold `goal`.
    pub fn track(&mut self, goal: &Joints, substeps: usize) {
        let start = self.joints();
        let ramp = ((substeps as f64 * RAMP_FRACTION).round() as usize).max(1);
        let duration = ramp as f64 * PHYSICS_DT;
        for k in 1..=substeps {
            let s = (k as f64 / ramp as f64).min(1.0);
            let position = s * s * (3.0 - 2.0 * s);
            let speed = 6.0 * s * (1.0 - s) / duration;
            self.set_motor_targets(
                &(start + (goal - start) * position),
                &((goal - start) * speed),
            );
            self.step(1);
        }
    }

    /// The end-effector pose in the simulation.
    pub fn tip(&self) -> Pose {
        self.bodies[self.tip_body].position() * self.tip_offset
    }

    /// Moves the target ball's centre to `position`.
    pub fn set_target(&mut self, position: Vector) {
        self.bodies[self.target].set_translation(position, false);
    }

    /// Advances the simulation by `substeps` physics steps.
    fn step(&mut self, substeps: usize) {
        for _ in 0..substeps {
            self.pipeline.0.step(
                Vector::new(0.0, 0.0, -9.81),
                &self.params,
                &mut self.islands,
                &mut self.broad_phase,
                &mut self.narrow_phase,
                &mut self.bodies,
                &mut self.colliders,
                &mut self.impulse_joints,
                &mut self.multibody_joints,
                &mut self.soft_bodies,
                &mut self.ccd,
                &(),
                &(),
            );
        }
    }

    /// The colliders of fixed (`moving = false`) or moving bodies as drawables, in a stable
    /// order. Poses come from the bodies, so they are current even before the first physics
    /// step.
    pub fn drawables(&self, moving: bool) -> impl Iterator<Item = Drawable<'_>> {
        self.colliders.iter().filter_map(move |(_, collider)| {
            let body = &self.bodies[collider.parent()?];
            if body.is_fixed() == moving {
                return None;
            }
            Some(Drawable {
                pose: body.position() * collider.position_wrt_parent()?,
                shape: collider.shape(),
                colour: unpack_colour(collider.user_data),
            })
        })
    }
}

/// The rapier link (index into `link_sources`) that carries the end effector, and the end
/// effector's pose in it: rapier3d-urdf drops frame-only links such as the tool tip, so walk
/// up the fixed joints to the first link that has a body.
fn tip_attachment(model: &ArmModel, link_sources: &[usize]) -> (usize, Pose) {
    let robot = &model.robot;
    let mut offset = Isometry3::identity();
    let mut name = EE_LINK;
    loop {
        let source = robot
            .links
            .iter()
            .position(|l| l.name == name)
            .expect("checked link");
        if let Some(k) = link_sources.iter().position(|&s| s == source) {
            return (k, pose_from_na(&offset));
        }
        let joint = robot
            .joints
            .iter()
            .find(|j| j.child.link == name)
            .expect("the end effector hangs below a body");
        offset = isometry(&joint.origin) * offset;
        name = &joint.parent.link;
    }
}
