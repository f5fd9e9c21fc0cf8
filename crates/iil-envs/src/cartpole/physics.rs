//! The cart-pole as a rapier2d world: a fixed rail, the cart on a prismatic joint along x, the
//! pole on a revolute joint at the cart's centre. `build` makes the world, `step` advances it.

use rapier2d::prelude::*;

/// Gravitational acceleration (m/s²), pointing down (−y).
pub(crate) const GRAVITY: f32 = 9.8;
/// Mass of the cart (kg).
pub(crate) const CART_MASS: f32 = 1.0;
/// Mass of the pole (kg), a uniform rod.
pub(crate) const POLE_MASS: f32 = 0.1;
/// Half the pole's length (m): the pivot-to-centre-of-mass distance `l`.
pub(crate) const POLE_HALF_LENGTH: f32 = 0.5;
/// Magnitude of the push on the cart (N).
pub(crate) const FORCE_MAG: f32 = 10.0;
/// Simulated seconds per env step.
pub(crate) const TAU: f32 = 0.02;
/// Solver sub-steps of the one rapier step per env step (the env's doc comment says why 16).
pub(crate) const SUBSTEPS: usize = 16;

/// The physical state `[x, x_dot, theta, theta_dot]`, theta = 0 upright, positive towards +x.
pub(crate) type CartPoleState = [f32; 4];

/// The rapier world of one cart-pole. `Clone` is a full snapshot: the bodies, the joints with
/// their warm-start impulses, the islands; only the pipeline's scratch buffers are made afresh.
pub(crate) struct CartPolePhysics {
    integration_parameters: IntegrationParameters,
    pipeline: PhysicsPipeline,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd_solver: CCDSolver,
    cart: RigidBodyHandle,
    pole: RigidBodyHandle,
}

impl Clone for CartPolePhysics {
    fn clone(&self) -> Self {
        Self {
            integration_parameters: self.integration_parameters,
            pipeline: PhysicsPipeline::new(),
            islands: self.islands.clone(),
            broad_phase: self.broad_phase.clone(),
            narrow_phase: self.narrow_phase.clone(),
            bodies: self.bodies.clone(),
            colliders: self.colliders.clone(),
            impulse_joints: self.impulse_joints.clone(),
            multibody_joints: self.multibody_joints.clone(),
            soft_bodies: self.soft_bodies.clone(),
            ccd_solver: self.ccd_solver.clone(),
            cart: self.cart,
            pole: self.pole,
        }
    }
}

impl CartPolePhysics {
    /// Builds the rail, cart and pole in `state`.
    pub(crate) fn build([x, x_dot, theta, theta_dot]: CartPoleState) -> Self {
        let mut bodies = RigidBodySet::new();
        let mut impulse_joints = ImpulseJointSet::new();

        let rail = bodies.insert(RigidBodyBuilder::fixed());
        // The cart's rotation is locked by its joint; its inertia only has to be positive.
        let cart = bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(x, 0.0))
                .linvel(Vector::new(x_dot, 0.0))
                .additional_mass_properties(MassProperties::new(Vector::ZERO, CART_MASS, 1.0))
                .can_sleep(false),
        );
        // A uniform rod of length 2l standing on the pivot: centre of mass l above it,
        // inertia m (2l)² / 12 about that centre. Rapier's angles are counter-clockwise and
        // theta leans the pole towards +x (clockwise), so the body's angle is −theta; its
        // linear velocity is that of its centre of mass.
        let l = POLE_HALF_LENGTH;
        let (sin, cos) = theta.sin_cos();
        let pole = bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(x, 0.0))
                .rotation(-theta)
                .linvel(Vector::new(
                    x_dot + l * theta_dot * cos,
                    -l * theta_dot * sin,
                ))
                .angvel(-theta_dot)
                .additional_mass_properties(MassProperties::new(
                    Vector::new(0.0, l),
                    POLE_MASS,
                    POLE_MASS * (2.0 * l).powi(2) / 12.0,
                ))
                .can_sleep(false),
        );
        impulse_joints.insert(rail, cart, PrismaticJointBuilder::new(Vector::X), true);
        impulse_joints.insert(cart, pole, RevoluteJointBuilder::new(), true);

        // No stabilization pass: with no contacts it only takes the joints' position-correction
        // velocity back out, and measured it made the cart-pole less faithful (3.5e-2 rad off
        // over a fall, against 5.2e-3 without) at 15% more time per step.
        let integration_parameters = IntegrationParameters {
            dt: TAU,
            num_solver_iterations: SUBSTEPS,
            num_internal_stabilization_iterations: 0,
            ..IntegrationParameters::default()
        };

        Self {
            integration_parameters,
            pipeline: PhysicsPipeline::new(),
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            bodies,
            colliders: ColliderSet::new(),
            impulse_joints,
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd_solver: CCDSolver::new(),
            cart,
            pole,
        }
    }

    /// The state `[x, x_dot, theta, theta_dot]`.
    pub(crate) fn state(&self) -> CartPoleState {
        let (cart, pole) = (&self.bodies[self.cart], &self.bodies[self.pole]);
        [
            cart.translation().x,
            cart.linvel().x,
            -pole.rotation().angle(),
            -pole.angvel(),
        ]
    }

    /// Holds `force` (N, along +x) on the cart for one env step of `TAU` seconds.
    pub(crate) fn step(&mut self, force: f32) {
        let cart = &mut self.bodies[self.cart];
        cart.reset_forces(false);
        cart.add_force(Vector::new(force, 0.0), true);
        self.pipeline.step(
            Vector::new(0.0, -GRAVITY),
            &self.integration_parameters,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd_solver,
            &(),
            &(),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joints_hold_the_pivot_on_the_cart_and_the_cart_on_the_rail() {
        let mut world = CartPolePhysics::build([0.0, 0.0, 0.05, 0.0]);
        let mut worst = (0.0f32, 0.0f32);
        for k in 0..500 {
            world.step(if k % 3 == 0 { FORCE_MAG } else { -FORCE_MAG });
            let (cart, pole) = (&world.bodies[world.cart], &world.bodies[world.pole]);
            // The pole's body origin is its pivot.
            let gap = (pole.translation() - cart.translation()).length();
            let off_rail = cart.translation().y.abs() + cart.rotation().angle().abs();
            worst = (worst.0.max(gap), worst.1.max(off_rail));
        }
        // 10 s of pushes that spin the pole over and over: the soft joints give way by < 1 mm.
        assert!(worst.0 < 1e-3 && worst.1 < 1e-6, "{worst:?}");
    }
}
