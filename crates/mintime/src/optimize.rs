//! Algorithm 2: the optimization of paper section III-C (eqs. 22-27),
//! generalised to order `n` and solved by SQP whose quadratic subproblems go
//! to Clarabel.

// Dense small-matrix code reads best with explicit row/column indices.
#![allow(clippy::needless_range_loop)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use waiter_scurve::{
    quantities_with_hessians, FreeDurations, SecondOrder, Section, MAX_FREE_DURATIONS,
};

use crate::error::{Field, MintimeError};
use crate::exact::minimum_time;
use crate::request::{levels, Method, Reached, Request, Solution};

/// The largest scaled constraint violation a converged solution may have.
pub const CONSTRAINT_TOLERANCE: f64 = 1e-10;

/// The objective of [`optimize`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Objective {
    /// The total duration of the profile (every segment counted, so
    /// `T01` twice for `n = 3`): the true minimum-time objective.
    TotalDuration,
    /// Eq. 23 as printed: the sum of the *distinct* free intervals
    /// (`T01 + T12 + T34 + T45 + T56` for `n = 3`), which counts each mirrored
    /// rise once and so is not the total duration.
    DistinctIntervals,
    /// Eq. 24 as printed (Algorithm 2's objective): the sum of the squared
    /// distinct intervals plus `R (A1^2 + A2^2)`, with `A1`, `A2` the reached
    /// layer-2 peaks. A larger `R` trades time for lower accelerations.
    TimeEffort {
        /// The weight `R` (s^2 per (m/s^2)^2), `>= 0`.
        weight: f64,
    },
}

/// Settings of [`optimize`]; `Default` gives the documented defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizeSettings {
    /// What to minimise. Default: [`Objective::TotalDuration`].
    pub objective: Objective,
    /// SQP iteration limit. Default: 200.
    pub max_iterations: usize,
    /// Converged when the largest scaled constraint violation is at most
    /// this... Default: [`CONSTRAINT_TOLERANCE`] (1e-10).
    pub constraint_tolerance: f64,
    /// ... and the scaled step is at most this. Default: 1e-9.
    pub step_tolerance: f64,
    /// The paper's initial value of every free duration, seconds. Default: 0.1.
    pub initial_duration: f64,
}

impl Default for OptimizeSettings {
    fn default() -> Self {
        Self {
            objective: Objective::TotalDuration,
            max_iterations: 200,
            constraint_tolerance: CONSTRAINT_TOLERANCE,
            step_tolerance: 1e-9,
            initial_duration: 0.1,
        }
    }
}

/// Once the SQP iterate's scaled constraint violation is at most this...
/// the active bounds are fixed and the equality constraints are solved by Newton
/// on the remaining variables ("polishing"), which removes the interior-point
/// solver's last digits of slack from the bounds.
const POLISH_VIOLATION: f64 = 1e-6;
/// ... and the scaled QP step at most this.
const POLISH_STEP: f64 = 1e-3;
/// A polished point is accepted as optimal when the Lagrangian's gradient
/// on its free variables is at most this (relative to the objective's
/// gradient) and every fixed bound's multiplier has the right sign to within
/// it.
const KKT_TOLERANCE: f64 = 1e-7;
/// A scaled variable this close to a bound counts as on it when polishing;
/// each distance is tried in turn, and a polished point is kept only if it
/// is feasible and passes the first-order optimality check.
const POLISH_REACH: [f64; 3] = [1e-9, 1e-6, 1e-4];
/// A bound whose QP multiplier exceeds this counts as active when polishing.
const ACTIVE_DUAL: f64 = 1e-6;
/// Scaled distance to a bound within which [`Problem::polish_combinations`]
/// treats the bound as possibly active.
const COMBINATION_REACH: f64 = 1e-3;
/// At most this many near bounds are combined (`2^k` polishes).
const MAX_COMBINATION_BOUNDS: usize = 8;
/// Newton iterations allowed to polishing.
const POLISH_ITERATIONS: usize = 30;

/// Armijo constant of the merit-function line search.
const ARMIJO: f64 = 1e-4;
/// Smallest line-search step before the step is taken anyway.
const MIN_STEP: f64 = 1e-12;
/// Weight of the elastic slacks of the QP subproblem: large enough that they
/// are zero whenever the linearised constraints can be met.
const QP_PENALTY: f64 = 1e6;
/// The widest trust box: bound on each scaled component of a QP step (the
/// scaled variables are O(1) at the caps). The box shrinks to twice an
/// accepted backtracked step and doubles after full steps that reach it.
const QP_RADIUS: f64 = 10.0;
/// The smallest trust box the QP steps shrink to.
const MIN_RADIUS: f64 = 1e-9;
/// A vanishing QP step counts as convergence only inside a trust box at
/// least this wide (a tinier box makes every step tiny).
const CONVERGED_RADIUS: f64 = 1e-2;
/// The QP model's eigenvalues are at least this times the largest one's
/// magnitude...
const CURVATURE_FLOOR: f64 = 1e-8;
/// ... or this times [`CURVATURE_FLOOR`] when all are smaller.
const MIN_CURVATURE_SCALE: f64 = 1e-3;
/// Newton iterations allowed to the feasibility phase.
const RESTORE_ITERATIONS: usize = 100;

/// The layout of the optimization variables of an order-`n` request:
/// speed-up holds, cruise, braking holds (the paper's free durations), the
/// reached peaks of layers `2..n-1` in each section, and the cruise velocity.
struct Layout {
    order: usize,
    holds: usize,
    peaks: usize,
}

impl Layout {
    fn new(order: usize) -> Self {
        Self {
            order,
            holds: levels(order),
            peaks: order.saturating_sub(2),
        }
    }
    fn durations(&self) -> usize {
        2 * self.holds + 1
    }
    fn peak_up(&self, i: usize) -> usize {
        self.durations() + i
    }
    fn peak_down(&self, i: usize) -> usize {
        self.durations() + self.peaks + i
    }
    fn velocity(&self) -> usize {
        self.durations() + 2 * self.peaks
    }
    fn len(&self) -> usize {
        self.velocity() + 1
    }
    fn constraints(&self) -> usize {
        2 * self.peaks + 3
    }
    fn free(&self, z: &[f64]) -> FreeDurations {
        let h = self.holds;
        FreeDurations {
            speed_up: z[..h].iter().map(|v| v.max(0.0)).collect(),
            cruise: z[h].max(0.0),
            braking: z[h + 1..2 * h + 1].iter().map(|v| v.max(0.0)).collect(),
        }
    }
}

/// A QP subproblem's solution: the step, the equality multipliers and each
/// variable's bound multiplier.
type QpStep = (Vec<f64>, Vec<f64>, Vec<f64>);

/// Values and gradients (with respect to the scaled variables) at a point.
struct Evaluation {
    objective: f64,
    gradient: Vec<f64>,
    constraints: Vec<f64>,
    jacobian: Vec<Vec<f64>>,
    /// Each constraint's Hessian with respect to the scaled durations.
    curvature: Vec<[[f64; MAX_FREE_DURATIONS]; MAX_FREE_DURATIONS]>,
}

struct Problem<'a> {
    request: &'a Request,
    layout: Layout,
    objective: Objective,
    /// Physical value of one unit of each scaled variable.
    scale: Vec<f64>,
    /// The time scale: the longest time one cap alone implies.
    time: f64,
    lower: Vec<f64>,
    upper: Vec<f64>,
    objective_scale: f64,
}

impl<'a> Problem<'a> {
    fn new(request: &'a Request, objective: Objective) -> Self {
        let layout = Layout::new(request.order);
        // The time scale: the longest of the times each cap alone implies,
        // `(S / cap_k)^(1/k)` for layer k (S / V for the velocity), so that
        // short moves that reach no cap are scaled by the top layer.
        let mut time = request.distance / request.velocity;
        for (i, caps) in request.layers.iter().enumerate() {
            let k = (i + 2) as f64;
            time = time.max((request.distance / caps.speed_up.min(caps.braking)).powf(1.0 / k));
        }
        if request.order >= 2 {
            time = time
                .max((request.distance / request.top_magnitude()).powf(1.0 / request.order as f64));
        }
        let mut scale = vec![time; layout.len()];
        if request.order >= 2 {
            // each hold by the time its layer takes to reach its cap at the
            // cap of the layer above, h_s ~ cap_{n-1-s} / cap_{n-s}: the
            // innermost rise of a high order is orders of magnitude shorter
            // than the move, and one time scale for all would leave the QP
            // badly conditioned
            let n = request.order;
            let cap = |k: usize, up: bool| -> f64 {
                if k == n {
                    request.top_magnitude()
                } else if k == 1 {
                    request.velocity
                } else {
                    let c = request.layers[k - 2];
                    if up {
                        c.speed_up
                    } else {
                        c.braking
                    }
                }
            };
            for s in 0..layout.holds {
                let k = n - 1 - s;
                scale[s] = cap(k, true) / cap(k + 1, true);
                scale[layout.holds + 1 + s] = cap(k, false) / cap(k + 1, false);
            }
        }
        let mut upper = vec![f64::INFINITY; layout.len()];
        for i in 0..layout.peaks {
            scale[layout.peak_up(i)] = request.layers[i].speed_up;
            scale[layout.peak_down(i)] = request.layers[i].braking;
            upper[layout.peak_up(i)] = 1.0;
            upper[layout.peak_down(i)] = 1.0;
        }
        scale[layout.velocity()] = request.velocity;
        upper[layout.velocity()] = 1.0;
        let objective_scale = match objective {
            Objective::TimeEffort { .. } => time * time,
            _ => time,
        };
        Self {
            request,
            time,
            lower: vec![0.0; layout.len()],
            upper,
            layout,
            objective,
            scale,
            objective_scale,
        }
    }

    fn evaluate(&self, y: &[f64]) -> Result<Evaluation, MintimeError> {
        let l = &self.layout;
        let z: Vec<f64> = y.iter().zip(&self.scale).map(|(a, b)| a * b).collect();
        let free = l.free(&z);
        let q = quantities_with_hessians(l.order, self.request.top_magnitude(), &free)?;
        let n = l.len();
        let d = l.durations();
        let mut constraints = Vec::with_capacity(l.constraints());
        let mut jacobian = Vec::with_capacity(l.constraints());
        let mut curvature = Vec::with_capacity(l.constraints());
        // One constraint `(quantity - z[var]) / norm`, its gradient and
        // Hessian with respect to the scaled variables (the quantities
        // depend on the durations only; every duration has the time scale).
        let mut push = |quantity: &SecondOrder, var: Option<usize>, norm: f64| {
            let mut value = quantity.value;
            let mut row = vec![0.0; n];
            for i in 0..d {
                row[i] = quantity.gradient[i] * self.scale[i] / norm;
            }
            if let Some(v) = var {
                value -= z[v];
                row[v] -= self.scale[v] / norm;
            }
            let mut h = [[0.0; MAX_FREE_DURATIONS]; MAX_FREE_DURATIONS];
            for i in 0..d {
                for j in 0..d {
                    h[i][j] = quantity.hessian[i][j] * self.scale[i] * self.scale[j] / norm;
                }
            }
            constraints.push(value / norm);
            jacobian.push(row);
            curvature.push(h);
        };
        // layers 1..order-1 (index layer - 1) exist for every order >= 2
        let (up, down) = (q.peaks(Section::SpeedUp), q.peaks(Section::Braking));
        let peak = |layer: usize, section: Section| match section {
            Section::Braking => &down[layer - 1],
            _ => &up[layer - 1],
        };
        for i in 0..l.peaks {
            let layer = i + 2;
            push(
                peak(layer, Section::SpeedUp),
                Some(l.peak_up(i)),
                self.scale[l.peak_up(i)],
            );
            push(
                peak(layer, Section::Braking),
                Some(l.peak_down(i)),
                self.scale[l.peak_down(i)],
            );
        }
        let v = self.request.velocity;
        push(peak(1, Section::SpeedUp), Some(l.velocity()), v);
        push(&q.final_velocity, None, v);
        let mut position = q.final_position;
        position.value -= self.request.distance;
        push(&position, None, self.request.distance);

        let (objective, gradient) = match self.objective {
            Objective::TotalDuration => {
                let mut g = vec![0.0; n];
                for i in 0..d {
                    g[i] = q.duration.gradient[i] * self.scale[i];
                }
                (q.duration.value, g)
            }
            Objective::DistinctIntervals => {
                let mut g = vec![0.0; n];
                for (i, gi) in g.iter_mut().enumerate().take(d) {
                    *gi = self.scale[i];
                }
                (z[..d].iter().sum(), g)
            }
            Objective::TimeEffort { weight } => {
                let mut g = vec![0.0; n];
                let mut f = 0.0;
                for i in 0..d {
                    f += z[i] * z[i];
                    g[i] = 2.0 * z[i] * self.scale[i];
                }
                if l.peaks > 0 {
                    for var in [l.peak_up(0), l.peak_down(0)] {
                        f += weight * z[var] * z[var];
                        g[var] = 2.0 * weight * z[var] * self.scale[var];
                    }
                }
                (f, g)
            }
        };
        Ok(Evaluation {
            objective: objective / self.objective_scale,
            gradient: gradient
                .into_iter()
                .map(|g| g / self.objective_scale)
                .collect(),
            constraints,
            jacobian,
            curvature,
        })
    }

    /// Solves the QP subproblem inside the trust box `|d_i| <= radius`:
    /// `min 1/2 d'Bd + g'd` subject to `J d = -c` and
    /// `lower <= y + d <= upper`, with Clarabel. When Clarabel finds that
    /// linearisation inconsistent with the box, or cannot solve it, the
    /// elastic (S-l1) form is solved instead, which is always feasible:
    /// `+ penalty * sum(p + q)` with `J d - p + q = -c`, `p, q >= 0`.
    /// Returns the step, the equality multipliers and each variable's bound
    /// multiplier.
    fn subproblem(
        &self,
        y: &[f64],
        b: &[Vec<f64>],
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
    fn solve_qp(
        &self,
        y: &[f64],
        b: &[Vec<f64>],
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
                if b[r][c] != 0.0 {
                    p_cols[c].push((r, b[r][c]));
                }
            }
        }
        let mut q = e.gradient.clone();
        q.resize(width, penalty.unwrap_or(0.0));
        // rows: m equalities, n lower bounds, n upper bounds, the slacks
        let rows = m + 2 * n + slacks;
        let mut a_cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); width];
        let mut rhs = Vec::with_capacity(rows);
        for (k, (row, &c)) in e.jacobian.iter().zip(&e.constraints).enumerate() {
            for (i, &v) in row.iter().enumerate() {
                if v != 0.0 {
                    a_cols[i].push((k, v));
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
            .map_err(|err| MintimeError::Solver {
                iteration,
                status: format!("settings rejected: {err}"),
            })?;
        let mut solver = DefaultSolver::new(&p, &q, &a, &rhs, &cones, settings).map_err(|err| {
            MintimeError::Solver {
                iteration,
                status: format!("setup failed: {err}"),
            }
        })?;
        solver.solve();
        let solution = &solver.solution;
        if solution.status != SolverStatus::Solved {
            return Err(MintimeError::Solver {
                iteration,
                status: format!("{:?}", solution.status),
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
}

impl Problem<'_> {
    /// Fixes the variables on (or within `reach` of) a bound, or whose
    /// bound has a QP multiplier above [`ACTIVE_DUAL`] (`bound_duals` may be
    /// empty: distance alone), and
    /// solves `c(y) = 0` for the rest by minimal-norm Newton steps. `None`
    /// when the reduced system is singular or a step leaves the bounds.
    fn polish(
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
    fn polish_fixed(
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
    fn polish_combinations(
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
    fn stretch_to_distance(&self, mut y: Vec<f64>) -> Result<Vec<f64>, MintimeError> {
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
    fn restore(&self, mut y: Vec<f64>) -> Result<Vec<f64>, MintimeError> {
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
    fn is_kkt_point(&self, y: &[f64], e: &Evaluation) -> bool {
        let m = e.constraints.len();
        let at_lower = |i: usize| y[i] <= self.lower[i];
        let at_upper = |i: usize| y[i] >= self.upper[i];
        let free: Vec<usize> = (0..y.len())
            .filter(|&i| !at_lower(i) && !at_upper(i))
            .collect();
        let mut normal: Vec<Vec<f64>> = (0..m)
            .map(|r| {
                (0..m)
                    .map(|c| {
                        let v: f64 = free
                            .iter()
                            .map(|&i| e.jacobian[r][i] * e.jacobian[c][i])
                            .sum();
                        if r == c {
                            v + 1e-14
                        } else {
                            v
                        }
                    })
                    .collect()
            })
            .collect();
        let mut lambda: Vec<f64> = (0..m)
            .map(|r| {
                -free
                    .iter()
                    .map(|&i| e.jacobian[r][i] * e.gradient[i])
                    .sum::<f64>()
            })
            .collect();
        if !solve_dense(&mut normal, &mut lambda) {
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

impl Problem<'_> {
    /// `y + alpha d`, clamped to the bounds.
    fn step(&self, y: &[f64], d: &[f64], alpha: f64) -> Vec<f64> {
        y.iter()
            .zip(d)
            .enumerate()
            .map(|(i, (yi, di))| (yi + alpha * di).clamp(self.lower[i], self.upper[i]))
            .collect()
    }

    /// The full step `full` corrected by the least-norm step back onto the
    /// linearised constraints, `J d_c = -c(full)` with the current Jacobian
    /// on the variables off their bounds; `None` when that is singular.
    fn second_order_correction(
        &self,
        e: &Evaluation,
        full: &[f64],
        e_full: &Evaluation,
    ) -> Result<Option<(Vec<f64>, Evaluation)>, MintimeError> {
        let free: Vec<usize> = (0..full.len())
            .filter(|&i| full[i] > self.lower[i] && full[i] < self.upper[i])
            .collect();
        let Some(dc) = least_norm_step(&e.jacobian, &e_full.constraints, &free, full.len()) else {
            return Ok(None);
        };
        let trial = self.step(full, &dc, 1.0);
        let et = self.evaluate(&trial)?;
        Ok(Some((trial, et)))
    }

    /// The objective's own Hessian in the scaled variables (zero but for
    /// eq. 24, whose Hessian is diagonal and constant).
    fn objective_hessian(&self) -> Vec<Vec<f64>> {
        let l = &self.layout;
        let n = l.len();
        let mut h = vec![vec![0.0; n]; n];
        if let Objective::TimeEffort { weight } = self.objective {
            for i in 0..n {
                let curvature = if i < l.durations() {
                    2.0
                } else if l.peaks > 0 && (i == l.peak_up(0) || i == l.peak_down(0)) {
                    2.0 * weight
                } else {
                    0.0
                };
                h[i][i] = curvature * self.scale[i] * self.scale[i] / self.objective_scale;
            }
        }
        h
    }

    /// The QP model: the exact Hessian of the Lagrangian `f + lambda' c` in
    /// the scaled variables (the constraints are curved in the durations
    /// only), with the eigenvalues of its duration block raised to
    /// [`CURVATURE_FLOOR`] times the largest magnitude so that the QP is
    /// convex, as Clarabel requires.
    fn model_hessian(&self, e: &Evaluation, lambda: &[f64]) -> Vec<Vec<f64>> {
        let d = self.layout.durations();
        let mut w = self.objective_hessian();
        let mut block = vec![vec![0.0; d]; d];
        for i in 0..d {
            for j in 0..d {
                block[i][j] = w[i][j]
                    + e.curvature
                        .iter()
                        .zip(lambda)
                        .map(|(h, l)| l * h[i][j])
                        .sum::<f64>();
            }
        }
        let (values, vectors) = symmetric_eigen(block);
        let largest = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let floor = CURVATURE_FLOOR * largest.max(MIN_CURVATURE_SCALE);
        let raised: Vec<f64> = values.iter().map(|&v| v.max(floor)).collect();
        for i in 0..d {
            for j in 0..d {
                w[i][j] = (0..d)
                    .map(|k| vectors[i][k] * raised[k] * vectors[j][k])
                    .sum();
            }
        }
        w
    }
}

/// Eigenvalues and eigenvectors (columns) of a symmetric matrix by cyclic
/// Jacobi rotations.
fn symmetric_eigen(mut a: Vec<Vec<f64>>) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = a.len();
    let mut v: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect();
    for _sweep in 0..50 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let diag: f64 = (0..n).map(|i| a[i][i] * a[i][i]).sum();
        if off <= 1e-30 * diag.max(f64::MIN_POSITIVE) {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let (vkp, vkq) = (v[k][p], v[k][q]);
                    v[k][p] = c * vkp - s * vkq;
                    v[k][q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| a[i][i]).collect(), v)
}

/// The least-norm Newton step on the variables `free` for `c + J d = 0`:
/// `d_F = J_F' w` with `(J_F J_F') w = -c`; `None` when that is singular.
fn minimal_norm_step(e: &Evaluation, free: &[usize], n: usize) -> Option<Vec<f64>> {
    least_norm_step(&e.jacobian, &e.constraints, free, n)
}

/// The least-norm solution on the variables `free` of `c + J d = 0`.
fn least_norm_step(
    jacobian: &[Vec<f64>],
    constraints: &[f64],
    free: &[usize],
    n: usize,
) -> Option<Vec<f64>> {
    let m = constraints.len();
    let mut normal: Vec<Vec<f64>> = (0..m)
        .map(|r| {
            (0..m)
                .map(|c| free.iter().map(|&i| jacobian[r][i] * jacobian[c][i]).sum())
                .collect()
        })
        .collect();
    let mut w: Vec<f64> = constraints.iter().map(|c| -c).collect();
    if !solve_dense(&mut normal, &mut w) {
        return None;
    }
    let mut d = vec![0.0; n];
    for &i in free {
        d[i] = (0..m).map(|r| jacobian[r][i] * w[r]).sum();
    }
    Some(d)
}

/// Solves `a x = b` in place (Gaussian elimination, partial pivoting);
/// false when `a` is numerically singular.
fn solve_dense(a: &mut [Vec<f64>], b: &mut [f64]) -> bool {
    let n = b.len();
    let scale = a
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        if a[pivot][col].abs() <= 1e-18 * scale {
            return false;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            for k in col..n {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    for col in (0..n).rev() {
        let mut v = b[col];
        for k in col + 1..n {
            v -= a[col][k] * b[k];
        }
        b[col] = v / a[col][col];
    }
    true
}

/// A CSC matrix from its columns' `(row, value)` entries (rows ascending).
fn columns_to_csc(rows: usize, columns: Vec<Vec<(usize, f64)>>) -> CscMatrix<f64> {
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

fn l1(v: &[f64]) -> f64 {
    v.iter().map(|x| x.abs()).sum()
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The gradient of the Lagrangian's smooth part, `g + J' lambda`.
fn lagrangian_gradient(e: &Evaluation, lambda: &[f64]) -> Vec<f64> {
    let mut out = e.gradient.clone();
    for (row, &l) in e.jacobian.iter().zip(lambda) {
        for (o, r) in out.iter_mut().zip(row) {
            *o += l * r;
        }
    }
    out
}

/// Plans by optimization (Algorithm 2, generalised): variables are the free
/// durations, the reached peaks of layers `2..n-1` in each section and, beyond
/// the paper, the cruise velocity `v_c <= V`; constraints are eq. 22
/// generalised (each reached peak equals the peak its rise times produce and
/// is at most its cap, the speed-up section ends at `v_c`, the braking
/// section at rest, the final position is `S`, durations are non-negative).
///
/// Solved by SQP: each quadratic subproblem (the Lagrangian's exact
/// Hessian, convexified, and the constraints linearised, both from the
/// closed-form quantities of `waiter-scurve`'s
/// [`quantities_with_hessians`]) goes to Clarabel, in its elastic form when
/// the linearisation is inconsistent; steps are accepted by an l1 merit
/// function with a second-order correction and backtracking. The start is
/// the paper's `x0 = [A1peak, A2peak, 0.1, ...]` (plus `v_c = V`), first
/// with its durations stretched by one factor to cover `S`, then as printed,
/// then restarts at fractions of the problem's time scale. Every Clarabel
/// status other than solved (after the elastic retry) is an error.
///
/// ```
/// use waiter_mintime::{optimize, OptimizeSettings, Request};
/// // Fig. 7: divide-and-concur fails here, the optimization does not
/// let s = optimize(&Request::jerk_limited(0.2, 0.8, 10.0, 15.0, 100.0), &OptimizeSettings::default())?;
/// assert!(s.reached.speed_up[0] < 10.0 && s.reached.braking[0] < 15.0);
/// assert!(s.constraint_violation.unwrap() <= 1e-10);
/// # Ok::<(), waiter_mintime::MintimeError>(())
/// ```
pub fn optimize(request: &Request, settings: &OptimizeSettings) -> Result<Solution, MintimeError> {
    request.validate()?;
    if let Objective::TimeEffort { weight } = settings.objective {
        if !(weight.is_finite() && weight >= 0.0) {
            return Err(MintimeError::InvalidField {
                field: Field::EffortWeight,
                value: weight,
                requirement: ">= 0",
            });
        }
    }
    if request.order == 1 {
        // A single cruise segment: nothing to optimise.
        let mut s = minimum_time(request)?;
        s.method = Method::Optimize;
        s.iterations = Some(0);
        s.constraint_violation = Some(0.0);
        return Ok(s);
    }
    let problem = Problem::new(request, settings.objective);
    // The paper's start first, its durations stretched by one factor to
    // cover S (a high-order profile of 0.1 s holds is far off), then as
    // printed; then, if SQP does not converge from those, starts whose
    // durations are fractions of the problem's time scale.
    let time_scale = problem.time;
    let mut starts = vec![
        (settings.initial_duration, true),
        (settings.initial_duration, false),
    ];
    starts.extend(RESTART_FRACTIONS.iter().map(|f| (f * time_scale, false)));
    let mut iterations = 0;
    let mut last_error = None;
    for (initial_duration, stretch) in starts {
        match solve_from(
            &problem,
            settings,
            initial_duration,
            stretch,
            &mut iterations,
        ) {
            Ok(solution) => return Ok(solution),
            Err(e @ (MintimeError::NotConverged { .. } | MintimeError::Solver { .. })) => {
                last_error = Some(e)
            }
            Err(other) => return Err(other),
        }
    }
    Err(last_error.unwrap_or(MintimeError::NotConverged {
        iterations,
        violation: f64::NAN,
        step: f64::NAN,
    }))
}

/// Fractions of the time scale (the longest time one cap alone implies)
/// used as the initial durations of the restarts of [`optimize`].
const RESTART_FRACTIONS: [f64; 3] = [0.15, 0.05, 0.5];

/// SQP from the start whose free durations are all `initial_duration`
/// (stretched by one common factor to cover `S` when `stretch`), the peaks
/// at their caps and the cruise velocity at `V`; `iterations` counts the
/// iterations of every start so far.
fn solve_from(
    problem: &Problem<'_>,
    settings: &OptimizeSettings,
    initial_duration: f64,
    stretch: bool,
    iterations: &mut usize,
) -> Result<Solution, MintimeError> {
    let request = problem.request;
    let layout = &problem.layout;
    let n = layout.len();

    let mut z0 = vec![initial_duration; n];
    for i in 0..layout.peaks {
        z0[layout.peak_up(i)] = request.layers[i].speed_up;
        z0[layout.peak_down(i)] = request.layers[i].braking;
    }
    z0[layout.velocity()] = request.velocity;
    let mut y: Vec<f64> = z0.iter().zip(&problem.scale).map(|(a, b)| a / b).collect();

    // Phase 1: from the paper's start, damped minimal-norm Newton steps on
    // the constraints alone (the position is a degree-n polynomial in the
    // durations, so the linearisation at 0.1 s is poor); phase 2: SQP.
    if stretch {
        y = problem.stretch_to_distance(y)?;
    }
    y = problem.restore(y)?;
    let mut penalty: f64 = 1.0;
    let mut e = problem.evaluate(&y)?;
    let mut last_step = f64::INFINITY;
    // The first model is the objective's own Hessian plus the identity; then
    // the Lagrangian's exact Hessian at the last QP's multipliers.
    let mut b = problem.objective_hessian();
    for (i, row) in b.iter_mut().enumerate() {
        row[i] += 1.0;
    }
    let mut radius = QP_RADIUS;
    for iteration in 1..=settings.max_iterations {
        let (d, lambda, bound_duals) = problem.subproblem(&y, &b, &e, radius, iteration)?;
        last_step = max_abs(&d);
        let violation = max_abs(&e.constraints);
        if violation <= POLISH_VIOLATION && last_step <= POLISH_STEP {
            // candidate active sets: bounds within reach, tightest first,
            // each with and without the bounds the QP multipliers support
            // (a tiny but positive hold next to a reached cap has a small
            // multiplier in the interior-point solution, and must stay free)
            for reach in POLISH_REACH {
                for use_duals in [true, false] {
                    let duals = if use_duals { &bound_duals[..] } else { &[][..] };
                    if let Some((polished, ep)) = problem.polish(&y, duals, reach)? {
                        let v = max_abs(&ep.constraints);
                        if v <= settings.constraint_tolerance
                            && problem.is_kkt_point(&polished, &ep)
                        {
                            return finish(problem, &polished, *iterations + iteration, v);
                        }
                    }
                }
            }
            if let Some((polished, v)) =
                problem.polish_combinations(&y, settings.constraint_tolerance)?
            {
                return finish(problem, &polished, *iterations + iteration, v);
            }
        }
        if violation <= settings.constraint_tolerance && last_step <= settings.step_tolerance {
            if radius < CONVERGED_RADIUS {
                // the step is small because the trust box is, not because
                // the iterate converged: widen the box and solve again
                radius = QP_RADIUS;
                continue;
            }
            // Converged without the active-set polish: Newton on the
            // equalities from here (bounds held where touched) removes the
            // last digits of constraint violation when it can.
            if let Some((polished, ep)) = problem.polish(&y, &[], 0.0)? {
                let v = max_abs(&ep.constraints);
                if v < violation {
                    return finish(problem, &polished, *iterations + iteration, v);
                }
            }
            return finish(problem, &y, *iterations + iteration, violation);
        }
        penalty = penalty.max(1.1 * max_abs(&lambda) + 1e-3);
        let merit = |ev: &Evaluation| ev.objective + penalty * l1(&ev.constraints);
        let phi = merit(&e);
        let slope = dot(&e.gradient, &d) - penalty * l1(&e.constraints);
        let sufficient =
            |ev: &Evaluation, alpha: f64| merit(ev) <= phi + ARMIJO * alpha * slope.min(0.0);
        let full = problem.step(&y, &d, 1.0);
        let e_full = problem.evaluate(&full)?;
        let (y_new, e_new, alpha) = if sufficient(&e_full, 1.0) {
            (full, e_full, 1.0)
        } else if let Some((yc, ec)) = problem.second_order_correction(&e, &full, &e_full)? {
            // the full step with the second-order correction (against the
            // Maratos effect: the constraints' curvature can make the merit
            // function reject a good step)
            if sufficient(&ec, 1.0) {
                (yc, ec, 1.0)
            } else {
                backtrack(problem, &y, &d, &sufficient)?
            }
        } else {
            backtrack(problem, &y, &d, &sufficient)?
        };
        // The trust box follows the steps the merit function accepts: a
        // clipped (near-zero) curvature sends the QP step to the box's edge,
        // and a box fixed at QP_RADIUS had the line search cut such steps
        // by 2^-10 at every iteration.
        if alpha < 1.0 {
            radius = (2.0 * alpha * last_step).clamp(MIN_RADIUS, QP_RADIUS);
        } else if last_step >= 0.5 * radius {
            radius = (2.0 * radius).min(QP_RADIUS);
        }
        y = y_new;
        e = e_new;
        b = problem.model_hessian(&e, &lambda);
    }
    *iterations += settings.max_iterations;
    Err(MintimeError::NotConverged {
        iterations: *iterations,
        violation: max_abs(&e.constraints),
        step: last_step,
    })
}

/// Halves the step until the merit function decreases sufficiently (or the
/// step is below [`MIN_STEP`], when it is taken anyway).
fn backtrack(
    problem: &Problem<'_>,
    y: &[f64],
    d: &[f64],
    sufficient: &dyn Fn(&Evaluation, f64) -> bool,
) -> Result<(Vec<f64>, Evaluation, f64), MintimeError> {
    let mut alpha = 0.5;
    loop {
        let trial = problem.step(y, d, alpha);
        let et = problem.evaluate(&trial)?;
        if sufficient(&et, alpha) || alpha < MIN_STEP {
            return Ok((trial, et, alpha));
        }
        alpha *= 0.5;
    }
}

fn finish(
    problem: &Problem<'_>,
    y: &[f64],
    iterations: usize,
    violation: f64,
) -> Result<Solution, MintimeError> {
    let layout = &problem.layout;
    let z: Vec<f64> = y.iter().zip(&problem.scale).map(|(a, b)| a * b).collect();
    let free = layout.free(&z);
    let mut solution = Solution::build(
        Method::Optimize,
        problem.request,
        free,
        Reached {
            velocity: 0.0,
            speed_up: Vec::new(),
            braking: Vec::new(),
        },
    )?;
    let profile = &solution.profile;
    solution.reached = Reached {
        velocity: profile.peak(1, Section::SpeedUp)?,
        speed_up: (2..layout.order)
            .map(|k| profile.peak(k, Section::SpeedUp))
            .collect::<Result<_, _>>()?,
        braking: (2..layout.order)
            .map(|k| profile.peak(k, Section::Braking))
            .collect::<Result<_, _>>()?,
    };
    solution.iterations = Some(iterations);
    solution.constraint_violation = Some(violation);
    Ok(solution)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Jacobi rotations: `A = V diag(values) V'` with `V` orthonormal.
    #[test]
    fn symmetric_eigen_reconstructs_the_matrix() {
        let n = 9;
        let a: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        let (i, j) = (i.min(j) as f64, i.max(j) as f64);
                        (1.0 + i * 0.7 - j * 0.3).sin() * 10f64.powf(i - 4.0)
                    })
                    .collect()
            })
            .collect();
        let (values, v) = symmetric_eigen(a.clone());
        let scale = values.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for i in 0..n {
            for j in 0..n {
                let back: f64 = (0..n).map(|k| v[i][k] * values[k] * v[j][k]).sum();
                assert!((back - a[i][j]).abs() <= 1e-12 * scale, "A[{i}][{j}]");
                let dot: f64 = (0..n).map(|k| v[k][i] * v[k][j]).sum();
                let identity = if i == j { 1.0 } else { 0.0 };
                assert!((dot - identity).abs() <= 1e-12, "V'V[{i}][{j}]");
            }
        }
        // indefinite: the test matrix has eigenvalues of both signs
        assert!(values.iter().any(|&x| x < 0.0) && values.iter().any(|&x| x > 0.0));
    }

    /// The QP model is the Lagrangian's Hessian where that is convex and is
    /// positive semidefinite always.
    #[test]
    fn model_hessian_is_the_convexified_lagrangian_hessian() {
        let request = Request {
            order: 5,
            distance: 0.4,
            velocity: 0.3,
            layers: vec![
                crate::LayerCaps {
                    speed_up: 0.7,
                    braking: 0.4,
                },
                crate::LayerCaps {
                    speed_up: 9.0,
                    braking: 9.0,
                },
                crate::LayerCaps {
                    speed_up: 200.0,
                    braking: 200.0,
                },
            ],
            top: 5000.0,
        };
        let problem = Problem::new(&request, Objective::TotalDuration);
        let n = problem.layout.len();
        let y: Vec<f64> = (0..n).map(|i| 0.2 + 0.05 * i as f64).collect();
        let e = problem.evaluate(&y).unwrap();
        let d = problem.layout.durations();
        for lambda in [
            vec![1.0; e.constraints.len()],
            vec![-1.0; e.constraints.len()],
        ] {
            let w = problem.model_hessian(&e, &lambda);
            let block: Vec<Vec<f64>> = (0..d).map(|i| w[i][..d].to_vec()).collect();
            let (values, _) = symmetric_eigen(block);
            let largest = values.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(values.iter().all(|&v| v >= -1e-12 * largest), "{values:?}");
            // the exact Hessian, where it is positive definite, is kept
            let mut exact = vec![vec![0.0; d]; d];
            for i in 0..d {
                for j in 0..d {
                    exact[i][j] = e
                        .curvature
                        .iter()
                        .zip(&lambda)
                        .map(|(h, l)| l * h[i][j])
                        .sum();
                }
            }
            let (exact_values, _) = symmetric_eigen(exact.clone());
            if exact_values.iter().all(|&v| v > CURVATURE_FLOOR * largest) {
                for i in 0..d {
                    for j in 0..d {
                        assert!((w[i][j] - exact[i][j]).abs() <= 1e-10 * largest);
                    }
                }
            }
            // peaks and the cruise velocity enter the constraints linearly
            for i in d..n {
                assert!(w[i].iter().all(|&x| x == 0.0));
            }
        }
    }
}
