//! The crate's error type.

use std::fmt;

use waiter_scurve::ScurveError;

/// A field of a [`crate::Request`], for error messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Field {
    /// The distance `S` (`M^0_peak`).
    Distance,
    /// The velocity cap `V` (`M^1_peak`).
    Velocity,
    /// The speed-up cap of a layer `2..n-1` (`M^k_1peak`).
    SpeedUp {
        /// The layer (2 = acceleration).
        layer: usize,
    },
    /// The braking cap of a layer `2..n-1` (`M^k_2peak`).
    Braking {
        /// The layer (2 = acceleration).
        layer: usize,
    },
    /// The top-layer cap (`M^n_peak`, the jerk for `n = 3`).
    Top,
    /// The time/effort weight `R` of eq. 24.
    EffortWeight,
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Field::Distance => write!(f, "distance"),
            Field::Velocity => write!(f, "velocity"),
            Field::SpeedUp { layer } => write!(f, "layer {layer} speed-up cap"),
            Field::Braking { layer } => write!(f, "layer {layer} braking cap"),
            Field::Top => write!(f, "top-layer cap"),
            Field::EffortWeight => write!(f, "effort weight R"),
        }
    }
}

/// Everything that can go wrong when planning a minimum-time profile.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MintimeError {
    /// A value that must be finite and positive (or non-negative, for `R`) is not.
    #[error("{field} is {}: it must be finite and {requirement}", short(.value))]
    InvalidField {
        /// Which field.
        field: Field,
        /// The rejected value.
        value: f64,
        /// What it must be (`"> 0"` or `">= 0"`).
        requirement: &'static str,
    },
    /// The order is outside the supported range.
    #[error("order {order} is not supported: it must be in 1..={max}")]
    UnsupportedOrder {
        /// The requested order.
        order: usize,
        /// The largest supported order.
        max: usize,
    },
    /// The number of (speed-up, braking) cap pairs does not fit the order.
    #[error("an order-{order} profile needs {expected} layer cap pairs (layers 2..{order}-1), got {got}")]
    LayerCount {
        /// The order.
        order: usize,
        /// `max(order - 2, 0)`.
        expected: usize,
        /// How many were given.
        got: usize,
    },
    /// Divide-and-concur produced a negative segment: the caps cannot all be
    /// reached exactly.
    #[error("infeasible: {segment} = {value:.6} s < 0 ({reason})")]
    Infeasible {
        /// The segment in the paper's notation, e.g. `T12`.
        segment: String,
        /// Its (negative) computed duration in seconds.
        value: f64,
        /// Why, in words.
        reason: String,
    },
    /// A setting of [`crate::OptimizeSettings`] is out of range.
    #[error("setting {field} is {}: it must be {requirement}", short(.value))]
    InvalidSetting {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// Clarabel did not solve a quadratic subproblem.
    #[error(
        "the QP subproblem of SQP iteration {iteration} ended with Clarabel status {status:?}"
    )]
    Solver {
        /// The SQP iteration (from 1).
        iteration: usize,
        /// What Clarabel reported.
        status: QpStatus,
    },
    /// SQP stopped without meeting the constraint tolerance.
    #[error("SQP did not converge in {iterations} iterations (constraint violation {violation:e}, step {step:e})")]
    NotConverged {
        /// Iterations made.
        iterations: usize,
        /// The largest scaled constraint violation at the end.
        violation: f64,
        /// The last step's size (scaled).
        step: f64,
    },
    /// A start state, target or limit of a state-to-state motion
    /// ([`crate::stop`], [`crate::to_rest`]) is out of range.
    #[error("{quantity} is {}: it must be {requirement}", short(.value))]
    InvalidState {
        /// The quantity (`"velocity"`, `"max_acceleration"`, ...).
        quantity: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// The caps are too far apart to plan in floating point (e.g. a snap
    /// of 1e-300 beside a jerk of 9): the profile the solver found does
    /// not cover the distance.
    #[error(
        "the caps cannot be planned in floating point: the profile covers {covered:e} m of \
         {distance:e} m (check the magnitudes of the caps)"
    )]
    IllConditioned {
        /// The distance asked for (m).
        distance: f64,
        /// The distance the profile covers (m).
        covered: f64,
    },
    /// The planned durations did not form a valid profile.
    #[error(transparent)]
    Profile(#[from] ScurveError),
}

/// How a quadratic subproblem failed in Clarabel: its status (mirrored here
/// so that the public API does not depend on Clarabel's version), or a
/// rejected set-up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum QpStatus {
    /// Clarabel refused the settings.
    SettingsRejected,
    /// Clarabel refused the problem data.
    SetupFailed,
    /// Not solved (Clarabel's `Unsolved`).
    Unsolved,
    /// The subproblem has no feasible point.
    PrimalInfeasible,
    /// The subproblem is unbounded.
    DualInfeasible,
    /// Solved to reduced accuracy only.
    AlmostSolved,
    /// Nearly primal infeasible.
    AlmostPrimalInfeasible,
    /// Nearly dual infeasible.
    AlmostDualInfeasible,
    /// Clarabel's iteration limit.
    MaxIterations,
    /// Clarabel's time limit.
    MaxTime,
    /// A numerical error in Clarabel.
    NumericalError,
    /// Clarabel stopped making progress.
    InsufficientProgress,
    /// A status this version does not know.
    Other,
}

/// A number as messages show it: the shorter of its round-trip and its
/// scientific form (`0.3`, `1e300`, `5e-324`, never hundreds of digits).
pub(crate) fn short(value: &f64) -> String {
    let (plain, scientific) = (value.to_string(), format!("{value:e}"));
    std::cmp::min_by_key(plain, scientific, String::len)
}
