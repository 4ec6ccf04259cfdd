//! Dense convex QPs solved by Clarabel: minimise ½ xᵀ P x + qᵀ x subject to A x ≤ b.
//!
//! The tuner's subproblems have a few tens of variables and at most a few hundred rows, so
//! the data are dense here and converted to Clarabel's compressed-column form (P's upper
//! triangle only) on the way in. Every solver status maps to a [`QpStatus`].

use crate::error::AnalysisError;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
};
use serde::{Deserialize, Serialize};

/// A QP `min ½ xᵀ P x + qᵀ x  s.t.  A x ≤ b` with dense data (P symmetric, n × n; A m × n).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Qp {
    /// The Hessian, symmetric positive semidefinite.
    pub p: Vec<Vec<f64>>,
    /// The linear cost.
    pub q: Vec<f64>,
    /// Constraint rows.
    pub a: Vec<Vec<f64>>,
    /// Right-hand sides.
    pub b: Vec<f64>,
}

/// Clarabel's outcome, typed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum QpStatus {
    /// Solved to the default tolerances.
    Solved,
    /// Solved to reduced accuracy.
    AlmostSolved,
    /// The constraints cannot all hold (a certificate was found).
    PrimalInfeasible,
    /// The objective is unbounded below.
    DualInfeasible,
    /// Iteration or time limit.
    IterationLimit,
    /// Numerical error or insufficient progress.
    NumericalFailure,
}

impl QpStatus {
    /// A usable solution.
    pub fn solved(self) -> bool {
        matches!(self, QpStatus::Solved | QpStatus::AlmostSolved)
    }

    fn of(s: SolverStatus) -> QpStatus {
        match s {
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::AlmostSolved => QpStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpStatus::PrimalInfeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                QpStatus::DualInfeasible
            }
            SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::IterationLimit,
            SolverStatus::Unsolved
            | SolverStatus::NumericalError
            | SolverStatus::InsufficientProgress
            | SolverStatus::CallbackTerminated => QpStatus::NumericalFailure,
        }
    }
}

/// The solution: x, the multipliers z ≥ 0 of the rows of A, the objective.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// The outcome.
    pub status: QpStatus,
    /// The minimiser.
    pub x: Vec<f64>,
    /// One multiplier per row of A.
    pub z: Vec<f64>,
    /// ½ xᵀ P x + qᵀ x.
    pub objective: f64,
}

/// Compressed columns of a dense m × n matrix, keeping `keep(i, j)` entries that are nonzero.
fn csc(rows: &[Vec<f64>], n: usize, keep: impl Fn(usize, usize) -> bool) -> CscMatrix<f64> {
    let m = rows.len();
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    for j in 0..n {
        for (i, row) in rows.iter().enumerate() {
            if keep(i, j) && row[j] != 0.0 {
                rowval.push(i);
                nzval.push(row[j]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

impl Qp {
    /// Number of variables.
    pub fn n(&self) -> usize {
        self.q.len()
    }

    /// `½ xᵀ P x + qᵀ x`.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let n = self.n();
        let mut v = 0.0;
        for i in 0..n {
            v += self.q[i] * x[i];
            for j in 0..n {
                v += 0.5 * x[i] * self.p[i][j] * x[j];
            }
        }
        v
    }

    /// Checks the shapes and that every number is finite.
    fn check(&self) -> Result<(), AnalysisError> {
        let n = self.n();
        let bad =
            |what: &str| AnalysisError::refused(format!("QP {what}"), "wrong shape or not finite");
        if self.p.len() != n || self.p.iter().any(|r| r.len() != n) {
            return Err(bad("P"));
        }
        if self.a.len() != self.b.len() || self.a.iter().any(|r| r.len() != n) {
            return Err(bad("A"));
        }
        let all = self
            .p
            .iter()
            .chain(&self.a)
            .flatten()
            .chain(&self.q)
            .chain(&self.b);
        if all.into_iter().any(|v| !v.is_finite()) {
            return Err(bad("data"));
        }
        Ok(())
    }

    /// Solves with Clarabel's default settings (quiet).
    pub fn solve(&self) -> Result<QpSolution, AnalysisError> {
        self.check()?;
        let n = self.n();
        let p = csc(&self.p, n, |i, j| i <= j);
        let a = csc(&self.a, n, |_, _| true);
        let cones: Vec<SupportedConeT<f64>> = if self.a.is_empty() {
            Vec::new()
        } else {
            vec![NonnegativeConeT(self.a.len())]
        };
        let settings = DefaultSettings {
            verbose: false,
            ..DefaultSettings::default()
        };
        let mut solver =
            DefaultSolver::new(&p, &self.q, &a, &self.b, &cones, settings).map_err(|e| {
                AnalysisError::refused("QP", format!("Clarabel refused the problem: {e:?}"))
            })?;
        solver.solve();
        let s = &solver.solution;
        Ok(QpSolution {
            status: QpStatus::of(s.status),
            objective: self.objective(&s.x),
            x: s.x.clone(),
            z: s.z.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_two_variable_qp_has_its_closed_form_solution_and_multiplier() {
        // min ½(x² + y²) − x − y  s.t.  x + y ≤ 1: by symmetry x = y = ½, and stationarity
        // x − 1 + z = 0 gives z = ½ (closed form).
        let qp = Qp {
            p: vec![vec![1.0, 0.0], vec![0.0, 1.0]],
            q: vec![-1.0, -1.0],
            a: vec![vec![1.0, 1.0]],
            b: vec![1.0],
        };
        let s = qp.solve().unwrap();
        assert_eq!(s.status, QpStatus::Solved);
        assert!(
            (s.x[0] - 0.5).abs() < 1e-7 && (s.x[1] - 0.5).abs() < 1e-7,
            "{:?}",
            s.x
        );
        assert!((s.z[0] - 0.5).abs() < 1e-7, "{:?}", s.z);
    }

    #[test]
    fn contradictory_rows_are_primal_infeasible() {
        // x ≤ −1 and −x ≤ −1 (x ≥ 1).
        let qp = Qp {
            p: vec![vec![1.0]],
            q: vec![0.0],
            a: vec![vec![1.0], vec![-1.0]],
            b: vec![-1.0, -1.0],
        };
        assert_eq!(qp.solve().unwrap().status, QpStatus::PrimalInfeasible);
    }
}
