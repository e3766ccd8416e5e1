//! One SQP step: the quadratic subproblem (the Lagrangian's Hessian
//! convexified, the constraints linearised) solved by Clarabel, the step
//! taken and its second-order correction.

// Dense small-matrix code reads best with explicit row/column indices.
#![allow(clippy::needless_range_loop)]

use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::linalg::*;
use super::*;
use crate::error::{MintimeError, QpStatus};

impl Problem<'_> {
    /// Solves the QP subproblem inside the trust box `|d_i| <= radius`:
    /// `min 1/2 d'Bd + g'd` subject to `J d = -c` and
    /// `lower <= y + d <= upper`, with Clarabel. When Clarabel finds that
    /// linearisation inconsistent with the box, or cannot solve it, the
    /// elastic (S-l1) form is solved instead, which is always feasible:
    /// `+ penalty * sum(p + q)` with `J d - p + q = -c`, `p, q >= 0`.
    /// Returns the step, the equality multipliers and each variable's bound
    /// multiplier.
    pub(super) fn subproblem(
        &self,
        y: &[f64],
        b: &Mat<f64>,
        e: &Evaluation,
        radius: f64,
        iteration: usize,
    ) -> Result<QpStep, MintimeError> {
        match self.solve_qp(y, b, e, None, radius, iteration) {
            Ok(step) => Ok(step),
            Err(MintimeError::Solver { .. }) => {
                self.solve_qp(y, b, e, Some(QP_PENALTY), radius, iteration)
            }
            Err(other) => Err(other),
        }
    }

    /// One Clarabel solve of the QP subproblem, elastic when `penalty` is
    /// given.
    pub(super) fn solve_qp(
        &self,
        y: &[f64],
        b: &Mat<f64>,
        e: &Evaluation,
        penalty: Option<f64>,
        radius: f64,
        iteration: usize,
    ) -> Result<QpStep, MintimeError> {
        let n = y.len();
        let m = e.constraints.len();
        let slacks = if penalty.is_some() { 2 * m } else { 0 };
        let width = n + slacks;
        // columns of P (upper triangle) and A, built column by column
        let mut p_cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); width];
        for c in 0..n {
            for r in 0..=c {
                if b[(r, c)] != 0.0 {
                    p_cols[c].push((r, b[(r, c)]));
                }
            }
        }
        let mut q = e.gradient.clone();
        q.resize(width, penalty.unwrap_or(0.0));
        // rows: m equalities, n lower bounds, n upper bounds, the slacks
        let rows = m + 2 * n + slacks;
        let mut a_cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); width];
        let mut rhs = Vec::with_capacity(rows);
        for (k, &c) in e.constraints.iter().enumerate() {
            for (i, column) in a_cols.iter_mut().enumerate().take(n) {
                let v = e.jacobian[(k, i)];
                if v != 0.0 {
                    column.push((k, v));
                }
            }
            if penalty.is_some() {
                a_cols[n + k].push((k, -1.0));
                a_cols[n + m + k].push((k, 1.0));
            }
            rhs.push(-c);
        }
        // lower bounds: -d <= y - max(lower, y - radius)
        for i in 0..n {
            let lo = self.lower[i].max(y[i] - radius);
            a_cols[i].push((m + i, -1.0));
            rhs.push((y[i] - lo).max(0.0));
        }
        // upper bounds: d <= min(upper, y + radius) - y
        for i in 0..n {
            let hi = self.upper[i].min(y[i] + radius);
            a_cols[i].push((m + n + i, 1.0));
            rhs.push((hi - y[i]).max(0.0));
        }
        for k in 0..slacks {
            a_cols[n + k].push((m + 2 * n + k, -1.0));
            rhs.push(0.0);
        }
        let p = columns_to_csc(width, p_cols);
        let a = columns_to_csc(rows, a_cols);
        let cones = [
            SupportedConeT::ZeroConeT(m),
            SupportedConeT::NonnegativeConeT(rows - m),
        ];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-9)
            .tol_gap_rel(1e-9)
            .tol_feas(1e-9)
            .max_iter(100)
            .build()
            .map_err(|_| MintimeError::Solver {
                iteration,
                status: QpStatus::SettingsRejected,
            })?;
        let mut solver = DefaultSolver::new(&p, &q, &a, &rhs, &cones, settings).map_err(|_| {
            MintimeError::Solver {
                iteration,
                status: QpStatus::SetupFailed,
            }
        })?;
        solver.solve();
        let solution = &solver.solution;
        if solution.status != SolverStatus::Solved {
            return Err(MintimeError::Solver {
                iteration,
                status: qp_status(solution.status),
            });
        }
        let bound_duals: Vec<f64> = (0..n)
            .map(|i| solution.z[m + i].max(solution.z[m + n + i]))
            .collect();
        Ok((
            solution.x[..n].to_vec(),
            solution.z[..m].to_vec(),
            bound_duals,
        ))
    }

    /// `y + alpha d`, clamped to the bounds.
    pub(super) fn step(&self, y: &[f64], d: &[f64], alpha: f64) -> Vec<f64> {
        y.iter()
            .zip(d)
            .enumerate()
            .map(|(i, (yi, di))| (yi + alpha * di).clamp(self.lower[i], self.upper[i]))
            .collect()
    }

    /// The full step `full` corrected by the least-norm step back onto the
    /// linearised constraints, `J d_c = -c(full)` with the current Jacobian
    /// on the variables off their bounds; `None` when that is singular.
    pub(super) fn second_order_correction(
        &self,
        e: &Evaluation,
        full: &[f64],
        e_full: &Evaluation,
    ) -> Result<Option<(Vec<f64>, Evaluation)>, MintimeError> {
        let free: Vec<usize> = (0..full.len())
            .filter(|&i| full[i] > self.lower[i] && full[i] < self.upper[i])
            .collect();
        let Some(dc) = least_norm_step(e.jacobian.as_ref(), &e_full.constraints, &free, full.len())
        else {
            return Ok(None);
        };
        let trial = self.step(full, &dc, 1.0);
        let et = self.evaluate(&trial)?;
        Ok(Some((trial, et)))
    }

    /// The objective's own Hessian in the scaled variables (zero but for
    /// eq. 24, whose Hessian is diagonal and constant).
    pub(super) fn objective_hessian(&self) -> Mat<f64> {
        let l = &self.layout;
        let n = l.len();
        let mut h = Mat::zeros(n, n);
        if let Objective::TimeEffort { weight } = self.objective {
            for i in 0..n {
                let curvature = if i < l.durations() {
                    2.0
                } else if l.peaks > 0 && (i == l.peak_up(0) || i == l.peak_down(0)) {
                    2.0 * weight
                } else {
                    0.0
                };
                h[(i, i)] = curvature * self.scale[i] * self.scale[i] / self.objective_scale;
            }
        }
        h
    }

    /// The QP model: the exact Hessian of the Lagrangian `f + lambda' c` in
    /// the scaled variables (the constraints are curved in the durations
    /// only), with the eigenvalues of its duration block raised to
    /// [`CURVATURE_FLOOR`] times the largest magnitude so that the QP is
    /// convex, as Clarabel requires.
    pub(super) fn model_hessian(&self, e: &Evaluation, lambda: &[f64]) -> Mat<f64> {
        let d = self.layout.durations();
        let mut w = self.objective_hessian();
        let block = Mat::from_fn(d, d, |i, j| {
            w[(i, j)]
                + e.curvature
                    .iter()
                    .zip(lambda)
                    .map(|(h, l)| l * h[i][j])
                    .sum::<f64>()
        });
        let (values, vectors) = symmetric_eigen(block.as_ref());
        let largest = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let floor = CURVATURE_FLOOR * largest.max(MIN_CURVATURE_SCALE);
        let raised: Vec<f64> = values.iter().map(|&v| v.max(floor)).collect();
        for i in 0..d {
            for j in 0..d {
                w[(i, j)] = (0..d)
                    .map(|k| vectors[(i, k)] * raised[k] * vectors[(j, k)])
                    .sum();
            }
        }
        w
    }
}

/// Clarabel's status as this crate's [`QpStatus`].
fn qp_status(status: SolverStatus) -> QpStatus {
    match status {
        SolverStatus::Unsolved => QpStatus::Unsolved,
        SolverStatus::PrimalInfeasible => QpStatus::PrimalInfeasible,
        SolverStatus::DualInfeasible => QpStatus::DualInfeasible,
        SolverStatus::AlmostSolved => QpStatus::AlmostSolved,
        SolverStatus::AlmostPrimalInfeasible => QpStatus::AlmostPrimalInfeasible,
        SolverStatus::AlmostDualInfeasible => QpStatus::AlmostDualInfeasible,
        SolverStatus::MaxIterations => QpStatus::MaxIterations,
        SolverStatus::MaxTime => QpStatus::MaxTime,
        SolverStatus::NumericalError => QpStatus::NumericalError,
        SolverStatus::InsufficientProgress => QpStatus::InsufficientProgress,
        _ => QpStatus::Other,
    }
}
