//! The legs: their joints' limits, Box2D's assembly of the joints during the reset step, and
//! the legs' motors.

use rapier2d::prelude::*;

#[cfg(test)]
use super::world::BodyState;
use super::world::{LEG_AWAY, LEG_DOWN, SCALE, World};

/// The legs' motor torque: the spring that holds the lander up. Box2D's leg motor is a
/// velocity servo (0.3 rad/s towards the retracted limit) limited to this torque.
/// Gymnasium's `i` of `legs[0]` and `legs[1]`: leg 1 hangs on the +x side.
pub(super) const LEG_SIDE: [f32; 2] = [-1.0, 1.0];
const LEG_SPRING_TORQUE: f32 = 40.0;
/// Box2D's motor speed towards the retracted limit ("low enough not to jump back into the sky").
const LEG_MOTOR_SPEED: f32 = 0.3;
/// Gains of rapier's motor in flight: a stiff servo to the retracted angle at
/// [`LEG_MOTOR_SPEED`], limited to [`LEG_SPRING_TORQUE`].
const FLIGHT_MOTOR_STIFFNESS: f32 = 2000.0;
const FLIGHT_MOTOR_DAMPING: f32 = 50.0;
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
        self.free_joints();
        self.apply_moves();
    }

    /// Moves the bodies' world centres of mass along with bodies moved by hand, so that the
    /// next impulses turn them about the right points.
    pub(super) fn apply_moves(&mut self) {
        for handle in self.bodies() {
            let body = &mut self.physics.bodies[handle];
            body.recompute_mass_properties_from_colliders(&self.physics.colliders);
        }
    }

    /// Gives the leg joints their limits (the legs' motors start with them).
    pub(super) fn free_joints(&mut self) {
        for leg in 0..2 {
            let [lo, hi] = leg_limits(leg);
            let reference = reference_angle(leg);
            if let Some(joint) = self.physics.impulse_joints.get_mut(self.joints[leg], true) {
                joint
                    .data
                    .set_limits(JointAxis::AngX, [lo + reference, hi + reference]);
            }
        }
        self.assembled = true;
    }

    /// The legs' motors. In flight, rapier's joint motor servoes each leg to its retracted
    /// limit at 0.3 rad/s with at most 40 N·m, as Box2D's. Rapier's torque-limited motors do
    /// not resist loads that come through the joint's point constraint (its motor row is not
    /// coupled with it: a leg standing on the ground folds under any load), so while a leg is
    /// near the ground the motor is modelled by its saturated torque instead — 40 N·m between
    /// lander and leg towards the retracted limit, which is what Box2D's motor gives whenever
    /// a leg is loaded or resting on its limit (Gymnasium's `GetMotorTorque` reads ±40 at rest).
    pub(super) fn drive_legs(&mut self) {
        let near_ground = self
            .leg_colliders
            .iter()
            .any(|&c| self.within_ground(c, f32::MAX));
        for (leg, &side) in LEG_SIDE.iter().enumerate() {
            if near_ground {
                let torque = side * LEG_SPRING_TORQUE;
                self.physics.bodies[self.legs[leg]].add_torque(torque, true);
                self.physics.bodies[self.lander].add_torque(-torque, true);
            }
            let retracted = retracted_angle(leg) + reference_angle(leg);
            if let Some(joint) = self.physics.impulse_joints.get_mut(self.joints[leg], true) {
                if near_ground {
                    joint.data.set_motor_max_force(JointAxis::AngX, 0.0);
                } else {
                    joint
                        .data
                        .set_motor(
                            JointAxis::AngX,
                            retracted,
                            LEG_MOTOR_SPEED * side,
                            FLIGHT_MOTOR_STIFFNESS,
                            FLIGHT_MOTOR_DAMPING,
                        )
                        .set_motor_max_force(JointAxis::AngX, LEG_SPRING_TORQUE);
                }
            }
        }
    }

    /// Box2D's joint angle of each leg.
    pub fn leg_angles(&self) -> [f32; 2] {
        std::array::from_fn(|leg| {
            let joint = self.physics.impulse_joints.get(self.joints[leg]);
            let lander = self.physics.bodies[self.lander].rotation();
            let body = self.physics.bodies[self.legs[leg]].rotation();
            let angle = joint.map_or(0.0, |j| RevoluteJoint { data: j.data }.angle(lander, body));
            angle - reference_angle(leg)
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
        self.free_joints();
        self.apply_moves();
    }
}
