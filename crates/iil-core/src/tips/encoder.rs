//! `ActionEncoder` (thesis 4.1): maps s_des to the action whose predicted next state is
//! closest to it under the `InternalCost`. The thesis' encoder evaluates a set of candidate
//! actions through the forward dynamics model and takes the minimum ([`SamplingEncoder`]);
//! [`super::QpEncoder`] solves the linearised problem exactly.

use rand::RngExt;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::{ForwardDynamics, StateFeatures, internal_cost};
use crate::{Action, ActionSpace, CoreError};

/// What an encoder is asked: the state, the desired features, the policy's action there.
#[derive(Clone, Copy, Debug)]
pub struct EncodeRequest<'a> {
    /// s_t.
    pub state: &'a [f32],
    /// s_des per feature of φ (`None`: not corrected).
    pub desired: &'a [Option<f32>],
    /// The action the policy proposed (the QP's linearisation point).
    pub proposed: &'a Action,
    /// The action space.
    pub space: &'a ActionSpace,
}

/// The encoded action a_des and its internal cost under the model.
#[derive(Clone, Debug, PartialEq)]
pub struct Encoded {
    /// a_des.
    pub action: Action,
    /// Its internal cost under the model.
    pub cost: f32,
}

/// Maps a desired state to an action with the forward dynamics model.
pub trait ActionEncoder: Send {
    /// a_des = argmin_a cost(φ(f(s, a)), s_des) over this encoder's search.
    fn encode(
        &mut self,
        request: EncodeRequest<'_>,
        dynamics: &mut ForwardDynamics,
        features: &dyn StateFeatures,
        rng: &mut Pcg64,
    ) -> Result<Encoded, CoreError>;
}

/// The candidate actions of the sampling encoder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Candidates {
    /// Every action of a discrete space (CartPole: both actions).
    AllActions,
    /// `n` discrete actions drawn uniformly with replacement (the thesis' `np.random.choice`).
    SampledActions {
        /// Number of candidates.
        n: usize,
    },
    /// `n` actions drawn uniformly in the box `[low, high]` (may be smaller than the action
    /// space: Reacher searches [−0.4, 0.4]²).
    UniformBox {
        /// Number of candidates.
        n: usize,
        /// Lower bounds of the searched box.
        low: Vec<f32>,
        /// Upper bounds of the searched box.
        high: Vec<f32>,
    },
}

impl Candidates {
    /// Checks the candidates against `space`; errors name `field`.
    pub fn validate(&self, field: &str, space: &ActionSpace) -> Result<(), CoreError> {
        match (self, space) {
            (Candidates::AllActions, ActionSpace::Discrete { .. }) => Ok(()),
            (Candidates::SampledActions { n: 0 } | Candidates::UniformBox { n: 0, .. }, _) => Err(
                CoreError::config(format!("{field}.n"), "need ≥ 1 candidate"),
            ),
            (Candidates::SampledActions { .. }, ActionSpace::Discrete { .. }) => Ok(()),
            (Candidates::UniformBox { low, high, .. }, ActionSpace::Box { low: l, .. }) => {
                if low.len() != l.len() {
                    return Err(CoreError::config(
                        format!("{field}.low"),
                        format!("has {} components, the action space {}", low.len(), l.len()),
                    ));
                }
                ActionSpace::Box {
                    low: low.clone(),
                    high: high.clone(),
                }
                .validate(field)
            }
            (c, s) => Err(CoreError::config(
                field,
                format!("{c:?} does not fit the action space {s:?}"),
            )),
        }
    }
}

/// The thesis' encoder: evaluate every candidate through f and φ, take the cheapest.
#[derive(Clone, Debug)]
pub struct SamplingEncoder {
    candidates: Candidates,
    actions: Vec<f32>,
    indices: Vec<usize>,
    /// The predicted components φ reads, `count × read`.
    next: Vec<f32>,
    /// Every observation component (what φ reads unless it says otherwise).
    all: Vec<usize>,
    /// One candidate's s' as φ sees it: the components φ reads predicted, the others s_t.
    predicted: Vec<f32>,
    phi: Vec<f32>,
}

impl SamplingEncoder {
    /// An encoder over `candidates` (validated).
    pub fn new(candidates: Candidates) -> Self {
        SamplingEncoder {
            candidates,
            actions: Vec::new(),
            indices: Vec::new(),
            next: Vec::new(),
            all: Vec::new(),
            predicted: Vec::new(),
            phi: Vec::new(),
        }
    }

    /// Fills `actions` with the candidate vectors (and `indices` for discrete ones).
    fn draw(&mut self, space: &ActionSpace, rng: &mut Pcg64) {
        self.actions.clear();
        self.indices.clear();
        match (&self.candidates, space) {
            (Candidates::AllActions, ActionSpace::Discrete { n }) => self.indices.extend(0..*n),
            (Candidates::SampledActions { n: count }, ActionSpace::Discrete { n }) => self
                .indices
                .extend((0..*count).map(|_| rng.random_range(0..*n))),
            (Candidates::UniformBox { n, low, high }, _) => {
                for _ in 0..*n {
                    self.actions
                        .extend(low.iter().zip(high).map(|(&l, &h)| rng.random_range(l..=h)));
                }
            }
            _ => {}
        }
        if let ActionSpace::Discrete { n } = space {
            for &i in &self.indices {
                self.actions
                    .extend((0..*n).map(|j| if j == i { 1.0 } else { 0.0 }));
            }
        }
    }
}

impl ActionEncoder for SamplingEncoder {
    fn encode(
        &mut self,
        request: EncodeRequest<'_>,
        dynamics: &mut ForwardDynamics,
        features: &dyn StateFeatures,
        rng: &mut Pcg64,
    ) -> Result<Encoded, CoreError> {
        let (n, m) = dynamics.dims();
        self.draw(request.space, rng);
        let count = self.actions.len() / m;
        if count == 0 {
            return Err(CoreError::config(
                "encoder.candidates",
                format!(
                    "{:?} gives no candidate in {:?}",
                    self.candidates, request.space
                ),
            ));
        }
        self.all.clear();
        self.all.extend(0..n);
        let read = features.components_read().unwrap_or(&self.all);
        if let Some(&j) = read.iter().find(|&&j| j >= n) {
            return Err(CoreError::config(
                "features",
                format!("φ reads observation component {j}, the model predicts {n}"),
            ));
        }
        let k = read.len();
        self.next.resize(count * k, 0.0);
        self.phi.resize(features.dim(), 0.0);
        dynamics.predict_components(request.state, &self.actions, count, read, &mut self.next);
        self.predicted.clear();
        self.predicted.extend_from_slice(request.state);
        let mut best = (0, f32::INFINITY);
        for i in 0..count {
            for (&j, &v) in read.iter().zip(&self.next[i * k..(i + 1) * k]) {
                self.predicted[j] = v;
            }
            features.eval(&self.predicted, &mut self.phi);
            let cost = internal_cost(&self.phi, request.desired);
            if cost < best.1 {
                best = (i, cost);
            }
        }
        let action = match request.space {
            ActionSpace::Discrete { .. } => Action::Discrete(self.indices[best.0]),
            ActionSpace::Box { .. } => {
                Action::Continuous(self.actions[best.0 * m..(best.0 + 1) * m].to_vec())
            }
        };
        Ok(Encoded {
            action,
            cost: best.1,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ExperienceBuffer;
    use crate::tips::{DynamicsConfig, ObsComponents};
    use rand::SeedableRng;

    /// φ(s) = (s0 · s3, sin s_last): reads what it likes, as far as the encoder knows.
    struct Curved;
    impl StateFeatures for Curved {
        fn dim(&self) -> usize {
            2
        }
        fn eval(&self, obs: &[f32], out: &mut [f32]) {
            out[0] = obs[0] * obs[3];
            out[1] = obs[obs.len() - 1].sin();
        }
    }

    /// A model of `config`'s size with trained weights and the normalisation of random data.
    fn model(n: usize, config: &DynamicsConfig, rng: &mut Pcg64) -> ForwardDynamics {
        let mut fdm = ForwardDynamics::new(n, 2, config, rng).unwrap();
        let mut e = ExperienceBuffer::new(n, 2, 500);
        for _ in 0..500 {
            let s: Vec<f32> = (0..n).map(|_| rng.random_range(-3.0..3.0)).collect();
            let a = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
            let s1: Vec<f32> = s
                .iter()
                .map(|x| x + 0.1 * (x * a[0]).sin() + 0.2 * a[1])
                .collect();
            e.push(&s, &a, &s1);
        }
        fdm.normalise_from(&e);
        fdm.train(&e, 100, 32, rng);
        fdm
    }

    /// The encoder as Table 4.1 writes it: every candidate's whole s' from `predict`, the
    /// cheapest one's (index, cost).
    fn reference(
        request: EncodeRequest<'_>,
        fdm: &mut ForwardDynamics,
        features: &dyn StateFeatures,
        actions: &[f32],
    ) -> (usize, f32) {
        let n = request.state.len();
        let count = actions.len() / 2;
        let mut next = vec![0.0; count * n];
        fdm.predict(request.state, actions, count, &mut next);
        let mut phi = vec![0.0; features.dim()];
        let mut best = (0, f32::INFINITY);
        for (i, s1) in next.chunks_exact(n).enumerate() {
            features.eval(s1, &mut phi);
            let cost = internal_cost(&phi, request.desired);
            if cost < best.1 {
                best = (i, cost);
            }
        }
        best
    }

    /// The partial prediction chooses the candidate (and cost) of the full forward pass: to the
    /// bit on a 64-64 model of 8-D states (LunarLanderContinuous' size), to rounding on 16-16
    /// models of 4-D states (CartPole's).
    #[test]
    fn encoding_matches_the_full_forward_pass_on_random_models() {
        let mut rng = Pcg64::seed_from_u64(5);
        let space = ActionSpace::uniform_box(2, -1.0, 1.0);
        let candidates = Candidates::UniformBox {
            n: 500,
            low: vec![-1.0; 2],
            high: vec![1.0; 2],
        };
        let cases: [(usize, DynamicsConfig, bool); 2] = [
            (8, DynamicsConfig::new(&[64, 64], 32, 20_000), true),
            (4, DynamicsConfig::new(&[16, 16], 16, 500), false),
        ];
        for (n, config, exact) in cases {
            let phis: [&dyn StateFeatures; 2] = [&ObsComponents(vec![3, n - 1]), &Curved];
            for _ in 0..10 {
                let mut fdm = model(n, &config, &mut rng);
                for phi in phis {
                    let mut encoder = SamplingEncoder::new(candidates.clone());
                    for _ in 0..20 {
                        let s: Vec<f32> = (0..n).map(|_| rng.random_range(-3.0..3.0)).collect();
                        let desired = [
                            Some(rng.random_range(-3.0..3.0)),
                            Some(rng.random_range(-1.0..1.0)).filter(|_| rng.random_bool(0.7)),
                        ];
                        let request = EncodeRequest {
                            state: &s,
                            desired: &desired,
                            proposed: &Action::Continuous(vec![0.0; 2]),
                            space: &space,
                        };
                        let mut draw = rng.clone();
                        let got = encoder.encode(request, &mut fdm, phi, &mut rng).unwrap();
                        let mut drawn = SamplingEncoder::new(candidates.clone());
                        drawn.draw(&space, &mut draw);
                        let (i, cost) = reference(request, &mut fdm, phi, &drawn.actions);
                        let want = Action::Continuous(drawn.actions[2 * i..2 * i + 2].to_vec());
                        if exact {
                            assert_eq!(got.action, want);
                            assert_eq!(got.cost.to_bits(), cost.to_bits());
                        } else {
                            assert!(
                                (got.cost - cost).abs() <= 1e-5 * (1.0 + cost),
                                "{got:?} vs {cost}"
                            );
                        }
                    }
                }
            }
        }
    }
}
