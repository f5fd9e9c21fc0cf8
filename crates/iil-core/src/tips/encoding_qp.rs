//! The convex problem the QP encoder solves on the linearised model, with clarabel in f64:
//! the step d from the linearisation point a0 that minimises the deviation of
//! `J d + r` (predicted features minus s_des, corrected features only) plus λ‖d‖², with
//! `low ≤ a0 + d ≤ high`. The solver is set up once per problem shape and then only updated;
//! a problem it does not solve gets a second solver of its own, with shorter steps.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use serde::{Deserialize, Serialize};

use crate::CoreError;

/// Which deviation from s_des the encoder minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Deviation {
    /// ‖J d + r‖²: box-constrained least squares (a QP).
    Squared,
    /// Σ |J d + r|: exactly the thesis' internal cost on the linearised model (an LP with
    /// slacks t ≥ |J d + r|, a QP when λ > 0).
    Absolute,
}

/// One linearised problem: `jac` is `c × m` row-major, `r` has c values.
#[derive(Clone, Copy, Debug)]
pub struct Linearised<'a> {
    /// J = J_φ J_f over the corrected features, `c × m` row-major.
    pub jac: &'a [f32],
    /// φ(f(s, a0)) − s_des over the corrected features.
    pub r: &'a [f32],
    /// The linearisation point.
    pub a0: &'a [f32],
    /// Lower bounds on a0 + d.
    pub low: &'a [f32],
    /// Upper bounds on a0 + d.
    pub high: &'a [f32],
    /// λ ≥ 0.
    pub lambda: f32,
}

/// Sparse matrix data in CSC order.
#[derive(Default)]
struct Csc {
    colptr: Vec<usize>,
    rowval: Vec<usize>,
    nzval: Vec<f64>,
}

impl Csc {
    fn start(&mut self) {
        self.colptr.clear();
        self.rowval.clear();
        self.nzval.clear();
        self.colptr.push(0);
    }
    fn push(&mut self, row: usize, value: f64) {
        self.rowval.push(row);
        self.nzval.push(value);
    }
    fn end_column(&mut self) {
        self.colptr.push(self.rowval.len());
    }
    fn matrix(&self, rows: usize) -> CscMatrix<f64> {
        let cols = self.colptr.len() - 1;
        CscMatrix::new(
            rows,
            cols,
            self.colptr.clone(),
            self.rowval.clone(),
            self.nzval.clone(),
        )
    }
}

/// The encoder's problem, with its clarabel solver kept between calls.
#[derive(Default)]
pub struct EncodingQp {
    solver: Option<((Deviation, usize, usize), DefaultSolver)>,
    p: Csc,
    q: Vec<f64>,
    a: Csc,
    b: Vec<f64>,
}

impl EncodingQp {
    /// The minimising step d (`m = a0.len()` values).
    pub fn solve(
        &mut self,
        deviation: Deviation,
        x: Linearised<'_>,
    ) -> Result<Vec<f32>, CoreError> {
        let (m, c) = (x.a0.len(), x.r.len());
        let j = |k: usize, i: usize| x.jac[k * m + i] as f64;
        let lambda = x.lambda as f64;
        let (p, q, a, b) = (&mut self.p, &mut self.q, &mut self.a, &mut self.b);
        p.start();
        a.start();
        q.clear();
        b.clear();
        let rows = match deviation {
            Deviation::Squared => {
                // ½ dᵀ P d + qᵀ d, P = 2 (JᵀJ + λI) (dense upper triangle), q = 2 Jᵀ r.
                for col in 0..m {
                    for row in 0..=col {
                        let dot: f64 = (0..c).map(|k| j(k, row) * j(k, col)).sum();
                        p.push(row, 2.0 * (dot + if row == col { lambda } else { 0.0 }));
                    }
                    p.end_column();
                    q.push(2.0 * (0..c).map(|k| j(k, col) * x.r[k] as f64).sum::<f64>());
                    // d ≤ high − a0 (row col), −d ≤ a0 − low (row m + col).
                    a.push(col, 1.0);
                    a.push(m + col, -1.0);
                    a.end_column();
                }
                2 * m
            }
            Deviation::Absolute => {
                // Variables (d, t): min λ‖d‖² + Σ t with J d − t ≤ −r and −J d − t ≤ r.
                for col in 0..m {
                    p.push(col, 2.0 * lambda);
                    p.end_column();
                    q.push(0.0);
                    for k in 0..c {
                        a.push(k, j(k, col));
                    }
                    for k in 0..c {
                        a.push(c + k, -j(k, col));
                    }
                    a.push(2 * c + col, 1.0);
                    a.push(2 * c + m + col, -1.0);
                    a.end_column();
                }
                for k in 0..c {
                    p.end_column();
                    q.push(1.0);
                    a.push(k, -1.0);
                    a.push(c + k, -1.0);
                    a.end_column();
                }
                b.extend(x.r.iter().map(|&r| -r as f64));
                b.extend(x.r.iter().map(|&r| r as f64));
                2 * c + 2 * m
            }
        };
        b.extend((0..m).map(|i| (x.high[i] - x.a0[i]) as f64));
        b.extend((0..m).map(|i| (x.a0[i] - x.low[i]) as f64));
        let shape = (deviation, m, c);
        let solver = match &mut self.solver {
            Some((s, solver)) if *s == shape => {
                let bad = |e: clarabel::solver::DataUpdateError| CoreError::Solver(e.to_string());
                solver.update_P(&p.nzval).map_err(bad)?;
                solver.update_q(q).map_err(bad)?;
                solver.update_A(&a.nzval).map_err(bad)?;
                solver.update_b(b).map_err(bad)?;
                solver
            }
            slot => {
                let step = DefaultSettings::<f64>::default().max_step_fraction;
                &mut slot.insert((shape, build(p, q, a, b, rows, step)?)).1
            }
        };
        if let Some(d) = solved_step(solver, m) {
            return Ok(d);
        }
        // The problem is equilibrated (clarabel's default): of 480,000 random problems (box,
        // Jacobian and residual as in tests/encoders.rs) 1 still left the iterations cycling to
        // the limit at the default step fraction (9 without equilibration); a solver of its own
        // with shorter steps solves it, and solved all 480,000 (but in 44 % more iterations).
        let mut cautious = build(p, q, a, b, rows, 0.9)?;
        solved_step(&mut cautious, m).ok_or_else(|| {
            CoreError::Solver(format!(
                "clarabel stopped with {:?}",
                cautious.solution.status
            ))
        })
    }
}

/// A solver for the problem in `p`, `q`, `a`, `b` (`rows` constraints, all `a x ≤ b`), whose
/// interior-point steps go at most `max_step_fraction` of the way to the cone's boundary.
fn build(
    p: &Csc,
    q: &[f64],
    a: &Csc,
    b: &[f64],
    rows: usize,
    max_step_fraction: f64,
) -> Result<DefaultSolver, CoreError> {
    let settings = DefaultSettings {
        verbose: false,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        max_step_fraction,
        tol_gap_abs: 1e-7,
        tol_gap_rel: 1e-7,
        tol_feas: 1e-7,
        ..DefaultSettings::default()
    };
    let cones = [NonnegativeConeT(rows)];
    DefaultSolver::new(&p.matrix(q.len()), q, &a.matrix(rows), b, &cones, settings)
        .map_err(|e| CoreError::Solver(e.to_string()))
}

/// Solves and returns the step d (the first m variables), or `None` unless clarabel solved.
fn solved_step(solver: &mut DefaultSolver, m: usize) -> Option<Vec<f32>> {
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Some(solver.solution.x[..m].iter().map(|&v| v as f32).collect())
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem<'a>(jac: &'a [f32], r: &'a [f32], a0: &'a [f32], lambda: f32) -> Linearised<'a> {
        let (low, high): (&[f32], &[f32]) = match a0.len() {
            2 => (&[-1.0; 2], &[1.0; 2]),
            _ => (&[-1.0; 3], &[1.0; 3]),
        };
        Linearised {
            jac,
            r,
            a0,
            low,
            high,
            lambda,
        }
    }

    #[test]
    fn interior_and_clipped_solutions_across_shapes() {
        let mut qp = EncodingQp::default();
        // J = I: the squared interior minimiser is d = −r / (1 + λ).
        let d = qp
            .solve(
                Deviation::Squared,
                problem(&[1.0, 0.0, 0.0, 1.0], &[0.2, -0.4], &[0.0; 2], 1.0),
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
                Deviation::Squared,
                problem(&i3, &[-5.0, 0.3, 0.0], &[0.5, 0.0, 0.0], 0.0),
            )
            .unwrap();
        assert!(
            (d[0] - 0.5).abs() < 1e-5 && (d[1] + 0.3).abs() < 1e-5 && d[2].abs() < 1e-5,
            "{d:?}"
        );
        // Absolute deviation, one feature depending on both actions: any d with d0 + d1 = 0.5
        // is optimal; λ > 0 picks the shortest, (0.25, 0.25).
        let d = qp
            .solve(
                Deviation::Absolute,
                problem(&[1.0, 1.0], &[-0.5], &[0.0; 2], 0.01),
            )
            .unwrap();
        assert!(
            (d[0] - 0.25).abs() < 1e-4 && (d[1] - 0.25).abs() < 1e-4,
            "{d:?}"
        );
        // Back to the first shape with the same object.
        let d = qp
            .solve(
                Deviation::Squared,
                problem(&[2.0, 0.0], &[1.0], &[0.0; 2], 0.0),
            )
            .unwrap();
        assert!((d[0] + 0.5).abs() < 1e-4, "{d:?}");
    }

    /// Two absolute-deviation problems clarabel once stopped on at its iteration limit (found
    /// by tests/encoders.rs' property test and a sweep of random problems): both are solved, to
    /// the optimum of a 401 × 401 grid over the box.
    #[test]
    fn problems_that_cycled_are_solved_to_the_grid_optimum() {
        let cycled = [
            (
                vec![
                    1.8452387, -1.3814421, 2.5075455, -0.4568603, -2.5793574, 0.7118926,
                ],
                vec![3.1537151, -5.455432, 6.5453873],
                [-0.4360224, -0.41252482],
                [-0.18704802, 1.4827224],
                [-0.24344437, 0.07531685],
                0.23982233,
            ),
            (
                vec![-0.3775978, -0.9204898],
                vec![-9.443008],
                [-0.66813874, -0.57449615],
                [-0.4152563, 1.090611],
                [-0.61913085, 0.73370564],
                0.6572039,
            ),
        ];
        let mut qp = EncodingQp::default();
        for (jac, r, low, high, a0, lambda) in &cycled {
            let x = Linearised {
                jac,
                r,
                a0,
                low,
                high,
                lambda: *lambda,
            };
            let cost = |d: [f64; 2]| {
                let dev: f64 = r
                    .iter()
                    .enumerate()
                    .map(|(k, &rk)| {
                        (jac[2 * k] as f64 * d[0] + jac[2 * k + 1] as f64 * d[1] + rk as f64).abs()
                    })
                    .sum();
                dev + *lambda as f64 * (d[0] * d[0] + d[1] * d[1])
            };
            let along = |i: usize, t: usize| {
                (low[i] + (high[i] - low[i]) * t as f32 / 400.0 - a0[i]) as f64
            };
            let grid_best = (0..=400)
                .flat_map(|t0| (0..=400).map(move |t1| (t0, t1)))
                .map(|(t0, t1)| cost([along(0, t0), along(1, t1)]))
                .fold(f64::INFINITY, f64::min);
            let d = qp.solve(Deviation::Absolute, x).unwrap();
            for i in 0..2 {
                let a = a0[i] + d[i];
                assert!(a >= low[i] - 1e-5 && a <= high[i] + 1e-5, "a[{i}] = {a}");
            }
            let got = cost([d[0] as f64, d[1] as f64]);
            assert!(got <= grid_best + 1e-4, "cost {got}, grid {grid_best}");
        }
    }
}
