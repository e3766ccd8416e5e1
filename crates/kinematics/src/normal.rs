//! The damped normal equations both solvers need,
//! `(J J^T + damping I) y = rhs` for a 6 x n Jacobian, on faer's Cholesky
//! with its workspace sized once: no allocation per solve.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{
    cholesky_in_place, cholesky_in_place_scratch, LltRegularization,
};
use faer::linalg::cholesky::llt::solve::solve_in_place;
use faer::{Accum, Mat, Par};
use nalgebra::{Matrix6xX, Vector6};

/// A solver of `(J J^T + damping I) y = rhs` (6 x 6), reused every tick.
pub(crate) struct DampedNormal {
    normal: Mat<f64>,
    factor: Mat<f64>,
    rhs: Mat<f64>,
    buffer: MemBuffer,
}

impl Clone for DampedNormal {
    /// A fresh workspace of the same size (the contents are scratch).
    fn clone(&self) -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for DampedNormal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DampedNormal").finish_non_exhaustive()
    }
}

impl DampedNormal {
    pub(crate) fn new() -> Self {
        Self {
            normal: Mat::zeros(6, 6),
            factor: Mat::zeros(6, 6),
            rhs: Mat::zeros(6, 1),
            buffer: MemBuffer::new(cholesky_in_place_scratch::<f64>(
                6,
                Par::Seq,
                Default::default(),
            )),
        }
    }

    /// `J J^T` into the normal matrix.
    pub(crate) fn set_gram(&mut self, jacobian: &Matrix6xX<f64>) {
        let view = faer::MatRef::from_column_major_slice(jacobian.as_slice(), 6, jacobian.ncols());
        faer::linalg::matmul::matmul(
            self.normal.as_mut(),
            Accum::Replace,
            view,
            view.transpose(),
            1.0,
            Par::Seq,
        );
    }

    /// `sqrt(det(J J^T))` of the current normal matrix, from a Cholesky
    /// factor of a copy (0 when it is not positive definite). Does not
    /// change the normal matrix; does not allocate.
    pub(crate) fn manipulability(&mut self) -> f64 {
        self.factor.copy_from(self.normal.as_ref());
        let stack = MemStack::new(&mut self.buffer);
        let factored = cholesky_in_place(
            self.factor.as_mut(),
            LltRegularization::default(),
            Par::Seq,
            stack,
            Default::default(),
        );
        match factored {
            Ok(_) => (0..6).map(|i| self.factor[(i, i)]).product(),
            Err(_) => 0.0,
        }
    }

    /// Add `damping` to the diagonal, then solve for `y` with `rhs`; `y = 0`
    /// when the factorisation fails (only on overflow: the damped matrix is
    /// positive definite), so the caller's step is void rather than NaN.
    pub(crate) fn solve(&mut self, damping: f64, rhs: &Vector6<f64>) -> Vector6<f64> {
        for r in 0..6 {
            self.normal[(r, r)] += damping;
            self.rhs[(r, 0)] = rhs[r];
        }
        let stack = MemStack::new(&mut self.buffer);
        if cholesky_in_place(
            self.normal.as_mut(),
            LltRegularization::default(),
            Par::Seq,
            stack,
            Default::default(),
        )
        .is_err()
        {
            return Vector6::zeros();
        }
        solve_in_place(self.normal.as_ref(), self.rhs.as_mut(), Par::Seq, stack);
        Vector6::from_fn(|r, _| self.rhs[(r, 0)])
    }
}
