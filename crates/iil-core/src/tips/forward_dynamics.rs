//! `ForwardDynamics`: the learned model f(s, a) → s' of TIPS (thesis 4.2), an MLP predicting
//! the change s' − s from normalised inputs, trained on minibatches of the `ExperienceBuffer`.
//!
//! Normalisation: inputs (s, a) and the target s' − s are standardised with the mean and
//! standard deviation of the pre-training data (a component whose deviation is below 1e-6
//! keeps scale 1); the statistics are fixed after pre-training, so that later updates keep
//! the meaning of the weights.

use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::standardise::{Normalisation, Stats, normalise, zero};
use crate::buffers::sample_indices;
use crate::checkpoint::{CheckpointReader, CheckpointWriter};
use crate::config::{AdamConfig, NetworkConfig, validate_batch};
use crate::learner::LossSum;
use crate::nn::{Activation, Adam, InferenceBuffers, Network, fit_batch};
use crate::{CoreError, ExperienceBuffer};

/// The forward dynamics model, its buffer and its training schedule (Table 4.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicsConfig {
    /// The FDM network (thesis: 16-16 CartPole, 64-64 otherwise).
    pub network: NetworkConfig,
    /// The FDM's optimiser.
    pub optimizer: AdamConfig,
    /// Experience buffer E capacity.
    pub buffer_capacity: usize,
    /// Minibatch size of FDM updates.
    pub batch_size: usize,
    /// n_dyn: random-policy transitions collected before training.
    pub pretraining_steps: usize,
    /// n_pre: minibatch updates of the pre-training fit.
    pub pretraining_iterations: usize,
    /// n_fdm: minibatch updates at each episode end.
    pub episode_iterations: usize,
    /// Observation components the model ignores: zeroed in its inputs, no change predicted
    /// (the thesis' Reacher code drops the target's coordinates, obs 4, 5, 8, 9, 10, so that
    /// the model does not depend on where the target is).
    pub ignored_components: Vec<usize>,
}

impl DynamicsConfig {
    /// An FDM of `hidden` widths with Table 4.1's E 20000 and Adam 1e-3, minibatches of
    /// `batch_size`, `pretraining_steps` random-policy transitions, 2000 pre-training updates
    /// and 100 per episode end (not in the table: our choice), no component ignored.
    pub fn new(hidden: &[usize], batch_size: usize, pretraining_steps: usize) -> Self {
        DynamicsConfig {
            network: NetworkConfig::new(hidden),
            optimizer: AdamConfig::default(),
            buffer_capacity: 20_000,
            batch_size,
            pretraining_steps,
            pretraining_iterations: 2000,
            episode_iterations: 100,
            ignored_components: Vec::new(),
        }
    }

    /// Checks sizes; errors name `field`.
    pub fn validate(&self, field: &str) -> Result<(), CoreError> {
        self.network.validate(&format!("{field}.network"))?;
        self.optimizer.validate(&format!("{field}.optimizer"))?;
        validate_batch(field, self.batch_size, self.buffer_capacity, "")?;
        if self.pretraining_steps == 0 {
            return Err(CoreError::config(
                format!("{field}.pretraining_steps"),
                "TIPS needs ≥ 1 random-policy transition",
            ));
        }
        Ok(())
    }
}

/// f(s, a) → s'.
#[derive(Clone, Debug)]
pub struct ForwardDynamics {
    net: Network,
    optimizer: Adam,
    state_dim: usize,
    action_dim: usize,
    norm: Normalisation,
    inputs: Vec<f32>,
    targets: Vec<f32>,
    grad: Vec<f32>,
    indices: Vec<usize>,
    ignored: Vec<usize>,
    /// Per output: 1, or 0 for an ignored component (no change predicted).
    keep: Vec<f32>,
    /// The normalised state of [`Self::predict_components`].
    state_input: Vec<f32>,
    /// Per predicted component of [`Self::predict_components`]: s_j, keep, mean, std.
    affine: Vec<[f32; 4]>,
    inference: InferenceBuffers,
}

impl ForwardDynamics {
    /// A fresh model for states of `state_dim` and action vectors of `action_dim` (one-hot
    /// width for discrete actions), with identity normalisation.
    pub fn new(
        state_dim: usize,
        action_dim: usize,
        cfg: &DynamicsConfig,
        rng: &mut Pcg64,
    ) -> Result<Self, CoreError> {
        let n = state_dim + action_dim;
        let net = cfg
            .network
            .build("dynamics", n, state_dim, Activation::Identity, rng)?;
        let norm = Normalisation {
            in_mean: vec![0.0; n],
            in_std: vec![1.0; n],
            out_mean: vec![0.0; state_dim],
            out_std: vec![1.0; state_dim],
        };
        if let Some(&i) = cfg.ignored_components.iter().find(|&&i| i >= state_dim) {
            return Err(CoreError::config(
                "dynamics.ignored_components",
                format!("component {i} is not in a {state_dim}-value observation"),
            ));
        }
        let (inputs, targets, grad, indices) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        Ok(ForwardDynamics {
            net,
            optimizer: cfg.optimizer.build(),
            state_dim,
            action_dim,
            norm,
            inputs,
            targets,
            grad,
            indices,
            ignored: cfg.ignored_components.clone(),
            keep: (0..state_dim)
                .map(|j| {
                    if cfg.ignored_components.contains(&j) {
                        0.0
                    } else {
                        1.0
                    }
                })
                .collect(),
            state_input: Vec::new(),
            affine: Vec::new(),
            inference: InferenceBuffers::default(),
        })
    }

    /// The network (on normalised inputs, predicting the normalised s' − s).
    pub fn network(&self) -> &Network {
        &self.net
    }

    /// The network, e.g. to set known weights.
    pub fn network_mut(&mut self) -> &mut Network {
        &mut self.net
    }

    /// `(state_dim, action_dim)`.
    pub fn dims(&self) -> (usize, usize) {
        (self.state_dim, self.action_dim)
    }

    /// Sets the normalisation from the transitions in `e` (the pre-training data).
    pub fn normalise_from(&mut self, e: &ExperienceBuffer) {
        let (n, m) = (self.state_dim, self.action_dim);
        let (mut inputs, mut deltas) = (Stats::new(n + m), Stats::new(n));
        let mut row = vec![0.0; n + m];
        let mut delta = vec![0.0; n];
        for i in 0..e.len() {
            let (s, a, s1) = e.get(i);
            row[..n].copy_from_slice(s);
            row[n..].copy_from_slice(a);
            zero(&self.ignored, &mut row[..n]);
            delta
                .iter_mut()
                .zip(s1.iter().zip(s))
                .for_each(|(d, (x1, x))| *d = x1 - x);
            zero(&self.ignored, &mut delta);
            inputs.add(&row);
            deltas.add(&delta);
        }
        (self.norm.in_mean, self.norm.in_std) = inputs.finish();
        (self.norm.out_mean, self.norm.out_std) = deltas.finish();
    }

    /// `iterations` minibatch updates of `batch` transitions from `e` (none if `e` is empty);
    /// returns the number made and their mean loss.
    pub fn train(
        &mut self,
        e: &ExperienceBuffer,
        iterations: usize,
        batch: usize,
        rng: &mut Pcg64,
    ) -> (usize, Option<f32>) {
        if e.is_empty() {
            return (0, None);
        }
        let (n, m) = (self.state_dim, self.action_dim);
        self.inputs.resize(batch * (n + m), 0.0);
        self.targets.resize(batch * n, 0.0);
        let mut loss = LossSum::default();
        for _ in 0..iterations {
            sample_indices(rng, e.len(), batch, &mut self.indices);
            for (k, &i) in self.indices.iter().enumerate() {
                let (s, a, s1) = e.get(i);
                let x = &mut self.inputs[k * (n + m)..(k + 1) * (n + m)];
                x[..n].copy_from_slice(s);
                x[n..].copy_from_slice(a);
                zero(&self.ignored, &mut x[..n]);
                normalise(x, &self.norm.in_mean, &self.norm.in_std);
                let y = &mut self.targets[k * n..(k + 1) * n];
                for ((y, (x1, x)), keep) in y.iter_mut().zip(s1.iter().zip(s)).zip(&self.keep) {
                    *y = keep * (x1 - x);
                }
                normalise(y, &self.norm.out_mean, &self.norm.out_std);
            }
            loss.add(fit_batch(
                &mut self.net,
                &mut self.optimizer,
                &self.inputs,
                &self.targets,
                batch,
            ));
        }
        (iterations, loss.mean())
    }

    /// Predicts s' for `state` and each of the `count` action vectors in `actions`
    /// (`count × action_dim`), into `out` (`count × state_dim`).
    pub fn predict(&mut self, state: &[f32], actions: &[f32], count: usize, out: &mut [f32]) {
        let (n, m) = (self.state_dim, self.action_dim);
        self.fill_inputs(state, actions, count);
        let y = self.net.forward_shared(&self.inputs, count, n);
        let (mean, std) = (&self.norm.out_mean[..n], &self.norm.out_std[..n]);
        for (out, y) in out[..count * n].chunks_exact_mut(n).zip(y.chunks_exact(n)) {
            for (j, (o, &y)) in out.iter_mut().zip(y).enumerate() {
                *o = state[j] + self.keep[j] * (mean[j] + std[j] * y);
            }
        }
        debug_assert_eq!(actions.len(), count * m);
    }

    /// Predicts the `components` of s' for `state` and each of the `count` action vectors in
    /// `actions` (`count × action_dim`), into `out` (row-major `count × components.len()`),
    /// computing only those: the values of [`Self::predict`] (the bits where the network's
    /// inference pass has them, see [`Network::infer_shared`]), in a fraction of its time.
    ///
    /// # Panics
    /// If a component is not below `state_dim`.
    pub fn predict_components(
        &mut self,
        state: &[f32],
        actions: &[f32],
        count: usize,
        components: &[usize],
        out: &mut [f32],
    ) {
        let (n, m) = (self.state_dim, self.action_dim);
        let (mean, std) = (&self.norm.in_mean, &self.norm.in_std);
        self.state_input.clear();
        self.state_input.extend_from_slice(&state[..n]);
        zero(&self.ignored, &mut self.state_input);
        normalise(&mut self.state_input, &mean[..n], &std[..n]);
        self.inputs.clear();
        self.inputs.extend_from_slice(&actions[..count * m]);
        for a in self.inputs.chunks_exact_mut(m) {
            normalise(a, &mean[n..], &std[n..]);
        }
        let y = self.net.infer_shared(
            &self.state_input,
            &self.inputs,
            count,
            components,
            &mut self.inference,
        );
        let k = components.len();
        self.affine.clear();
        self.affine.extend(components.iter().map(|&j| {
            [
                state[j],
                self.keep[j],
                self.norm.out_mean[j],
                self.norm.out_std[j],
            ]
        }));
        for (out, y) in out[..count * k]
            .chunks_exact_mut(k.max(1))
            .zip(y.chunks_exact(k.max(1)))
        {
            for ((o, &y), &[s, keep, mean, std]) in out.iter_mut().zip(y).zip(&self.affine) {
                *o = s + keep * (mean + std * y);
            }
        }
    }

    /// Predicts s' = f(state, action) into `next` from a batch of `copies` identical inputs,
    /// keeping the pass for [`Self::action_jacobian`] with `copies` row vectors.
    pub fn linearise(&mut self, state: &[f32], action: &[f32], copies: usize, next: &mut [f32]) {
        let (n, m) = (self.state_dim, self.action_dim);
        self.inputs.resize(copies * (n + m), 0.0);
        for x in self.inputs.chunks_exact_mut(n + m) {
            x[..n].copy_from_slice(state);
            zero(&self.ignored, &mut x[..n]);
            x[n..].copy_from_slice(action);
            normalise(x, &self.norm.in_mean, &self.norm.in_std);
        }
        let y = self.net.forward(&self.inputs, copies.max(1));
        for j in 0..n {
            let delta = self.norm.out_mean[j] + self.norm.out_std[j] * y[j];
            next[j] = state[j] + self.keep[j] * delta;
        }
    }

    /// After [`Self::linearise`] with `copies` = k: writes `rows · ∂s'/∂a` into `out`
    /// (`k × action_dim`) for the k row vectors `rows` (`k × state_dim`). With `rows` = J_φ
    /// this is the Jacobian of φ(f(s, a)) with respect to a.
    pub fn action_jacobian(&mut self, rows: &[f32], out: &mut [f32]) {
        let (n, m) = (self.state_dim, self.action_dim);
        let k = rows.len() / n;
        self.grad.resize(k * n, 0.0);
        for (g, (r, j)) in self.grad.iter_mut().zip(rows.iter().zip((0..n).cycle())) {
            *g = r * self.norm.out_std[j] * self.keep[j];
        }
        let dx = self.net.backward(&self.grad);
        for i in 0..k {
            for j in 0..m {
                out[i * m + j] = dx[i * (n + m) + n + j] / self.norm.in_std[n + j];
            }
        }
    }

    /// Writes the normalised inputs (state, action k) for the `count` actions; the state part,
    /// the same in every row, is normalised once.
    fn fill_inputs(&mut self, state: &[f32], actions: &[f32], count: usize) {
        let (n, m) = (self.state_dim, self.action_dim);
        self.inputs.resize(count * (n + m), 0.0);
        let (mean, std) = (&self.norm.in_mean, &self.norm.in_std);
        if count == 0 {
            return;
        }
        let (head, tail) = self.inputs.split_at_mut(n + m);
        head[..n].copy_from_slice(state);
        zero(&self.ignored, &mut head[..n]);
        normalise(&mut head[..n], &mean[..n], &std[..n]);
        let normalised_state = &head[..n];
        for (x, a) in tail
            .chunks_exact_mut(n + m)
            .zip(actions[m..].chunks_exact(m))
        {
            x[..n].copy_from_slice(normalised_state);
            x[n..].copy_from_slice(a);
            normalise(&mut x[n..], &mean[n..], &std[n..]);
        }
        head[n..].copy_from_slice(&actions[..m]);
        normalise(&mut head[n..], &mean[n..], &std[n..]);
    }

    /// Writes the network, Adam's moments and the normalisation under `prefix`.
    pub fn save(&self, w: &mut CheckpointWriter, prefix: &str) {
        w.bytes(&format!("{prefix}.network"), self.net.to_safetensors());
        w.bytes(
            &format!("{prefix}.optimizer"),
            self.optimizer.to_safetensors(),
        );
        let n = &self.norm;
        let flat: Vec<f32> = [&n.in_mean, &n.in_std, &n.out_mean, &n.out_std]
            .into_iter()
            .flatten()
            .copied()
            .collect();
        w.f32s(&format!("{prefix}.normalisation"), &flat);
    }

    /// Restores what [`Self::save`] wrote.
    pub fn load(&mut self, r: &CheckpointReader<'_>, prefix: &str) -> Result<(), CoreError> {
        let net_err = |e: crate::nn::NnError| CoreError::Network {
            name: prefix.into(),
            message: e.to_string(),
        };
        self.net
            .load_weights(r.bytes(&format!("{prefix}.network"))?)
            .map_err(net_err)?;
        self.optimizer =
            Adam::from_safetensors(r.bytes(&format!("{prefix}.optimizer"))?).map_err(net_err)?;
        self.optimizer.check_matches(&self.net).map_err(net_err)?;
        let flat = r.f32s(&format!("{prefix}.normalisation"))?;
        let (n, m) = (self.state_dim, self.action_dim);
        if flat.len() != 2 * (n + m) + 2 * n {
            return Err(CoreError::Checkpoint(format!(
                "{prefix}.normalisation has {} values, expected {}",
                flat.len(),
                2 * (n + m) + 2 * n
            )));
        }
        let (a, rest) = flat.split_at(n + m);
        let (b, rest) = rest.split_at(n + m);
        let (c, d) = rest.split_at(n);
        self.norm = Normalisation {
            in_mean: a.to_vec(),
            in_std: b.to_vec(),
            out_mean: c.to_vec(),
            out_std: d.to_vec(),
        };
        Ok(())
    }
}
