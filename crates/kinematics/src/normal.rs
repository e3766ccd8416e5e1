//! The damped normal equations both solvers need,
//! `(J J^T + damping I) y = rhs` for a 6 x n Jacobian: nalgebra's
//! fixed-size 6 x 6 Cholesky, on the stack, so no solve allocates.

use nalgebra::{Cholesky, Matrix6, Matrix6xX, Vector6, U6};

/// A solver of `(J J^T + damping I) y = rhs` (6 x 6), reused every tick.
#[derive(Clone, Debug, Default)]
pub(crate) struct DampedNormal {
    normal: Matrix6<f64>,
    /// The factor of the damped matrix of the last [`Self::factor_for`].
    factor: Option<Cholesky<f64, U6>>,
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

    /// `y` with `(J J^T + damping I) y = rhs`; `y = 0` when the
    /// factorisation fails (only on overflow: the damped matrix is positive
    /// definite), so the caller's step is void rather than NaN.
    pub(crate) fn solve(&self, damping: f64, rhs: &Vector6<f64>) -> Vector6<f64> {
        Self::damped_factor(&self.normal, damping).map_or_else(Vector6::zeros, |l| l.solve(rhs))
    }

    /// The manipulability `sqrt(det(J J^T))` (the product of the Cholesky
    /// factor's diagonal; 0 when the matrix is not positive definite) and
    /// the damping `damping_of` gives it, the damped matrix factored for
    /// [`Self::solve_factored`]: undamped, the manipulability's own factor
    /// (the same matrix: one factorisation a tick, not two).
    pub(crate) fn factor_for(&mut self, damping_of: impl Fn(f64) -> f64) -> (f64, f64) {
        let plain = self.normal.cholesky();
        let manipulability = plain
            .as_ref()
            .map_or(0.0, |l| l.l_dirty().diagonal().product());
        let damping = damping_of(manipulability);
        self.factor = if damping == 0.0 {
            plain
        } else {
            Self::damped_factor(&self.normal, damping)
        };
        (manipulability, damping)
    }

    /// `y` with `(J J^T + damping I) y = rhs` for the damping of the last
    /// [`Self::factor_for`] (`y = 0` without a factor).
    pub(crate) fn solve_factored(&self, rhs: &Vector6<f64>) -> Vector6<f64> {
        self.factor
            .as_ref()
            .map_or_else(Vector6::zeros, |l| l.solve(rhs))
    }

    /// The inverse of the factored damped normal matrix (zeros when it
    /// could not be factored, as [`Self::solve_factored`] answers).
    pub(crate) fn inverse_factored(&self) -> Matrix6<f64> {
        self.factor
            .as_ref()
            .map_or_else(Matrix6::zeros, |l| l.inverse())
    }

    fn damped_factor(normal: &Matrix6<f64>, damping: f64) -> Option<Cholesky<f64, U6>> {
        let mut damped = *normal;
        for r in 0..6 {
            damped[(r, r)] += damping;
        }
        damped.cholesky()
    }
}
