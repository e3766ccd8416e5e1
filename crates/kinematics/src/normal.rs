//! The damped normal equations both solvers need,
//! `(J J^T + damping I) y = rhs` for a 6 x n Jacobian: nalgebra's
//! fixed-size 6 x 6 Cholesky, on the stack, so no solve allocates.

use nalgebra::{Matrix6, Matrix6xX, Vector6};

/// A solver of `(J J^T + damping I) y = rhs` (6 x 6), reused every tick.
#[derive(Clone, Debug, Default)]
pub(crate) struct DampedNormal {
    normal: Matrix6<f64>,
}

impl DampedNormal {
    pub(crate) fn new() -> Self {
        Self::default()
    }

    /// `J J^T` into the normal matrix (rank-one updates: no temporary).
    pub(crate) fn set_gram(&mut self, jacobian: &Matrix6xX<f64>) {
        self.normal.fill(0.0);
        for column in jacobian.column_iter() {
            self.normal.ger(1.0, &column, &column, 1.0);
        }
    }

    /// `J W^-1 J^T` into the normal matrix, `inverse_weights` the diagonal
    /// of `W^-1` (one per column).
    pub(crate) fn set_weighted_gram(&mut self, jacobian: &Matrix6xX<f64>, inverse_weights: &[f64]) {
        self.normal.fill(0.0);
        for (column, &w) in jacobian.column_iter().zip(inverse_weights) {
            self.normal.ger(w, &column, &column, 1.0);
        }
    }

    /// `sqrt(det(J J^T))`: the product of the Cholesky factor's diagonal (0
    /// when the matrix is not positive definite).
    pub(crate) fn manipulability(&self) -> f64 {
        self.normal
            .cholesky()
            .map_or(0.0, |l| l.l_dirty().diagonal().product())
    }

    /// `y` with `(J J^T + damping I) y = rhs`; `y = 0` when the
    /// factorisation fails (only on overflow: the damped matrix is positive
    /// definite), so the caller's step is void rather than NaN.
    pub(crate) fn solve(&self, damping: f64, rhs: &Vector6<f64>) -> Vector6<f64> {
        let mut damped = self.normal;
        for r in 0..6 {
            damped[(r, r)] += damping;
        }
        damped
            .cholesky()
            .map_or_else(Vector6::zeros, |l| l.solve(rhs))
    }
}
