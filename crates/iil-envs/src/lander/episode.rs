//! One episode of the lander: the world, its terrain and wind, and Gymnasium's step — wind,
//! engine impulses, one physics step, observation, reward, outcome.

use rand::RngExt;
use rand_pcg::Pcg64;
use rapier2d::prelude::Vector;

use super::LanderOptions;
use super::engines::{Throttle, Wind, main_engine, side_engine};
use super::reward::{Outcome, RestClock, fuel_cost, observe, shaping};
use super::terrain::Terrain;
use super::world::{FPS, SCALE, World};

/// The bound of each component of the random force on the lander during the reset step (N).
const INITIAL_RANDOM: f32 = 1000.0;

/// The result of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Transition {
    pub obs: [f32; 8],
    pub reward: f64,
    pub outcome: Outcome,
}

/// The state of one episode.
#[derive(Clone)]
pub(super) struct Episode {
    pub world: World,
    pub terrain: Terrain,
    wind: Option<Wind>,
    prev_shaping: Option<f64>,
    pub rest: RestClock,
    /// Steps taken since the reset step.
    pub steps: usize,
    /// The last observation.
    pub obs: [f32; 8],
}

impl Episode {
    /// Gymnasium's reset on `terrain`: the lander at the top centre, a random force on it,
    /// the wind's phases, then one step with the engines off (whose observation starts the
    /// episode).
    pub fn start(terrain: Terrain, options: &LanderOptions, rng: &mut Pcg64) -> Self {
        let mut world = World::new(&terrain, options.gravity as f32);
        let force = Vector::new(
            rng.random_range(-INITIAL_RANDOM..INITIAL_RANDOM),
            rng.random_range(-INITIAL_RANDOM..INITIAL_RANDOM),
        );
        world.lander_mut().add_force(force, true);
        let wind = options.enable_wind.then(|| {
            Wind::new(
                rng.random_range(-9999..9999),
                rng.random_range(-9999..9999),
                options.wind_power,
                options.turbulence_power,
            )
        });
        let mut episode = Episode {
            world,
            terrain,
            wind,
            prev_shaping: None,
            rest: RestClock::default(),
            steps: 0,
            obs: [0.0; 8],
        };
        episode.advance(Throttle::default(), rng);
        episode.steps = 0;
        episode
    }

    /// One Gymnasium step with `throttle`.
    pub fn advance(&mut self, throttle: Throttle, rng: &mut Pcg64) -> Transition {
        let legs_touching = self.obs[6] != 0.0 || self.obs[7] != 0.0;
        if let Some(wind) = self.wind.as_mut().filter(|_| !legs_touching) {
            let (force, torque) = wind.blow();
            let lander = self.world.lander_mut();
            lander.add_force(Vector::new(force, 0.0), true);
            lander.add_torque(torque, true);
        }
        let dispersion = [(); 2].map(|_| rng.random_range(-1.0f32..1.0) / SCALE);
        let pose = self.world.lander_state();
        let mut impulses = Vec::with_capacity(2);
        if throttle.main > 0.0 {
            impulses.push(main_engine(
                pose.position,
                pose.angle,
                throttle.main,
                dispersion,
            ));
        }
        if throttle.side > 0.0 {
            impulses.push(side_engine(
                pose.position,
                pose.angle,
                throttle.side,
                throttle.direction,
                dispersion,
            ));
        }
        // As a force over the step: rapier's multibodies take forces, not velocity changes.
        for i in impulses {
            self.world
                .lander_mut()
                .add_force_at_point(i.impulse * FPS, i.point, true);
        }

        self.world.step();
        let obs = observe(
            &self.world.lander_state(),
            self.terrain.helipad_y,
            self.world.leg_contacts(),
        );
        let potential = shaping(&obs);
        let mut reward = self.prev_shaping.map_or(0.0, |prev| potential - prev);
        self.prev_shaping = Some(potential);
        reward -= fuel_cost(&throttle);
        let at_rest = self.rest.tick(&self.world.speeds());
        let outcome = Outcome::judge(self.world.body_touches_ground(), &obs, at_rest);
        if let Some(terminal) = outcome.terminal_reward() {
            reward = terminal;
        }
        self.obs = obs;
        self.steps += 1;
        Transition {
            obs,
            reward,
            outcome,
        }
    }

    /// The privileged state (names in [`super::STATE_NAMES`]).
    pub fn state(&self) -> Vec<f32> {
        let lander = self.world.lander_state();
        let legs = self.world.leg_angles();
        vec![
            lander.position.x,
            lander.position.y,
            lander.linvel.x,
            lander.linvel.y,
            lander.angle,
            lander.angvel,
            self.obs[6],
            self.obs[7],
            legs[0],
            legs[1],
            self.terrain.helipad_x1,
            self.terrain.helipad_x2,
            self.terrain.points[super::terrain::CHUNKS / 2].y,
            self.rest.seconds(),
        ]
    }
}
