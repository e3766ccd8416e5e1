//! Polishing a converged SQP point onto the constraints and the active
//! bounds, trying nearby bound combinations, restoration of feasibility,
//! and the KKT test.

// Dense small-matrix code reads best with explicit row/column indices.
#![allow(clippy::needless_range_loop)]

use super::linalg::*;
use super::*;
use crate::error::MintimeError;

impl Problem<'_> {
    /// Fixes the variables on (or within `reach` of) a bound, or whose
    /// bound has a QP multiplier above [`ACTIVE_DUAL`] (`bound_duals` may be
    /// empty: distance alone), and
    /// solves `c(y) = 0` for the rest by minimal-norm Newton steps. `None`
    /// when the reduced system is singular or a step leaves the bounds.
    pub(super) fn polish(
        &self,
        y: &[f64],
        bound_duals: &[f64],
        reach: f64,
    ) -> Result<Option<(Vec<f64>, Evaluation)>, MintimeError> {
        let mut fix = vec![None; y.len()];
        for i in 0..y.len() {
            let (to_lower, to_upper) = (y[i] - self.lower[i], self.upper[i] - y[i]);
            let supported = bound_duals.get(i).is_some_and(|&d| d > ACTIVE_DUAL);
            if to_lower <= reach || (supported && to_lower <= to_upper) {
                fix[i] = Some(self.lower[i]);
            } else if to_upper <= reach || supported {
                fix[i] = Some(self.upper[i]);
            }
        }
        self.polish_fixed(y, &fix)
    }

    /// Holds the variables with `fix[i] = Some(bound)` at that bound and
    /// solves `c(y) = 0` for the rest by minimal-norm Newton steps. `None`
    /// when the reduced system is singular or a step leaves the bounds.
    pub(super) fn polish_fixed(
        &self,
        y: &[f64],
        fix: &[Option<f64>],
    ) -> Result<Option<(Vec<f64>, Evaluation)>, MintimeError> {
        let mut y = y.to_vec();
        let mut free = Vec::new();
        for i in 0..y.len() {
            match fix[i] {
                Some(bound) => y[i] = bound,
                None => free.push(i),
            }
        }
        let mut e = self.evaluate(&y)?;
        for _ in 0..POLISH_ITERATIONS {
            let violation = max_abs(&e.constraints);
            if violation <= 1e-15 {
                break;
            }
            let Some(d) = minimal_norm_step(&e, &free, y.len()) else {
                return Ok(None);
            };
            let mut trial = y.clone();
            for &i in &free {
                trial[i] += d[i];
                if trial[i] < self.lower[i] || trial[i] > self.upper[i] {
                    return Ok(None);
                }
            }
            let next = self.evaluate(&trial)?;
            if max_abs(&next.constraints) >= violation {
                // no progress: keep the better point
                break;
            }
            y = trial;
            e = next;
        }
        Ok(Some((y, e)))
    }
}

impl Problem<'_> {
    /// Where the iterate sits near several bounds at once (a tiny hold next
    /// to a reached cap trades off against the cap along the constraints, and
    /// the SQP steps stall there), tries every combination of those bounds
    /// as the active set and keeps the feasible first-order point with the
    /// lowest objective.
    pub(super) fn polish_combinations(
        &self,
        y: &[f64],
        tolerance: f64,
    ) -> Result<Option<(Vec<f64>, f64)>, MintimeError> {
        let near: Vec<(usize, f64)> = (0..y.len())
            .filter_map(|i| {
                let (to_lower, to_upper) = (y[i] - self.lower[i], self.upper[i] - y[i]);
                if to_lower <= COMBINATION_REACH {
                    Some((i, self.lower[i]))
                } else if to_upper <= COMBINATION_REACH {
                    Some((i, self.upper[i]))
                } else {
                    None
                }
            })
            .collect();
        if near.is_empty() || near.len() > MAX_COMBINATION_BOUNDS {
            return Ok(None);
        }
        let mut best: Option<(Vec<f64>, f64, f64)> = None;
        for mask in 0u32..(1u32 << near.len()) {
            let mut fix = vec![None; y.len()];
            for (bit, &(i, bound)) in near.iter().enumerate() {
                if mask & (1 << bit) != 0 {
                    fix[i] = Some(bound);
                }
            }
            if let Some((polished, ep)) = self.polish_fixed(y, &fix)? {
                let v = max_abs(&ep.constraints);
                if v <= tolerance
                    && self.is_kkt_point(&polished, &ep)
                    && best.as_ref().is_none_or(|b| ep.objective < b.2)
                {
                    best = Some((polished, v, ep.objective));
                }
            }
        }
        Ok(best.map(|(p, v, _)| (p, v)))
    }
}

impl Problem<'_> {
    /// Multiplies every duration by the one factor that makes the final
    /// position `S`: the position is homogeneous of degree `n` in the
    /// durations (each `A_d` of degree `d`, each section duration of degree
    /// 1), so the factor is `(S / position)^(1/n)`. The peaks and the cruise
    /// velocity are left where they are.
    pub(super) fn stretch_to_distance(&self, mut y: Vec<f64>) -> Result<Vec<f64>, MintimeError> {
        let e = self.evaluate(&y)?;
        // the last constraint is (position - S) / S
        let covered = 1.0 + e.constraints[e.constraints.len() - 1];
        if covered > 0.0 && covered.is_finite() {
            let factor = covered.powf(-1.0 / self.layout.order as f64);
            for v in &mut y[..self.layout.durations()] {
                *v *= factor;
            }
        }
        Ok(y)
    }
}

impl Problem<'_> {
    /// Damped minimal-norm Newton steps on `c(y) = 0` (variables on a lower
    /// bound held there), halving each step until `||c||_1` decreases. Returns
    /// the best point found; the SQP phase takes it from there.
    pub(super) fn restore(&self, mut y: Vec<f64>) -> Result<Vec<f64>, MintimeError> {
        let mut e = self.evaluate(&y)?;
        for _ in 0..RESTORE_ITERATIONS {
            let norm = l1(&e.constraints);
            if max_abs(&e.constraints) <= 1e-12 {
                break;
            }
            let free: Vec<usize> = (0..y.len())
                .filter(|&i| y[i] > self.lower[i] && y[i] < self.upper[i])
                .collect();
            let Some(d) = minimal_norm_step(&e, &free, y.len()) else {
                break;
            };
            let mut alpha = 1.0;
            let accepted = loop {
                let trial: Vec<f64> = y
                    .iter()
                    .zip(&d)
                    .enumerate()
                    .map(|(i, (yi, di))| (yi + alpha * di).clamp(self.lower[i], self.upper[i]))
                    .collect();
                let et = self.evaluate(&trial)?;
                if l1(&et.constraints) < (1.0 - 1e-4 * alpha) * norm {
                    break Some((trial, et));
                }
                alpha *= 0.5;
                if alpha < MIN_STEP {
                    break None;
                }
            };
            match accepted {
                Some((trial, et)) => {
                    y = trial;
                    e = et;
                }
                None => break,
            }
        }
        Ok(y)
    }
}

impl Problem<'_> {
    /// First-order optimality at a feasible point: multipliers by least
    /// squares on the variables off their bounds, then the sign of the
    /// reduced gradient of every variable on a bound.
    pub(super) fn is_kkt_point(&self, y: &[f64], e: &Evaluation) -> bool {
        let m = e.constraints.len();
        let at_lower = |i: usize| y[i] <= self.lower[i];
        let at_upper = |i: usize| y[i] >= self.upper[i];
        let free: Vec<usize> = (0..y.len())
            .filter(|&i| !at_lower(i) && !at_upper(i))
            .collect();
        let normal = Mat::from_fn(m, m, |r, c| {
            let v: f64 = free
                .iter()
                .map(|&i| e.jacobian[(r, i)] * e.jacobian[(c, i)])
                .sum();
            if r == c {
                v + 1e-14
            } else {
                v
            }
        });
        let mut lambda: Vec<f64> = (0..m)
            .map(|r| {
                -free
                    .iter()
                    .map(|&i| e.jacobian[(r, i)] * e.gradient[i])
                    .sum::<f64>()
            })
            .collect();
        if !solve_dense(normal.as_ref(), &mut lambda) {
            return false;
        }
        let scale = max_abs(&e.gradient).max(1.0);
        let reduced = lagrangian_gradient(e, &lambda);
        (0..y.len()).all(|i| {
            let g = reduced[i] / scale;
            if at_lower(i) {
                g >= -KKT_TOLERANCE
            } else if at_upper(i) {
                g <= KKT_TOLERANCE
            } else {
                g.abs() <= KKT_TOLERANCE
            }
        })
    }
}
