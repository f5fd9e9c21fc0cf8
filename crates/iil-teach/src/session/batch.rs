//! The episodes of the mean policy — an evaluation's, the test phase's — run as a batch.
//!
//! Neither phase teaches or learns, so its episodes depend on nothing but the policy and
//! where the env starts them. Where the env can run its next episodes side by side bit for
//! bit ([`Env::next_episodes`]: the cart-poles, all in one rapier world, whose fixed cost per
//! world step is then paid once per tick instead of once per episode step), they are computed
//! as one batch — every tick one world step for all the episodes still running — and then
//! told to the observers one episode after another, step by step, as the serial loop tells
//! them: the same events in the same order at the same log times, the env reset at each
//! episode's start as there (so its stream goes on as it would), every request acted on at
//! the step it comes. An evaluation is one batch; the test phase, whose episodes the caller
//! asks for one at a time, computes up to [`TEST_BATCH`] of them ahead and replays one per
//! call, dropping the rest should another phase's episode come first. A run's log is byte for
//! byte the same either way (`tests/batched_eval.rs`).
//!
//! [`Env::next_episodes`]: iil_envs::Env::next_episodes

use std::collections::VecDeque;

use iil_core::{Action, Mode};
use iil_envs::{ObsRows, Observation, Space, Step as StepResult, StepRows, VecEnv};

use super::{Session, mean};
use crate::contract::{Record, RunError, SessionEvent};
use crate::convert::to_env_action;
use crate::records::{EpisodeSummary, EvaluationSummary, Phase};

/// The test episodes computed ahead at most. The more carts share a world step the less each
/// costs (a CartPole-v0 run with 3000 test episodes took 1.44 s of CPU with 16, 1.41 s with
/// 32, 1.29 s with 64 and 128), while the steps held grow (64 × 500 cart-pole steps are a few
/// megabytes) and so do those thrown away when the run stops early.
pub(super) const TEST_BATCH: usize = 64;

/// One step of a batched episode: what the serial loop would have seen.
struct Recorded {
    state: Vec<f32>,
    proposed: Action,
    step: StepResult,
}

/// A batched episode: its first observation and its steps.
pub(super) struct Ahead {
    start: Vec<f32>,
    steps: Vec<Recorded>,
}

impl<R: Record> Session<R> {
    /// Runs the evaluation and test episodes one after another instead of as batches (the
    /// serial path, which the batches reproduce: kept for the side-by-side benchmark and the
    /// tests that compare the two).
    pub fn evaluate_serially(&mut self) {
        self.serial_evaluation = true;
    }

    pub(super) fn evaluate(&mut self, after_episode: u64) -> Result<EvaluationSummary, RunError> {
        // Its resets move the env's stream past where test episodes computed ahead start.
        self.test_ahead.clear();
        let mut returns = Vec::with_capacity(self.run.eval_episodes);
        let mut batch = self.batch(Phase::Eval, self.run.eval_episodes)?;
        for _ in 0..self.run.eval_episodes {
            if self.pending.stop {
                break;
            }
            let summary = match batch.pop_front() {
                Some(ahead) => self.replay(Phase::Eval, ahead, &mut batch)?,
                None => self.episode(Phase::Eval, None)?.0,
            };
            returns.push(summary.episode_return);
        }
        let mean = mean(&returns).unwrap_or(f64::NAN);
        let evaluation = EvaluationSummary {
            run: self.run.name.clone(),
            after_episode,
            solved: mean >= self.summary.threshold,
            returns,
            mean,
        };
        self.notify(SessionEvent::Evaluation(&evaluation))?;
        Ok(evaluation)
    }

    /// One test episode: the next one computed ahead, else (a batch of) the next ones
    /// computed now, else the env's.
    pub(super) fn next_test_episode(&mut self) -> Result<EpisodeSummary, RunError> {
        if self.test_ahead.is_empty() {
            let left = self
                .run
                .test_episodes
                .saturating_sub(self.test_episodes_started() as usize);
            self.test_ahead = self.batch(Phase::Test, left.min(TEST_BATCH))?;
        }
        match self.test_ahead.pop_front() {
            Some(ahead) => {
                let mut rest = std::mem::take(&mut self.test_ahead);
                let summary = self.replay(Phase::Test, ahead, &mut rest)?;
                self.test_ahead = rest;
                Ok(summary)
            }
            None => Ok(self.episode(Phase::Test, None)?.0),
        }
    }

    /// The next `n` episodes of `phase` computed side by side, or none where they run one
    /// after another: fewer than two, the env cannot batch them, the loop is paced by the
    /// realtime clock (a person may watch, whose scenes the batch does not draw), or it was
    /// asked to ([`Session::evaluate_serially`]).
    fn batch(&mut self, phase: Phase, n: usize) -> Result<VecDeque<Ahead>, RunError> {
        let spec = self.env.spec();
        let dim = spec.observation_space.flat_dim();
        if n < 2
            || self.serial_evaluation
            || self.ticker.is_some()
            || self.pending.stop
            || matches!(spec.observation_space, Space::Image { .. })
            || self.wants_scene(phase)
        {
            return Ok(VecDeque::new());
        }
        let mut obs = vec![0.0f32; n * dim];
        let Some(vector) = self
            .env
            .next_episodes(n, self.next_seed, ObsRows::Vector(&mut obs))
        else {
            return Ok(VecDeque::new());
        };
        let mut vector = vector?;
        let starts: Vec<Vec<f32>> = obs.chunks(dim).map(<[f32]>::to_vec).collect();
        let episodes = self.run_batch(Self::mode(phase), vector.as_mut(), obs, dim)?;
        Ok(starts
            .into_iter()
            .zip(episodes)
            .map(|(start, steps)| Ahead { start, steps })
            .collect())
    }

    /// Steps every episode of `vector` (first observations `obs`, rows of `dim`) with the
    /// agent's actions in `mode` (the mean policy: the agent does not change, whatever order
    /// it is asked in) until each has ended; returns each episode's steps.
    fn run_batch(
        &mut self,
        mode: Mode,
        vector: &mut dyn VecEnv,
        mut obs: Vec<f32>,
        dim: usize,
    ) -> Result<Vec<Vec<Recorded>>, RunError> {
        let n = vector.num_envs();
        let mut episodes: Vec<Vec<Recorded>> = (0..n).map(|_| Vec::new()).collect();
        let mut running = vec![true; n];
        let mut actions = Vec::with_capacity(n);
        let mut proposed = Vec::with_capacity(n);
        let mut next = vec![0.0f32; obs.len()];
        let (mut rewards, mut terminated, mut truncated) =
            (vec![0.0; n], vec![false; n], vec![false; n]);
        let mut info = vec![Vec::new(); n];
        while running.contains(&true) {
            proposed.clear();
            for (i, row) in obs.chunks(dim).enumerate() {
                if !running[i] {
                    // An ended episode's env rides along on its last action (the vector
                    // resets it), its steps unused.
                    proposed.push(None);
                    continue;
                }
                let action = self.agent.act(row, mode)?;
                // Every episode runs at the first tick, which fills the actions in order.
                match actions.get_mut(i) {
                    Some(slot) => *slot = to_env_action(&action),
                    None => actions.push(to_env_action(&action)),
                }
                proposed.push(Some((vector.state(i), action)));
            }
            vector.step(
                &actions,
                StepRows {
                    obs: ObsRows::Vector(&mut next),
                    rewards: &mut rewards,
                    terminated: &mut terminated,
                    truncated: &mut truncated,
                    info: &mut info,
                },
            )?;
            for (i, shown) in proposed.drain(..).enumerate() {
                let Some((state, proposed)) = shown else {
                    continue;
                };
                let step = StepResult {
                    obs: Observation::Vector(next[i * dim..(i + 1) * dim].to_vec()),
                    reward: rewards[i],
                    terminated: terminated[i],
                    truncated: truncated[i],
                    info: std::mem::take(&mut info[i]),
                };
                running[i] = !step.done();
                episodes[i].push(Recorded {
                    state,
                    proposed,
                    step,
                });
            }
            std::mem::swap(&mut obs, &mut next);
        }
        Ok(episodes)
    }

    /// Tells the batched episode `ahead` of `phase` to the observers as the serial loop would
    /// run it; returns its summary. Should someone start drawing the phase's scenes meanwhile
    /// (a client watching it), the env is brought to the step reached (the episode's actions
    /// so far, executed), the episode goes on serially and the batch's other episodes `rest`
    /// are dropped.
    fn replay(
        &mut self,
        phase: Phase,
        ahead: Ahead,
        rest: &mut VecDeque<Ahead>,
    ) -> Result<EpisodeSummary, RunError> {
        let Ahead { start, steps } = ahead;
        let mut done: Vec<iil_envs::Action> = Vec::new();
        let mut steps = steps.into_iter();
        let mut serial = false;
        let (summary, _) = self.episode_of(phase, None, |session, episode| {
            if !serial && session.wants_scene(phase) {
                for action in &done {
                    session.env.step(action)?;
                }
                serial = true;
            }
            if serial {
                return session.step(episode);
            }
            if episode.summary.length == 0 {
                assert!(
                    bits(&episode.obs) == bits(&start),
                    "a batched episode starts at {start:?}, the env at {:?}",
                    episode.obs
                );
            }
            let Recorded {
                state,
                proposed,
                step,
            } = steps.next().expect("a batched episode's last step ends it");
            done.push(to_env_action(&proposed));
            session.replay_step(episode, state, &proposed, step)
        })?;
        if serial {
            rest.clear();
        }
        Ok(summary)
    }
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}
