//! The exact action encoder (beyond the thesis): linearise φ(f(s, a)) around a0 with the input
//! Jacobian, J = J_φ J_f, and solve the box-constrained problem
//!
//! ```text
//! min_a dev(J (a − a0) + φ(f(s, a0)) − s_des) + λ ‖a − a0‖²,   low ≤ a ≤ high
//! ```
//!
//! over the corrected features (dev: squared or absolute, see [`Deviation`]) with clarabel;
//! optionally re-linearise at the solution.

use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::encoding_qp::{Deviation, EncodingQp, Linearised};
use super::{ActionEncoder, EncodeRequest, Encoded, ForwardDynamics, StateFeatures, internal_cost};
use crate::{Action, ActionSpace, CoreError};

/// The QP encoder's constants.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QpConfig {
    /// The deviation minimised: squared (least squares, the default) or absolute (the
    /// thesis' internal cost).
    pub deviation: Deviation,
    /// λ: the pull towards the linearisation point (keeps the step where the model is linear).
    pub regularisation: f32,
    /// Extra linearise-and-solve rounds at the previous solution (0: one solve).
    pub relinearisations: usize,
    /// Lower bounds of the box searched (the action space, or a smaller one as the sampling
    /// candidates).
    pub low: Vec<f32>,
    /// Upper bounds of the searched box.
    pub high: Vec<f32>,
}

impl QpConfig {
    /// Checks λ ≥ 0 and the box against `space`; errors name `field`.
    pub fn validate(&self, field: &str, space: &ActionSpace) -> Result<(), CoreError> {
        if !(self.regularisation >= 0.0 && self.regularisation.is_finite()) {
            return Err(CoreError::config(
                format!("{field}.regularisation"),
                format!("λ must be ≥ 0, got {}", self.regularisation),
            ));
        }
        let (low, _) = space.bounds(field)?;
        if self.low.len() != low.len() {
            return Err(CoreError::config(
                format!("{field}.low"),
                format!(
                    "has {} components, the action space {}",
                    self.low.len(),
                    low.len()
                ),
            ));
        }
        ActionSpace::Box {
            low: self.low.clone(),
            high: self.high.clone(),
        }
        .validate(field)
    }
}

/// Solves the linearised encoding problem with clarabel.
pub struct QpEncoder {
    cfg: QpConfig,
    next: Vec<f32>,
    phi: Vec<f32>,
    jac_phi: Vec<f32>,
    rows: Vec<f32>,
    jac: Vec<f32>,
    residual: Vec<f32>,
    qp: EncodingQp,
}

impl QpEncoder {
    /// An encoder with the (validated) constants `cfg`.
    pub fn new(cfg: QpConfig) -> Self {
        let v = Vec::new;
        QpEncoder {
            cfg,
            next: v(),
            phi: v(),
            jac_phi: v(),
            rows: v(),
            jac: v(),
            residual: v(),
            qp: EncodingQp::default(),
        }
    }

    /// One linearise-and-solve round at `a0`; returns the minimiser.
    fn round(
        &mut self,
        request: &EncodeRequest<'_>,
        a0: &[f32],
        dynamics: &mut ForwardDynamics,
        features: &dyn StateFeatures,
    ) -> Result<Vec<f32>, CoreError> {
        let (n, m) = dynamics.dims();
        let k = features.dim();
        self.next.resize(n, 0.0);
        self.phi.resize(k, 0.0);
        self.jac_phi.resize(k * n, 0.0);
        let corrected = request.desired.iter().filter(|d| d.is_some()).count();
        dynamics.linearise(request.state, a0, corrected, &mut self.next);
        features.eval(&self.next, &mut self.phi);
        features.jacobian(&self.next, &mut self.jac_phi);
        self.rows.clear();
        self.residual.clear();
        for (i, d) in request.desired.iter().enumerate() {
            if let Some(d) = d {
                self.rows
                    .extend_from_slice(&self.jac_phi[i * n..(i + 1) * n]);
                self.residual.push(self.phi[i] - d);
            }
        }
        self.jac.resize(corrected * m, 0.0);
        dynamics.action_jacobian(&self.rows, &mut self.jac);
        let problem = Linearised {
            jac: &self.jac,
            r: &self.residual,
            a0,
            low: &self.cfg.low,
            high: &self.cfg.high,
            lambda: self.cfg.regularisation,
        };
        let step = self.qp.solve(self.cfg.deviation, problem)?;
        Ok(a0
            .iter()
            .zip(step)
            .zip(self.cfg.low.iter().zip(&self.cfg.high))
            .map(|((a, d), (&l, &h))| (a + d).clamp(l, h))
            .collect())
    }
}

impl ActionEncoder for QpEncoder {
    fn encode(
        &mut self,
        request: EncodeRequest<'_>,
        dynamics: &mut ForwardDynamics,
        features: &dyn StateFeatures,
        _rng: &mut Pcg64,
    ) -> Result<Encoded, CoreError> {
        let Action::Continuous(proposed) = request.proposed else {
            return Err(CoreError::shape(
                "QP encoder linearisation point",
                "a continuous action",
                format!("{:?}", request.proposed),
            ));
        };
        let mut a: Vec<f32> = proposed
            .iter()
            .zip(self.cfg.low.iter().zip(&self.cfg.high))
            .map(|(&a, (&l, &h))| a.clamp(l, h))
            .collect();
        for _ in 0..=self.cfg.relinearisations {
            a = self.round(&request, &a, dynamics, features)?;
        }
        let n = dynamics.dims().0;
        self.next.resize(n, 0.0);
        dynamics.predict(request.state, &a, 1, &mut self.next);
        features.eval(&self.next, &mut self.phi);
        Ok(Encoded {
            cost: internal_cost(&self.phi, request.desired),
            action: Action::Continuous(a),
        })
    }
}
