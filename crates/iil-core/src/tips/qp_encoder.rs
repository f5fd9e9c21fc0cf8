//! The exact action encoder (beyond the thesis): linearise φ(f(s, a)) around a0 with the input
//! Jacobian, J = J_φ J_f, and solve the box-constrained least-squares problem
//!
//! ```text
//! min_a ‖J (a − a0) + φ(f(s, a0)) − s_des‖² + λ ‖a − a0‖²,   low ≤ a ≤ high
//! ```
//!
//! over the corrected features, with clarabel; optionally re-linearise at the solution.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::{ActionEncoder, EncodeRequest, Encoded, ForwardDynamics, StateFeatures, internal_cost};
use crate::{Action, ActionSpace, CoreError};

/// The QP encoder's constants.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QpConfig {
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
    qp: BoxLeastSquares,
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
            qp: BoxLeastSquares::default(),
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
        let step = self.qp.solve(
            &self.jac,
            &self.residual,
            m,
            self.cfg.regularisation,
            &self.cfg.low,
            &self.cfg.high,
            a0,
        )?;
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

/// The box-constrained least-squares problem of the QP encoder, solved by clarabel in f64.
/// The solver is set up once per action dimension and then only updated (same sparsity).
#[derive(Default)]
pub struct BoxLeastSquares {
    solver: Option<(usize, DefaultSolver)>,
    p: Vec<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
}

impl BoxLeastSquares {
    /// The step d minimising ‖J d + r‖² + λ‖d‖² with low ≤ a0 + d ≤ high (`jac` is
    /// `r.len() × m`, row-major).
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        jac: &[f32],
        r: &[f32],
        m: usize,
        lambda: f32,
        low: &[f32],
        high: &[f32],
        a0: &[f32],
    ) -> Result<Vec<f32>, CoreError> {
        let c = r.len();
        // ½ dᵀ P d + qᵀ d with P = 2 (JᵀJ + λI) (upper triangle, dense pattern), q = 2 Jᵀ r.
        self.p.clear();
        for j in 0..m {
            for i in 0..=j {
                let dot: f64 = (0..c)
                    .map(|k| jac[k * m + i] as f64 * jac[k * m + j] as f64)
                    .sum();
                self.p
                    .push(2.0 * (dot + if i == j { lambda as f64 } else { 0.0 }));
            }
        }
        self.q.clear();
        self.q.extend((0..m).map(|j| {
            2.0 * (0..c)
                .map(|k| jac[k * m + j] as f64 * r[k] as f64)
                .sum::<f64>()
        }));
        // A d + s = b, s ≥ 0:  d ≤ high − a0  and  −d ≤ a0 − low.
        self.b.clear();
        self.b.extend(
            (0..m)
                .map(|j| (high[j] - a0[j]) as f64)
                .chain((0..m).map(|j| (a0[j] - low[j]) as f64)),
        );
        let solver = match &mut self.solver {
            Some((dim, solver)) if *dim == m => {
                let bad = |e: clarabel::solver::DataUpdateError| CoreError::Solver(e.to_string());
                solver.update_P(&self.p).map_err(bad)?;
                solver.update_q(&self.q).map_err(bad)?;
                solver.update_b(&self.b).map_err(bad)?;
                solver
            }
            slot => {
                let colptr = (0..=m).map(|j| j * (j + 1) / 2).collect();
                let rowval = (0..m).flat_map(|j| 0..=j).collect();
                let p = CscMatrix::new(m, m, colptr, rowval, self.p.clone());
                let a = CscMatrix::new(
                    2 * m,
                    m,
                    (0..=m).map(|j| 2 * j).collect(),
                    (0..m).flat_map(|j| [j, m + j]).collect(),
                    (0..m).flat_map(|_| [1.0, -1.0]).collect(),
                );
                let settings = DefaultSettings {
                    verbose: false,
                    presolve_enable: false,
                    input_sparse_dropzeros: false,
                    equilibrate_enable: false,
                    tol_gap_abs: 1e-7,
                    tol_gap_rel: 1e-7,
                    tol_feas: 1e-7,
                    ..DefaultSettings::default()
                };
                let solver = DefaultSolver::new(
                    &p,
                    &self.q,
                    &a,
                    &self.b,
                    &[NonnegativeConeT(2 * m)],
                    settings,
                )
                .map_err(|e| CoreError::Solver(e.to_string()))?;
                &mut slot.insert((m, solver)).1
            }
        };
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                Ok(solver.solution.x.iter().map(|&x| x as f32).collect())
            }
            status => Err(CoreError::Solver(format!(
                "clarabel stopped with {status:?}"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interior_and_clipped_solutions_across_dimensions() {
        let mut qp = BoxLeastSquares::default();
        // J = I: the interior minimiser is d = −r / (1 + λ).
        let d = qp
            .solve(
                &[1.0, 0.0, 0.0, 1.0],
                &[0.2, -0.4],
                2,
                1.0,
                &[-1.0; 2],
                &[1.0; 2],
                &[0.0; 2],
            )
            .unwrap();
        assert!(
            (d[0] + 0.1).abs() < 1e-5 && (d[1] - 0.2).abs() < 1e-5,
            "{d:?}"
        );
        // A far target: the step stops at the box (a0 + d = high).
        let i3 = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let d = qp
            .solve(
                &i3,
                &[-5.0, 0.3, 0.0],
                3,
                0.0,
                &[-1.0; 3],
                &[1.0; 3],
                &[0.5, 0.0, 0.0],
            )
            .unwrap();
        assert!(
            (d[0] - 0.5).abs() < 1e-5 && (d[1] + 0.3).abs() < 1e-5 && d[2].abs() < 1e-5,
            "{d:?}"
        );
        // Back to two dimensions with the same solver object.
        let d = qp
            .solve(
                &[2.0, 0.0],
                &[1.0],
                2,
                0.0,
                &[-1.0; 2],
                &[1.0; 2],
                &[0.0; 2],
            )
            .unwrap();
        assert!((d[0] + 0.5).abs() < 1e-4, "{d:?}");
    }
}
