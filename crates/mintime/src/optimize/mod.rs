//! Algorithm 2: the optimization of paper section III-C (eqs. 22-27),
//! generalised to order `n` and solved by SQP whose quadratic subproblems go
//! to Clarabel.

// Dense small-matrix code reads best with explicit row/column indices.
#![allow(clippy::needless_range_loop)]

mod linalg;
mod polish;
mod problem;
mod qp;

use faer::Mat;
use linalg::*;

use waiter_scurve::{FreeDurations, SecondOrder, MAX_FREE_DURATIONS};

use crate::error::{Field, MintimeError};
use crate::exact::minimum_time;
use crate::request::{levels, require_positive, Method, Request, Solution};
use crate::section::reached;

/// The largest scaled constraint violation a converged solution may have.
pub const CONSTRAINT_TOLERANCE: f64 = 1e-10;

/// The largest time/effort weight `R` of eq. 24 accepted: 1e3. The SQP
/// converges up to it (on the paper's 0.4 m move, R = 1e3 takes 2.8x the
/// minimum time) and not at 1e4; a heavier weight is refused as invalid.
pub const MAX_EFFORT_WEIGHT: f64 = 1e3;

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

impl OptimizeSettings {
    /// Check every field: at least one iteration, tolerances and the
    /// initial duration finite and positive, a finite non-negative weight.
    ///
    /// # Errors
    /// [`MintimeError::InvalidSetting`] naming the field.
    pub fn validate(&self) -> Result<(), MintimeError> {
        let positive = |field: &'static str, value: f64| {
            require_positive(value, |value| MintimeError::InvalidSetting {
                field,
                value,
                requirement: "finite and > 0",
            })
        };
        if self.max_iterations == 0 {
            return Err(MintimeError::InvalidSetting {
                field: "max_iterations",
                value: 0.0,
                requirement: ">= 1",
            });
        }
        positive("constraint_tolerance", self.constraint_tolerance)?;
        positive("step_tolerance", self.step_tolerance)?;
        positive("initial_duration", self.initial_duration)?;
        if let Objective::TimeEffort { weight } = self.objective {
            if !(weight.is_finite() && (0.0..=MAX_EFFORT_WEIGHT).contains(&weight)) {
                return Err(MintimeError::InvalidField {
                    field: Field::EffortWeight,
                    value: weight,
                    requirement: "in [0, 1e3]",
                });
            }
        }
        Ok(())
    }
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
    /// The constraints' gradients, a row each (constraints x variables).
    jacobian: Mat<f64>,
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
/// [`quantities_with_hessians`](waiter_scurve::quantities_with_hessians)) goes to Clarabel, in its elastic form when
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
    settings.validate()?;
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
    for i in 0..b.nrows() {
        b[(i, i)] += 1.0;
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
    let reached = reached(problem.request.top_magnitude(), &free);
    let mut solution = Solution::build(Method::Optimize, problem.request, free, reached)?;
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
        let a = Mat::from_fn(n, n, |i, j| {
            let (i, j) = (i.min(j) as f64, i.max(j) as f64);
            (1.0 + i * 0.7 - j * 0.3).sin() * 10f64.powf(i - 4.0)
        });
        let (values, v) = symmetric_eigen(a.as_ref());
        let scale = values.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for i in 0..n {
            for j in 0..n {
                let back: f64 = (0..n).map(|k| v[(i, k)] * values[k] * v[(j, k)]).sum();
                assert!((back - a[(i, j)]).abs() <= 1e-12 * scale, "A[{i}][{j}]");
                let dot: f64 = (0..n).map(|k| v[(k, i)] * v[(k, j)]).sum();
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
            let (values, _) = symmetric_eigen(w.as_ref().submatrix(0, 0, d, d));
            let largest = values.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(values.iter().all(|&v| v >= -1e-12 * largest), "{values:?}");
            // the exact Hessian, where it is positive definite, is kept
            let exact = Mat::from_fn(d, d, |i, j| {
                e.curvature
                    .iter()
                    .zip(&lambda)
                    .map(|(h, l)| l * h[i][j])
                    .sum::<f64>()
            });
            let (exact_values, _) = symmetric_eigen(exact.as_ref());
            if exact_values.iter().all(|&v| v > CURVATURE_FLOOR * largest) {
                for i in 0..d {
                    for j in 0..d {
                        assert!((w[(i, j)] - exact[(i, j)]).abs() <= 1e-10 * largest);
                    }
                }
            }
            // peaks and the cruise velocity enter the constraints linearly
            for i in d..n {
                assert!((0..n).all(|j| w[(i, j)] == 0.0));
            }
        }
    }
}
