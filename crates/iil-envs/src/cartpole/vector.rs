//! N cart-poles in one rapier world, stepped together: the cart-pole's [`VecEnv`].
//!
//! A cart-pole step is almost all rapier's fixed cost of a world step (its staged solver's
//! set-up and stage synchronisation, not the joint's arithmetic): measured with callgrind,
//! one cart-pole costs about 21k instructions a step alone and 8k each when 8 share a world.
//! The carts share nothing but the world, so each runs bit for bit as a single
//! [`CartPole`](super::CartPole) would (the tests check it, resets included).

use super::physics::CartPolePhysics;
use super::{CartPole, CartPoleOptions, Episode, VERSIONS, force};
use crate::registry::parse;
use crate::vector::{ObsRows, StepRows, VecEnv, check_actions};
use crate::{Action, EnvError, EnvSpec, Image, Options, episode_options};

/// `CartPole-v0` or `CartPole-v1`, `n` times, in one world, with next-step autoreset.
pub struct CartPoleVec {
    spec: EnvSpec,
    options: CartPoleOptions,
    physics: CartPolePhysics,
    episodes: Vec<Episode>,
    /// The cart's episode ended at the last step: the next step resets it.
    autoreset: Vec<bool>,
    /// Scratch: this step's push on each cart.
    forces: Vec<f32>,
}

impl CartPoleVec {
    /// `n` cart-poles `id` with `options`, or `None` if `id` is not a cart-pole id.
    pub(crate) fn of_id(id: &str, n: usize, options: &Options) -> Option<Result<Self, EnvError>> {
        let &(id, ..) = VERSIONS.iter().find(|v| v.0 == id)?;
        Some(parse::<CartPole>(id, options).map(|(spec, options)| Self::new(spec, options, n)))
    }

    fn new(spec: EnvSpec, options: CartPoleOptions, n: usize) -> Self {
        Self {
            spec,
            options,
            physics: CartPolePhysics::build_many(&vec![[0.0; 4]; n]),
            episodes: vec![Episode::new(); n],
            autoreset: vec![false; n],
            forces: vec![0.0; n],
        }
    }

    /// The episodes of the next `n` resets of `single` ([`Env::next_episodes`]): cart i gets
    /// the single env's stream as it stands after i + 1 resets, so it starts where that
    /// reset would, and a cart's steps draw nothing.
    ///
    /// [`Env::next_episodes`]: crate::Env::next_episodes
    pub(super) fn next_episodes(
        single: &CartPole,
        n: usize,
        seed: Option<u64>,
        mut obs: ObsRows<'_>,
    ) -> Result<Self, EnvError> {
        let start = single.options.start(single.spec.id)?;
        let mut vector = Self::new(single.spec.clone(), single.options.clone(), n);
        let mut stream = single.episode.clone();
        for i in 0..n {
            let state = stream.begin(if i == 0 { seed } else { None }, start);
            vector.episodes[i] = stream.clone();
            vector.physics.restart_cart(i, state);
            vector.observe(i, &mut obs);
        }
        Ok(vector)
    }

    /// Writes cart `i`'s state as observation row `i`.
    fn observe(&self, i: usize, obs: &mut ObsRows<'_>) {
        obs.vector_row(i, 4)
            .expect("cart-pole observations are vectors")
            .copy_from_slice(&self.episodes[i].state);
    }
}

impl VecEnv for CartPoleVec {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn num_envs(&self) -> usize {
        self.physics.len()
    }

    fn reset(
        &mut self,
        seeds: &[Option<u64>],
        options: Option<&Options>,
        mut obs: ObsRows<'_>,
    ) -> Result<(), EnvError> {
        assert_eq!(seeds.len(), self.num_envs(), "one seed per env");
        let start = episode_options(self.spec.id, &self.options, options)?.start(self.spec.id)?;
        for (i, seed) in seeds.iter().enumerate() {
            let state = self.episodes[i].begin(*seed, start);
            self.physics.restart_cart(i, state);
            self.observe(i, &mut obs);
        }
        self.autoreset.fill(false);
        Ok(())
    }

    fn step(&mut self, actions: &[Action], mut out: StepRows<'_>) -> Result<(), EnvError> {
        check_actions(&self.spec, actions, self.num_envs())?;
        for (i, action) in actions.iter().enumerate() {
            // A cart about to be reset rides the world step unpushed; the reset then puts
            // every part of its state back, as a single env's reset does.
            self.forces[i] = if self.autoreset[i] {
                0.0
            } else {
                force(action)
            };
        }
        self.physics.step_all(&self.forces);
        let start = self.options.start(self.spec.id)?;
        for i in 0..self.num_envs() {
            out.info[i].clear();
            if self.autoreset[i] {
                let state = self.episodes[i].begin(None, start);
                self.physics.restart_cart(i, state);
                (out.rewards[i], out.terminated[i], out.truncated[i]) = (0.0, false, false);
                self.autoreset[i] = false;
            } else {
                let (terminated, truncated) =
                    self.episodes[i].advance(self.physics.state_of(i), &self.spec);
                (out.rewards[i], out.terminated[i], out.truncated[i]) =
                    (1.0, terminated, truncated);
                self.autoreset[i] = terminated || truncated;
            }
            self.observe(i, &mut out.obs);
        }
        Ok(())
    }

    fn render(&mut self) -> Vec<Option<Image>> {
        let (width, height) = super::FRAME_SIZE;
        let draw = |e: &Episode| Some(super::scene::scene(&e.state).raster(width, height));
        self.episodes.iter().map(draw).collect()
    }

    fn state(&self, i: usize) -> Vec<f32> {
        self.episodes[i].state.to_vec()
    }
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64;

    use super::*;
    use crate::{Env, Observation, make, make_vec};

    /// One env's step: observation, reward, terminated, truncated.
    type Row = (Vec<f32>, f64, bool, bool);

    /// `n` single envs `id`, stepped with Gymnasium's next-step autoreset by hand.
    struct Singles {
        envs: Vec<Box<dyn Env>>,
        ended: Vec<bool>,
    }

    impl Singles {
        fn step(&mut self, actions: &[Action]) -> Vec<Row> {
            let mut rows = Vec::new();
            for ((env, ended), action) in self.envs.iter_mut().zip(&mut self.ended).zip(actions) {
                if *ended {
                    let Observation::Vector(obs) = env.reset(None, None).unwrap() else {
                        unreachable!("cart-pole observations are vectors")
                    };
                    rows.push((obs, 0.0, false, false));
                    *ended = false;
                    continue;
                }
                let step = env.step(action).unwrap();
                *ended = step.done();
                let Observation::Vector(obs) = step.obs else {
                    unreachable!("cart-pole observations are vectors")
                };
                rows.push((obs, step.reward, step.terminated, step.truncated));
            }
            rows
        }
    }

    #[test]
    fn each_cart_of_the_shared_world_runs_bit_for_bit_as_a_single_env() {
        let (id, n) = ("CartPole-v1", 5);
        let options = serde_json::json!({"init_range": 0.15});
        let options = options.as_object().unwrap();
        let mut vector = make_vec(id, n, options).unwrap();
        let mut singles = Singles {
            envs: (0..n).map(|_| make(id, options).unwrap()).collect(),
            ended: vec![false; n],
        };
        let seeds: Vec<Option<u64>> = (0..n as u64).map(|i| Some(40 + i)).collect();
        let mut obs = vec![0.0f32; n * 4];
        vector
            .reset(&seeds, None, ObsRows::Vector(&mut obs))
            .unwrap();
        for (i, env) in singles.envs.iter_mut().enumerate() {
            let Observation::Vector(first) = env.reset(seeds[i], None).unwrap() else {
                unreachable!()
            };
            assert_eq!(first, obs[i * 4..(i + 1) * 4]);
        }
        let mut rng = Pcg64::seed_from_u64(9);
        let mut resets = 0;
        for k in 0..3000 {
            let actions: Vec<Action> = (0..n)
                .map(|_| Action::Discrete(usize::from(rng.random::<bool>())))
                .collect();
            let rows = step_rows(vector.as_mut(), &actions).unwrap();
            let Rows {
                obs,
                rewards,
                terminated,
                truncated,
            } = &rows;
            for (i, want) in singles.step(&actions).into_iter().enumerate() {
                let got = (
                    obs[i * 4..(i + 1) * 4].to_vec(),
                    rewards[i],
                    terminated[i],
                    truncated[i],
                );
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got.0), bits(&want.0), "step {k}, cart {i}");
                assert_eq!(
                    (got.1, got.2, got.3),
                    (want.1, want.2, want.3),
                    "step {k}, cart {i}"
                );
                resets += usize::from(want.2 || want.3);
            }
        }
        assert!(resets > 100, "{resets} episodes ended");
    }

    /// The rows of one vector step (without the info).
    struct Rows {
        obs: Vec<f32>,
        rewards: Vec<f64>,
        terminated: Vec<bool>,
        truncated: Vec<bool>,
    }

    /// One step of `vector` with `actions`: its rows, or the error.
    fn step_rows(vector: &mut dyn VecEnv, actions: &[Action]) -> Result<Rows, EnvError> {
        let n = vector.num_envs();
        let mut rows = Rows {
            obs: vec![0.0; n * 4],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
        };
        let mut info = vec![Vec::new(); n];
        vector.step(
            actions,
            StepRows {
                obs: ObsRows::Vector(&mut rows.obs),
                rewards: &mut rows.rewards,
                terminated: &mut rows.terminated,
                truncated: &mut rows.truncated,
                info: &mut info,
            },
        )?;
        Ok(rows)
    }

    /// One step of `vector` with `actions`: the observations, or the error.
    fn step_obs(vector: &mut dyn VecEnv, actions: &[Action]) -> Result<Vec<f32>, EnvError> {
        step_rows(vector, actions).map(|rows| rows.obs)
    }

    #[test]
    fn a_bad_action_moves_no_cart() {
        let [mut vector, mut twin] =
            [(); 2].map(|()| make_vec("CartPole-v0", 2, &Options::new()).unwrap());
        for v in [&mut vector, &mut twin] {
            let mut obs = vec![0.0f32; 8];
            v.reset(&[Some(1), Some(2)], None, ObsRows::Vector(&mut obs))
                .unwrap();
        }
        let error =
            step_obs(vector.as_mut(), &[Action::Discrete(1), Action::Discrete(2)]).unwrap_err();
        assert!(error.to_string().contains("index out of range"), "{error}");
        let good = [Action::Discrete(1), Action::Discrete(0)];
        assert_eq!(
            step_obs(vector.as_mut(), &good).unwrap(),
            step_obs(twin.as_mut(), &good).unwrap()
        );
    }

    /// A policy whose pushes depend on the state and the step, so that episodes end at
    /// different steps (some fall, some last).
    fn wobbly(obs: &[f32], step: usize) -> Action {
        Action::Discrete(usize::from(
            (obs[2] + 0.3 * obs[3] > 0.0) != (step % 11 == 3),
        ))
    }

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn the_next_episodes_side_by_side_are_the_next_serial_episodes_bit_for_bit() {
        let options = serde_json::json!({"init_range": 0.2});
        let options = options.as_object().unwrap();
        for (id, seed) in [("CartPole-v0", None), ("CartPole-v1", Some(5))] {
            let mut single = make(id, options).unwrap();
            // Mid-episode, as the env is when a training episode has just ended.
            single.reset(Some(11), None).unwrap();
            for k in 0..7 {
                single.step(&wobbly(&single.state(), k)).unwrap();
            }
            let n = 6;
            let mut obs = vec![0.0f32; n * 4];
            let mut vector = single
                .next_episodes(n, seed, ObsRows::Vector(&mut obs))
                .expect("cart-poles run side by side")
                .unwrap();
            let mut lengths = Vec::new();
            // Cart i against the (i+1)-th reset of the single env, one episode after another.
            let mut steps = vec![0; n];
            let mut done = vec![false; n];
            let mut serial: Vec<Vec<Row>> = Vec::new();
            for i in 0..n {
                let first = single
                    .reset(if i == 0 { seed } else { None }, None)
                    .unwrap();
                let Observation::Vector(first) = first else {
                    unreachable!()
                };
                assert_eq!(
                    bits(&first),
                    bits(&obs[i * 4..(i + 1) * 4]),
                    "{id} start {i}"
                );
                let mut episode = Vec::new();
                let mut k = 0;
                loop {
                    let step = single.step(&wobbly(&single.state(), k)).unwrap();
                    let Observation::Vector(o) = step.obs.clone() else {
                        unreachable!()
                    };
                    episode.push((o, step.reward, step.terminated, step.truncated));
                    k += 1;
                    if step.done() {
                        break;
                    }
                }
                lengths.push(k);
                serial.push(episode);
            }
            while done.iter().any(|d| !d) {
                let actions: Vec<Action> =
                    (0..n).map(|i| wobbly(&vector.state(i), steps[i])).collect();
                let rows = step_rows(vector.as_mut(), &actions).unwrap();
                for i in 0..n {
                    if done[i] {
                        continue;
                    }
                    let (o, reward, terminated, truncated) = &serial[i][steps[i]];
                    let got = &rows.obs[i * 4..(i + 1) * 4];
                    assert_eq!(bits(got), bits(o), "{id} episode {i} step {}", steps[i]);
                    assert_eq!(
                        (rows.rewards[i], rows.terminated[i], rows.truncated[i]),
                        (*reward, *terminated, *truncated),
                        "{id} episode {i} step {}",
                        steps[i]
                    );
                    steps[i] += 1;
                    done[i] = *terminated || *truncated;
                }
            }
            assert_eq!(steps, lengths);
            lengths.sort_unstable();
            assert!(
                lengths[0] < lengths[n - 1],
                "{id}: every episode ran {lengths:?} steps"
            );
        }
    }

    #[test]
    fn only_cart_pole_ids_share_a_world() {
        assert!(CartPoleVec::of_id("Reacher-v5", 2, &Options::new()).is_none());
        assert!(CartPoleVec::of_id("CartPole-v1", 2, &Options::new()).is_some());
    }
}
