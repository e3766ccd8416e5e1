//! The optimizer's small dense linear algebra.

// Dense small-matrix code reads best with explicit row/column indices.
#![allow(clippy::needless_range_loop)]

use clarabel::algebra::CscMatrix;
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef, Side};

use super::Evaluation;

/// Eigenvalues (nondecreasing) and eigenvectors (columns) of a symmetric
/// matrix, by faer's self-adjoint eigendecomposition. Should faer report no
/// convergence (it does not on the optimizer's small, finite matrices), the
/// diagonal and the unit vectors stand in: the convexification then raises
/// the diagonal, which keeps the quadratic model convex.
pub(super) fn symmetric_eigen(a: MatRef<'_, f64>) -> (Vec<f64>, Mat<f64>) {
    let n = a.nrows();
    match a.self_adjoint_eigen(Side::Lower) {
        Ok(evd) => {
            let s = evd.S();
            ((0..n).map(|i| s[i]).collect(), evd.U().to_owned())
        }
        Err(_) => ((0..n).map(|i| a[(i, i)]).collect(), Mat::identity(n, n)),
    }
}

/// The least-norm Newton step on the variables `free` for `c + J d = 0`:
/// `d_F = J_F' w` with `(J_F J_F') w = -c`; `None` when that is singular.
pub(super) fn minimal_norm_step(e: &Evaluation, free: &[usize], n: usize) -> Option<Vec<f64>> {
    least_norm_step(e.jacobian.as_ref(), &e.constraints, free, n)
}

/// A diagonal entry of `R` at most this fraction of the largest entry of
/// `J_F` makes [`least_norm_step`] call `J_F` rank-deficient (the square
/// root of [`SINGULAR_PIVOT`], since `R' R = J_F J_F'`).
const RANK_DEFICIENT: f64 = 1e-9;

/// The least-norm solution on the variables `free` of `c + J d = 0`, by
/// faer's Householder QR of `J_F'` (`J_F' = Q R`, so `d_F = Q R^-T (-c)`):
/// the normal matrix `J_F J_F'` is never formed, which keeps the step
/// accurate where `J_F` is ill-conditioned (its condition number, not its
/// square). `None` when `J_F` has fewer columns than rows or is
/// rank-deficient.
pub(super) fn least_norm_step(
    jacobian: MatRef<'_, f64>,
    constraints: &[f64],
    free: &[usize],
    n: usize,
) -> Option<Vec<f64>> {
    let m = constraints.len();
    if free.len() < m {
        return None;
    }
    let transposed = Mat::from_fn(free.len(), m, |r, c| jacobian[(c, free[r])]);
    let scale = (0..m)
        .flat_map(|c| free.iter().map(move |&i| jacobian[(c, i)].abs()))
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    let qr = transposed.qr();
    let r = qr.thin_R();
    // R' w = -c by forward substitution (R is m x m upper triangular)
    let mut w = vec![0.0; m];
    for i in 0..m {
        let diagonal = r[(i, i)];
        if diagonal.is_nan() || diagonal.abs() <= RANK_DEFICIENT * scale {
            return None;
        }
        let known: f64 = (0..i).map(|k| r[(k, i)] * w[k]).sum();
        w[i] = (-constraints[i] - known) / diagonal;
    }
    let q = qr.compute_thin_Q();
    let mut d = vec![0.0; n];
    for (row, &i) in free.iter().enumerate() {
        d[i] = (0..m).map(|k| q[(row, k)] * w[k]).sum();
    }
    Some(d)
}

/// A pivot below this fraction of the matrix's largest entry makes
/// [`solve_dense`] call the matrix singular.
const SINGULAR_PIVOT: f64 = 1e-18;

/// Solves `a x = b` in place by faer's LU with partial pivoting; false (and
/// `b` untouched) when `a` is numerically singular: a pivot of `U` at most
/// [`SINGULAR_PIVOT`] times the largest entry of `a`.
pub(super) fn solve_dense(a: MatRef<'_, f64>, b: &mut [f64]) -> bool {
    let n = b.len();
    let scale = (0..n)
        .flat_map(|i| (0..n).map(move |j| a[(i, j)].abs()))
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    let lu = a.partial_piv_lu();
    let u = lu.U();
    if (0..n).any(|i| {
        let pivot = u[(i, i)].abs();
        pivot.is_nan() || pivot <= SINGULAR_PIVOT * scale
    }) {
        return false;
    }
    let mut rhs = Mat::from_fn(n, 1, |i, _| b[i]);
    lu.solve_in_place(rhs.as_mut());
    for (i, v) in b.iter_mut().enumerate() {
        *v = rhs[(i, 0)];
    }
    true
}

/// A CSC matrix from its columns' `(row, value)` entries (rows ascending).
pub(super) fn columns_to_csc(rows: usize, columns: Vec<Vec<(usize, f64)>>) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(columns.len() + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    let cols = columns.len();
    for column in columns {
        for (r, v) in column {
            rowval.push(r);
            nzval.push(v);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(rows, cols, colptr, rowval, nzval)
}

pub(super) fn l1(v: &[f64]) -> f64 {
    v.iter().map(|x| x.abs()).sum()
}

pub(super) fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The gradient of the Lagrangian's smooth part, `g + J' lambda`.
pub(super) fn lagrangian_gradient(e: &Evaluation, lambda: &[f64]) -> Vec<f64> {
    let mut out = e.gradient.clone();
    for (k, &l) in lambda.iter().enumerate() {
        for (i, o) in out.iter_mut().enumerate() {
            *o += l * e.jacobian[(k, i)];
        }
    }
    out
}
