//! The lander's rapier world: the terrain, the lander body and its two legs on motorised
//! revolute joints (locked for the reset step, then multibody joints, see `legs`), built as
//! Gymnasium's `LunarLander.reset` builds its Box2D world.

use rapier2d::prelude::*;

use super::legs::{LegJoints, leg_anchor, reference_angle};
use super::terrain::Terrain;
use crate::world2d::{pipeline, snapshot};

/// Pixels per metre.
pub(super) const SCALE: f32 = 30.0;
/// Control (and physics) steps per second.
pub(super) const FPS: f32 = 50.0;
/// Viewport width and height in metres (600 × 400 px).
pub(super) const W: f32 = 600.0 / SCALE;
pub(super) const H: f32 = 400.0 / SCALE;

/// The lander hull in pixels, counter-clockwise.
pub(super) const LANDER_POLY: [(f32, f32); 6] = [
    (-14.0, 17.0),
    (-17.0, 0.0),
    (-17.0, -10.0),
    (17.0, -10.0),
    (17.0, 0.0),
    (14.0, 17.0),
];
const LANDER_DENSITY: f32 = 5.0;
const LANDER_FRICTION: f32 = 0.1;
pub(super) const LEG_AWAY: f32 = 20.0;
/// Height of the leg joint above the leg's centre, in pixels.
pub(super) const LEG_DOWN: f32 = 18.0;
pub(super) const LEG_W: f32 = 2.0;
pub(super) const LEG_H: f32 = 8.0;
const LEG_DENSITY: f32 = 1.0;
/// Box2D's default fixture friction, which the legs keep.
const LEG_FRICTION: f32 = 0.2;

const TERRAIN_FRICTION: f32 = 0.1;
/// The friction of the flat edge along y = 0 under the terrain (Box2D's default).
const BASE_FRICTION: f32 = 0.2;
/// Two shapes touch when closer than this: Box2D's polygons and edges carry a skin of
/// `b2_polygonRadius` = 0.01 m each, and a Box2D contact begins within their sum.
const TOUCH_DISTANCE: f32 = 0.02;
/// Rapier substeps per 0.02 s step (see [`integration_parameters`]).
const SOLVER_ITERATIONS: usize = 4;
/// Gauss-Seidel sweeps per substep: the contacts of the light legs (1.4 % of the mass) between
/// the lander and the ground need them to converge (with 4 a standing lander keeps jittering
/// above the rest thresholds, and the heuristic's mean return drops to 146).
const PGS_ITERATIONS: usize = 10;
const GROUND: Group = Group::GROUP_1;
const LANDER: Group = Group::GROUP_5;
const LEGS: Group = Group::GROUP_6;

/// Box2D steps once per 0.02 s with 180 velocity and 60 position iterations: joints and
/// contacts are solved to convergence. Rapier's equivalent is a few TGS substeps of several
/// sweeps each; contact recycling is off so contact distances are always current.
fn integration_parameters() -> IntegrationParameters {
    IntegrationParameters {
        dt: 1.0 / FPS,
        num_solver_iterations: SOLVER_ITERATIONS,
        num_internal_pgs_iterations: PGS_ITERATIONS,
        warmstart_joints: true,
        contact_recycling: false,
        ..IntegrationParameters::default()
    }
}

/// One body's pose and velocity in world units (m, rad, m/s, rad/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct BodyState {
    pub position: Vector,
    pub angle: f32,
    pub linvel: Vector,
    pub angvel: f32,
}

/// The physics of one episode.
pub(super) struct World {
    pub(super) physics: PhysicsWorld,
    pub(super) lander: RigidBodyHandle,
    pub(super) legs: [RigidBodyHandle; 2],
    pub(super) joints: LegJoints,
    pub(super) lander_collider: ColliderHandle,
    pub(super) leg_colliders: [ColliderHandle; 2],
    pub(super) ground: [ColliderHandle; 2],
    /// The lander's angle, unwrapped (Box2D's angle is not reduced to (−π, π]).
    pub(super) angle: f32,
}

impl World {
    /// Builds the world with the lander at the top centre and its legs hanging at their
    /// creation angles, joints locked: the state Box2D solves the reset step's velocities in.
    /// Call [`World::assemble_legs`] after that first step.
    pub fn new(terrain: &Terrain, gravity: f32) -> Self {
        let mut physics = PhysicsWorld {
            gravity: Vector::new(0.0, gravity),
            integration_parameters: integration_parameters(),
            physics_pipeline: pipeline(),
            ..PhysicsWorld::default()
        };
        let ground_groups = InteractionGroups::new(GROUND, Group::ALL, InteractionTestMode::And);
        let moon = physics.bodies.insert(RigidBodyBuilder::fixed());
        let mut ground_collider = |builder: ColliderBuilder, friction: f32| {
            let collider = builder
                .friction(friction)
                .friction_combine_rule(CoefficientCombineRule::GeometricMean)
                .restitution_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(ground_groups);
            physics
                .colliders
                .insert_with_parent(collider, moon, &mut physics.bodies)
        };
        let base = ground_collider(
            ColliderBuilder::segment(Vector::ZERO, Vector::new(W, 0.0)),
            BASE_FRICTION,
        );
        let surface = ground_collider(
            ColliderBuilder::polyline(terrain.points.to_vec(), None),
            TERRAIN_FRICTION,
        );

        let start = Vector::new(W / 2.0, H);
        let lander = physics.bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(start)
                .can_sleep(false),
        );
        let hull: Vec<Vector> = LANDER_POLY
            .iter()
            .map(|&(x, y)| Vector::new(x / SCALE, y / SCALE))
            .collect();
        let lander_collider = physics.colliders.insert_with_parent(
            ColliderBuilder::convex_hull(&hull)
                .expect("the lander hull is a convex polygon")
                .density(LANDER_DENSITY)
                .friction(LANDER_FRICTION)
                .restitution(0.0)
                .collision_groups(InteractionGroups::new(
                    LANDER,
                    GROUND,
                    InteractionTestMode::And,
                )),
            lander,
            &mut physics.bodies,
        );

        let mut legs = [lander; 2];
        let mut leg_colliders = [lander_collider; 2];
        let mut joints = Vec::with_capacity(2);
        for leg in 0..2 {
            let angle = reference_angle(leg);
            let position = start - Rotation::new(angle).transform_vector(leg_anchor(leg));
            legs[leg] = physics.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .pose(Pose::new(position, angle))
                    .can_sleep(false),
            );
            leg_colliders[leg] = physics.colliders.insert_with_parent(
                ColliderBuilder::cuboid(LEG_W / SCALE, LEG_H / SCALE)
                    .density(LEG_DENSITY)
                    .friction(LEG_FRICTION)
                    .restitution(0.0)
                    .collision_groups(InteractionGroups::new(
                        LEGS,
                        GROUND,
                        InteractionTestMode::And,
                    )),
                legs[leg],
                &mut physics.bodies,
            );
            // Rapier's joint angle is the bodies' angle difference; Box2D's subtracts the
            // reference angle. Locked at creation for the reset step.
            let joint = RevoluteJointBuilder::new()
                .local_anchor1(Vector::ZERO)
                .local_anchor2(leg_anchor(leg))
                .contacts_enabled(false)
                .limits([angle, angle])
                .motor_model(MotorModel::ForceBased);
            joints.push(
                physics
                    .impulse_joints
                    .insert(lander, legs[leg], joint, true),
            );
        }
        World {
            physics,
            lander,
            legs,
            joints: LegJoints::Assembling([joints[0], joints[1]]),
            lander_collider,
            leg_colliders,
            ground: [base, surface],
            angle: 0.0,
        }
    }

    /// Advances 1/FPS s; forces added before are applied during this step only. The first
    /// step ends with the legs' assembly.
    pub fn step(&mut self) {
        self.physics.step();
        self.sync_velocities();
        for handle in self.bodies() {
            let body = &mut self.physics.bodies[handle];
            body.reset_forces(false);
            body.reset_torques(false);
        }
        let wrapped = self.physics.bodies[self.lander].rotation().angle();
        let turn = (wrapped - self.angle + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU)
            - std::f32::consts::PI;
        self.angle += turn;
        if matches!(self.joints, LegJoints::Assembling(_)) {
            self.assemble_legs();
        }
    }

    /// The lander body and the two legs.
    pub(super) fn bodies(&self) -> [RigidBodyHandle; 3] {
        [self.lander, self.legs[0], self.legs[1]]
    }

    /// The lander's body (origin, mass, impulses).
    pub fn lander(&self) -> &RigidBody {
        &self.physics.bodies[self.lander]
    }

    pub fn lander_mut(&mut self) -> &mut RigidBody {
        &mut self.physics.bodies[self.lander]
    }

    /// The lander's pose (unwrapped angle) and centre-of-mass velocity.
    pub fn lander_state(&self) -> BodyState {
        let body = self.lander();
        BodyState {
            position: body.translation(),
            angle: self.angle,
            linvel: body.linvel(),
            angvel: body.angvel(),
        }
    }

    /// Every body's linear and angular speed, for the rest rule.
    pub fn speeds(&self) -> [(f32, f32); 3] {
        self.bodies().map(|h| {
            let body = &self.physics.bodies[h];
            (body.linvel().length(), body.angvel().abs())
        })
    }

    /// Whether `collider` is within [`TOUCH_DISTANCE`] of the ground, from the contacts found
    /// at the start of the last step (as Box2D's contact listener, which runs there too).
    pub(super) fn touches_ground(&self, collider: ColliderHandle) -> bool {
        self.within_ground(collider, TOUCH_DISTANCE)
    }

    /// Whether `collider` has a contact point closer than `distance` to the ground (with
    /// `f32::MAX`: any contact the narrow phase predicts).
    pub(super) fn within_ground(&self, collider: ColliderHandle, distance: f32) -> bool {
        self.ground.iter().any(|&ground| {
            self.physics
                .narrow_phase
                .contact_pair(collider, ground)
                .is_some_and(|pair| {
                    pair.manifolds()
                        .iter()
                        .flat_map(|m| m.points.iter())
                        .any(|p| p.dist < distance)
                })
        })
    }

    /// Each leg's ground contact.
    pub fn leg_contacts(&self) -> [bool; 2] {
        self.leg_colliders.map(|c| self.touches_ground(c))
    }

    /// Gymnasium's `game_over`: the lander's body (not a leg) touches the ground.
    pub fn body_touches_ground(&self) -> bool {
        self.touches_ground(self.lander_collider)
    }

    /// Total mass of the lander and its legs.
    #[cfg(test)]
    pub fn total_mass(&self) -> f32 {
        self.bodies()
            .iter()
            .map(|&h| self.physics.bodies[h].mass())
            .sum()
    }

    /// Total linear momentum of the lander and its legs.
    #[cfg(test)]
    pub fn momentum(&self) -> Vector {
        self.bodies()
            .iter()
            .map(|&h| {
                let body = &self.physics.bodies[h];
                body.mass() * body.linvel()
            })
            .sum()
    }
}

impl Clone for World {
    /// A full snapshot. Rapier's pipelines hold only scratch memory, so the copy gets new ones.
    fn clone(&self) -> Self {
        World {
            physics: snapshot(&self.physics),
            ..*self
        }
    }
}
