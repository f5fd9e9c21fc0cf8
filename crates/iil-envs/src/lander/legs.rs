//! The legs: Box2D's assembly of their joints during the reset step, then multibody joints
//! with Box2D's limits and motors.

use rapier2d::prelude::*;

#[cfg(test)]
use super::world::BodyState;
use super::world::{LEG_AWAY, LEG_DOWN, SCALE, World};

/// Gymnasium's `i` of `legs[0]` and `legs[1]`: leg 1 hangs on the +x side.
pub(super) const LEG_SIDE: [f32; 2] = [-1.0, 1.0];
/// The legs' motor torque: the spring that holds the lander up. Box2D's leg motor is a
/// velocity servo (0.3 rad/s towards the retracted limit) limited to this torque.
const LEG_SPRING_TORQUE: f32 = 40.0;
/// Box2D's motor speed towards the retracted limit ("low enough not to jump back into the sky").
const LEG_MOTOR_SPEED: f32 = 0.3;
/// Gain of rapier's velocity motor (N·m·s/rad): high enough to make it Box2D's rigid velocity
/// constraint (its softness, 1/(dt·gain), is 0.1 % of the leg's inverse inertia about the
/// joint), the torque limit doing the rest.
const LEG_MOTOR_GAIN: f32 = 1.0e4;
/// Box2D's joint angle of leg 1 (leg 2: the negative) right after the reset step: Gymnasium
/// creates the legs with their joints unassembled, and Box2D's position solver assembles them
/// at this angle (measured 0.540–0.545 over seeds); the motor then pulls the legs in to the limit.
const LEG_ASSEMBLED_ANGLE: f32 = 0.542;

/// The joint limits of each leg in Box2D's joint angle.
fn leg_limits(leg: usize) -> [f32; 2] {
    if LEG_SIDE[leg] < 0.0 {
        [0.9 - 0.5, 0.9]
    } else {
        [-0.9, -0.9 + 0.5]
    }
}

/// The joint angle a leg's motor pulls it to: the limit nearer the vertical.
#[cfg(test)]
fn retracted_angle(leg: usize) -> f32 {
    let [lo, hi] = leg_limits(leg);
    if LEG_SIDE[leg] < 0.0 { lo } else { hi }
}

/// Box2D's reference angle of each leg joint (pybox2d takes it from the bodies' initial angles).
pub(super) fn reference_angle(leg: usize) -> f32 {
    LEG_SIDE[leg] * 0.05
}

/// The joint anchor in the leg's frame.
pub(super) fn leg_anchor(leg: usize) -> Vector {
    Vector::new(LEG_SIDE[leg] * LEG_AWAY / SCALE, LEG_DOWN / SCALE)
}

impl World {
    /// Box2D's position solver at the end of the reset step: the legs jump to their assembled
    /// angle (velocities kept), the whole lander shifting so that its centre of mass stays put,
    /// and from then on the joints have their limits and their motors pull the legs in.
    pub(super) fn assemble_legs(&mut self) {
        let lander_position = self.physics.bodies[self.lander].translation();
        let lander_mass = self.physics.bodies[self.lander].mass();
        let mut total_mass = lander_mass;
        let mut moment_shift = Vector::ZERO;
        for (leg, &side) in LEG_SIDE.iter().enumerate() {
            let angle = self.angle + reference_angle(leg) - side * LEG_ASSEMBLED_ANGLE;
            let position = lander_position - Rotation::new(angle).transform_vector(leg_anchor(leg));
            let body = &mut self.physics.bodies[self.legs[leg]];
            total_mass += body.mass();
            moment_shift += body.mass() * (position - body.translation());
            body.set_position(Pose::new(position, angle), true);
        }
        let shift = -moment_shift / total_mass;
        for handle in self.bodies() {
            let body = &mut self.physics.bodies[handle];
            let moved = body.translation() + shift;
            body.set_translation(moved, true);
        }
        self.apply_moves();
        self.articulate_legs();
    }

    /// Moves the bodies' world centres of mass along with bodies moved by hand, so that the
    /// next impulses turn them about the right points.
    pub(super) fn apply_moves(&mut self) {
        for handle in self.bodies() {
            let body = &mut self.physics.bodies[handle];
            body.recompute_mass_properties_from_colliders(&self.physics.colliders);
        }
    }

    /// Replaces the leg joints by Box2D's free leg joints — limits, and the motor at
    /// 0.3 rad/s towards the retracted limit with at most 40 N·m — as rapier multibody joints
    /// from the bodies' current poses and velocities. In reduced coordinates the joints hold
    /// exactly, so the motor and the limits carry a standing lander as in Box2D (with impulse
    /// joints rapier's solver does not converge for legs this light: the motor gives way).
    pub(super) fn articulate_legs(&mut self) {
        let p = &mut self.physics;
        match self.joints {
            LegJoints::Assembling(joints) => {
                for joint in joints {
                    p.impulse_joints.remove(joint, true);
                }
            }
            LegJoints::Articulated(joints) => {
                for joint in joints {
                    p.multibody_joints.remove(joint, true);
                }
            }
        }
        let lander = p.bodies[self.lander].clone();
        let mut handles = Vec::with_capacity(2);
        for (leg, &side) in LEG_SIDE.iter().enumerate() {
            let [lo, hi] = leg_limits(leg);
            let reference = reference_angle(leg);
            let joint = RevoluteJointBuilder::new()
                .local_anchor1(Vector::ZERO)
                .local_anchor2(leg_anchor(leg))
                .contacts_enabled(false)
                .limits([lo + reference, hi + reference])
                .motor_model(MotorModel::ForceBased)
                .motor_velocity(LEG_MOTOR_SPEED * side, LEG_MOTOR_GAIN)
                .motor_max_force(LEG_SPRING_TORQUE);
            let handle = p
                .multibody_joints
                .insert(self.lander, self.legs[leg], joint, true)
                .expect("a leg joins the lander's multibody once");
            handles.push(handle);
        }
        let (multibody, _) = p
            .multibody_joints
            .get_mut(handles[0])
            .expect("the joint just inserted");
        // Box2D damps nothing; rapier gives angular multibody coordinates 0.1 by default.
        multibody.damping_mut().fill(0.0);
        let mut displacement = vec![0.0; multibody.ndofs()];
        let mut velocity = vec![0.0; multibody.ndofs()];
        // The root's coordinates: its centre-of-mass velocity; its position is read from the
        // body at every step, but its angle (in 2D) only integrates from the start, so set it.
        velocity[..3].copy_from_slice(&[lander.linvel().x, lander.linvel().y, lander.angvel()]);
        displacement[2] = lander.rotation().angle();
        for leg in 0..2 {
            let link = multibody
                .links()
                .find(|link| link.rigid_body_handle() == self.legs[leg])
                .expect("the leg is a link")
                .assembly_id();
            let body = &p.bodies[self.legs[leg]];
            displacement[link] = relative_angle(lander.rotation(), body.rotation());
            velocity[link] = body.angvel() - lander.angvel();
        }
        multibody.apply_displacements(&displacement);
        multibody
            .generalized_velocity_mut()
            .copy_from_slice(&velocity);
        multibody.forward_kinematics(&p.bodies, true);
        multibody.update_rigid_bodies(&mut p.bodies, true);
        self.joints = LegJoints::Articulated([handles[0], handles[1]]);
        // The legs' velocities as the joints allow them (Box2D's assembly leaves them free).
        self.sync_velocities();
    }

    /// Gives the bodies the multibody's velocities after a step. Rapier writes a multibody's
    /// link velocities into its bodies before its last substep only, so the bodies' own
    /// velocities lag by one substep (a quarter of a step's gravity missing, for one).
    pub(super) fn sync_velocities(&mut self) {
        let LegJoints::Articulated([joint, _]) = self.joints else {
            return;
        };
        let p = &mut self.physics;
        let Some((multibody, _)) = p.multibody_joints.get(joint) else {
            return;
        };
        for (id, link) in multibody.links().enumerate() {
            let v = multibody.body_jacobian(id) * multibody.generalized_velocity();
            let body = &mut p.bodies[link.rigid_body_handle()];
            body.set_linvel(Vector::new(v[0], v[1]), false);
            body.set_angvel(v[2], false);
        }
    }

    /// Box2D's joint angle of each leg.
    pub fn leg_angles(&self) -> [f32; 2] {
        let lander = self.physics.bodies[self.lander].rotation();
        std::array::from_fn(|leg| {
            let body = self.physics.bodies[self.legs[leg]].rotation();
            relative_angle(lander, body) - reference_angle(leg)
        })
    }

    /// Puts the lander in `state`, its legs retracted at their joint limits and moving with it
    /// as one rigid body.
    #[cfg(test)]
    pub fn place(&mut self, state: BodyState) {
        let lander = &mut self.physics.bodies[self.lander];
        lander.set_position(Pose::new(state.position, state.angle), true);
        lander.set_linvel(state.linvel, true);
        lander.set_angvel(state.angvel, true);
        lander.recompute_mass_properties_from_colliders(&self.physics.colliders);
        let com = lander.center_of_mass();
        self.angle = state.angle;
        for leg in 0..2 {
            let angle = state.angle + reference_angle(leg) + retracted_angle(leg);
            let position = state.position - Rotation::new(angle).transform_vector(leg_anchor(leg));
            let body = &mut self.physics.bodies[self.legs[leg]];
            body.set_position(Pose::new(position, angle), true);
            let r = position - com;
            body.set_linvel(state.linvel + state.angvel * r.perp(), true);
            body.set_angvel(state.angvel, true);
        }
        self.apply_moves();
        self.articulate_legs();
    }
}

/// The legs' joints: locked impulse joints during the reset step (Box2D assembles them at its
/// end), multibody joints from then on.
#[derive(Clone, Copy, Debug)]
pub(super) enum LegJoints {
    Assembling([ImpulseJointHandle; 2]),
    Articulated([MultibodyJointHandle; 2]),
}

/// The angle of `body` relative to `lander`, in (−π, π]: rapier's revolute joint angle for
/// joint frames without rotation.
fn relative_angle(lander: &Rotation, body: &Rotation) -> f32 {
    (lander.inverse() * *body).angle()
}
