//! `PolicyLearner`: the policy, its optimiser and its demo buffer, and the updates Tables 3.1
//! and 4.1 share — immediate updates on a new pair, minibatch updates from the buffer, the
//! every-b-steps update; minibatch images randomly shifted when `augment_shift` says so, and
//! minibatches balanced over the pairs' groups when `balance_groups` does; evaluation on a
//! moving average of the weights when `average_decay` is set.
//! D-COACH, TIPS and HG-DAgger each own one.

use rand::SeedableRng;
use rand_pcg::Pcg64;

use crate::augment::random_shift_batch;
use crate::checkpoint::{CheckpointReader, CheckpointWriter};
use crate::config::LearnerConfig;
use crate::nn::{Adam, fit_batch};
use crate::{Action, ActionSpace, CoreError, DemoBuffer, Mode, Policy, Updates};

/// π, its Adam state and D, with preallocated minibatch buffers.
#[derive(Clone, Debug)]
pub struct PolicyLearner {
    cfg: LearnerConfig,
    policy: Policy,
    optimizer: Adam,
    demos: DemoBuffer,
    batch_states: Vec<f32>,
    batch_labels: Vec<f32>,
    label: Vec<f32>,
    /// One image, for the random shift of minibatch images.
    shift_scratch: Vec<f32>,
    /// The group of the pairs learned from now on ([`PolicyLearner::set_group`]).
    group: u16,
    /// The moving average of π's weights that `Mode::Eval` acts with (`average_decay`).
    averaged: Option<Policy>,
}

impl PolicyLearner {
    /// A fresh policy for `obs_dim` observations in `space`, initialised from `rng`.
    /// `cfg` must have been validated.
    pub fn new(
        obs_dim: usize,
        space: ActionSpace,
        cfg: &LearnerConfig,
        rng: &mut Pcg64,
    ) -> Result<Self, CoreError> {
        let outputs = space.policy_outputs();
        let policy = Policy::new(obs_dim, space, &cfg.policy, rng)?;
        Ok(PolicyLearner {
            averaged: cfg.average_decay.map(|_| policy.clone()),
            policy,
            optimizer: cfg.optimizer.build(),
            demos: DemoBuffer::new(obs_dim, outputs, cfg.buffer_capacity),
            batch_states: vec![0.0; cfg.batch_size * obs_dim],
            batch_labels: vec![0.0; cfg.batch_size * outputs],
            label: vec![0.0; outputs],
            shift_scratch: Vec::new(),
            group: 0,
            cfg: cfg.clone(),
        })
    }

    /// An agent's start: its one PRNG seeded from `seed` and a fresh learner drawn from it
    /// (`space` and `cfg` validated).
    pub(crate) fn seeded(
        obs_dim: usize,
        space: &ActionSpace,
        cfg: &LearnerConfig,
        seed: u64,
    ) -> Result<(Self, Pcg64), CoreError> {
        let mut rng = Pcg64::seed_from_u64(seed);
        let learner = PolicyLearner::new(obs_dim, space.clone(), cfg, &mut rng)?;
        Ok((learner, rng))
    }

    /// The policy.
    pub fn policy(&self) -> &Policy {
        &self.policy
    }

    /// The demo buffer D.
    pub fn demos(&self) -> &DemoBuffer {
        &self.demos
    }

    /// The action to execute: π(o) in `Mode::Eval`, sampled per the exploration config in
    /// `Mode::Train`, uniformly random in `Mode::Random`.
    pub fn act(&mut self, obs: &[f32], mode: Mode, rng: &mut Pcg64) -> Result<Action, CoreError> {
        match mode {
            Mode::Random => Ok(self.policy.space().sample(rng)),
            Mode::Eval => self.averaged.as_mut().unwrap_or(&mut self.policy).mean(obs),
            Mode::Train => {
                let mean = self.policy.mean(obs)?;
                Ok(self.cfg.exploration.apply(mean, self.policy.space(), rng))
            }
        }
    }

    /// Learns the pair (o, label): `immediate_updates` updates on it and `batch_updates`
    /// minibatch updates from D (when D holds ≥ N pairs), appending it to D where `append`
    /// says (the two tables differ).
    pub fn learn(
        &mut self,
        obs: &[f32],
        label: &Action,
        append: Append,
        rng: &mut Pcg64,
    ) -> Result<Updates, CoreError> {
        self.set_label(obs, label)?;
        if append == Append::BeforeUpdates {
            self.demos.push(obs, &self.label, self.group);
        }
        let mut loss = LossSum::default();
        for _ in 0..self.cfg.immediate_updates {
            loss.add(fit_batch(
                self.policy.network_mut(),
                &mut self.optimizer,
                obs,
                &self.label,
                1,
            ));
            self.update_average();
        }
        let immediate = self.cfg.immediate_updates;
        let batch = self.batch_updates(self.feedback_batch_updates(), rng, &mut loss);
        if append == Append::AfterUpdates {
            self.demos.push(obs, &self.label, self.group);
        }
        Ok(Updates {
            immediate,
            batch,
            policy_loss: loss.mean(),
            ..Updates::default()
        })
    }

    /// The minibatch updates after a feedback: `batch_updates`, halved every
    /// `batch_updates_half_life` pairs in D (at least one) when that is set.
    pub fn feedback_batch_updates(&self) -> usize {
        let n = self.cfg.batch_updates;
        match self.cfg.batch_updates_half_life {
            None => n,
            Some(h) => {
                let halvings = self.demos.len() as f64 / h as f64;
                ((n as f64 * 0.5f64.powf(halvings)).round() as usize).clamp(n.min(1), n)
            }
        }
    }

    /// The group of the pairs learned or stored from now on (the loop: the episode's target
    /// position); what `balance_groups` balances minibatches over.
    pub fn set_group(&mut self, group: u16) {
        self.group = group;
    }

    /// Appends (o, label) to D without updating (HG-DAgger's aggregation).
    pub fn store(&mut self, obs: &[f32], label: &Action) -> Result<(), CoreError> {
        self.set_label(obs, label)?;
        self.demos.push(obs, &self.label, self.group);
        Ok(())
    }

    /// Checks `obs` and writes the network target of `label` into `self.label`.
    fn set_label(&mut self, obs: &[f32], label: &Action) -> Result<(), CoreError> {
        if obs.len() != self.policy.obs_dim() {
            return Err(CoreError::shape(
                "observation",
                self.policy.obs_dim(),
                obs.len(),
            ));
        }
        self.policy.target(label, &mut self.label)
    }

    /// The every-b-steps update (Table 3.1 lines 13–14): `interval_updates` minibatch updates
    /// when `t mod b == 0` and D holds ≥ N pairs.
    pub fn interval_update(&mut self, t: u64, rng: &mut Pcg64) -> Updates {
        if !t.is_multiple_of(self.cfg.update_interval as u64) {
            return Updates::default();
        }
        self.fit(self.cfg.interval_updates, rng)
    }

    /// `n` minibatch updates from D (none while D holds fewer than N pairs).
    pub fn fit(&mut self, n: usize, rng: &mut Pcg64) -> Updates {
        let mut loss = LossSum::default();
        let batch = self.batch_updates(n, rng, &mut loss);
        Updates {
            batch,
            policy_loss: loss.mean(),
            ..Updates::default()
        }
    }

    fn batch_updates(&mut self, n: usize, rng: &mut Pcg64, loss: &mut LossSum) -> usize {
        let size = self.cfg.batch_size;
        if self.demos.len() < size {
            return 0;
        }
        for _ in 0..n {
            let (states, labels) = (&mut self.batch_states, &mut self.batch_labels);
            if self.cfg.balance_groups {
                self.demos.sample_balanced_into(rng, size, states, labels);
            } else {
                self.demos.sample_into(rng, size, states, labels);
            }
            if let Some(image) = &self.cfg.policy.image {
                random_shift_batch(
                    &mut self.batch_states,
                    image.shape(),
                    self.cfg.augment_shift,
                    rng,
                    &mut self.shift_scratch,
                );
            }
            let l = fit_batch(
                self.policy.network_mut(),
                &mut self.optimizer,
                &self.batch_states,
                &self.batch_labels,
                size,
            );
            loss.add(l);
            self.update_average();
        }
        n
    }

    /// After an update: the moving average takes its step towards π.
    fn update_average(&mut self) {
        if let (Some(averaged), Some(decay)) = (&mut self.averaged, self.cfg.average_decay) {
            averaged
                .network_mut()
                .blend_towards(self.policy.network(), decay);
        }
    }

    /// Writes π, Adam's moments and D under `prefix`.
    pub fn save(&self, w: &mut CheckpointWriter, prefix: &str) {
        w.bytes(
            &format!("{prefix}.network"),
            self.policy.network().to_safetensors(),
        );
        w.bytes(
            &format!("{prefix}.optimizer"),
            self.optimizer.to_safetensors(),
        );
        let (states, labels) = self.demos.to_flat();
        w.f32s(&format!("{prefix}.demos.states"), &states);
        w.f32s(&format!("{prefix}.demos.labels"), &labels);
        if let Some(averaged) = &self.averaged {
            w.bytes(
                &format!("{prefix}.averaged"),
                averaged.network().to_safetensors(),
            );
        }
        // Only when they matter, so that other checkpoints stay the bytes they were.
        if self.cfg.balance_groups {
            w.f32s(
                &format!("{prefix}.demos.groups"),
                &self.demos.groups_to_flat(),
            );
            w.f32s(&format!("{prefix}.group"), &[f32::from(self.group)]);
        }
    }

    /// Restores what [`Self::save`] wrote.
    pub fn load(&mut self, r: &CheckpointReader<'_>, prefix: &str) -> Result<(), CoreError> {
        let net_err = |e: crate::nn::NnError| CoreError::Network {
            name: prefix.into(),
            message: e.to_string(),
        };
        self.policy
            .network_mut()
            .load_weights(r.bytes(&format!("{prefix}.network"))?)
            .map_err(net_err)?;
        if let Some(averaged) = &mut self.averaged {
            averaged
                .network_mut()
                .load_weights(r.bytes(&format!("{prefix}.averaged"))?)
                .map_err(net_err)?;
        }
        self.optimizer =
            Adam::from_safetensors(r.bytes(&format!("{prefix}.optimizer"))?).map_err(net_err)?;
        self.optimizer
            .check_matches(self.policy.network())
            .map_err(net_err)?;
        let states = r.f32s(&format!("{prefix}.demos.states"))?;
        let labels = r.f32s(&format!("{prefix}.demos.labels"))?;
        let (sw, lw) = self.demos.widths();
        if states.len() % sw != 0
            || labels.len() % lw != 0
            || states.len() / sw != labels.len() / lw
        {
            return Err(CoreError::Checkpoint(format!(
                "{prefix}.demos: {} state and {} label values do not pair up",
                states.len(),
                labels.len()
            )));
        }
        let groups = if self.cfg.balance_groups {
            let groups = r.f32s(&format!("{prefix}.demos.groups"))?;
            if groups.len() != states.len() / sw {
                return Err(CoreError::Checkpoint(format!(
                    "{prefix}.demos.groups: {} groups for {} pairs",
                    groups.len(),
                    states.len() / sw
                )));
            }
            let group = r.f32s(&format!("{prefix}.group"))?;
            self.group = group.first().map_or(0, |&g| g as u16);
            Some(groups)
        } else {
            None
        };
        self.demos = DemoBuffer::new(sw, lw, self.cfg.buffer_capacity);
        self.demos.extend_flat(&states, &labels, groups.as_deref());
        Ok(())
    }
}

/// When a new pair joins the demo buffer relative to the updates made on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Append {
    /// After the immediate and batch updates (D-COACH, Table 3.1 lines 10–12).
    AfterUpdates,
    /// Before them, so a minibatch may contain it (TIPS, Table 4.1 lines 9–11).
    BeforeUpdates,
}

/// A running sum of losses, for the mean reported in [`Updates`].
#[derive(Default)]
pub(crate) struct LossSum {
    sum: f32,
    n: usize,
}

impl LossSum {
    pub(crate) fn add(&mut self, loss: f32) {
        self.sum += loss;
        self.n += 1;
    }

    pub(crate) fn mean(&self) -> Option<f32> {
        (self.n > 0).then(|| self.sum / self.n as f32)
    }
}
