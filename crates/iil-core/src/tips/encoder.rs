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
    next: Vec<f32>,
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
        self.next.resize(count * n, 0.0);
        self.phi.resize(features.dim(), 0.0);
        dynamics.predict(request.state, &self.actions, count, &mut self.next);
        let mut best = (0, f32::INFINITY);
        for (i, next) in self.next.chunks_exact(n).enumerate() {
            features.eval(next, &mut self.phi);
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
