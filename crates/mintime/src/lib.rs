//! Minimum-time asymmetric s-curves (paper section III-B/C, Algorithms 1-2).
//!
//! Given a distance `S`, a velocity cap `V`, a (speed-up, braking) pair of
//! caps for every layer `2..n-1` (for `n = 3`: the accelerations `A1peak`
//! the payload tolerates while speeding up and `A2peak` while braking) and
//! the top-layer cap (the jerk), plan the rest-to-rest s-curve of
//! `waiter-scurve` that finishes soonest. Three planners:
//!
//! - [`divide_and_concur`]: Algorithm 1 (eqs. 11-13, 19-21). Every cap is
//!   reached exactly; a negative segment is a typed
//!   [`MintimeError::Infeasible`] naming it in the paper's notation.
//! - [`optimize`]: Algorithm 2 (eqs. 22-27) generalised to order `n`, with
//!   the total duration, eq. 23 as printed, or eq. 24's time/effort weight `R`
//!   as objective ([`Objective`]). SQP with exact gradients, Clarabel for the
//!   quadratic subproblems. Beyond the paper, the cruise velocity is a
//!   variable, so moves too short to reach `V` are solved.
//! - [`minimum_time`]: the exact minimum-duration profile of the family for
//!   any valid request (nested monotone 1-D solves); for `n = 3` equal to
//!   Ruckig's time-optimal duration.
//!
//! - [`JerkLimited`]: the `n = 3` case of `minimum_time` and
//!   `divide_and_concur` in closed form and fixed-size storage (`Copy`, no
//!   heap), with `state_at`, for control loops and batch planning.
//! - [`stop`] and [`to_rest`]: beyond the paper, jerk-limited motion from a
//!   *moving* state `(p0, v0, a0)` with asymmetric limits: the time-optimal
//!   stop, and the time-optimal move to rest at a new target (equal to
//!   Ruckig's state-to-state result), for a safe stop or a re-target
//!   mid-motion.
//!
//! Eq. 23 sums the distinct intervals (`T01 + T12 + T34 + T45 + T56`), not the
//! total duration (which counts the mirrored `T23 = T01` and `T67 = T45`
//! too); [`Objective::TotalDuration`] is the true minimum-time objective and
//! the default.
//!
//! ```
//! use waiter_mintime::{divide_and_concur, minimum_time, Request};
//! // Table V, A1 = 0.7: J = 9, A2 = 0.4, V = 0.3, S = 0.4 -> 1.98373 s
//! let request = Request::jerk_limited(0.4, 0.3, 0.7, 0.4, 9.0);
//! let exact = minimum_time(&request)?;
//! let dc = divide_and_concur(&request)?;
//! assert!((exact.duration() - dc.duration()).abs() < 1e-12);
//! assert_eq!(format!("{:.5}", exact.duration()), "1.98373");
//! # Ok::<(), waiter_mintime::MintimeError>(())
//! ```
//!
//! # Limitations
//! - [`stop`] and [`to_rest`] are order 3, end at rest, and refuse a start
//!   that cannot stop accelerating within the limits.
//! - Rest-to-rest moves of the mirrored family of `waiter-scurve` only (each
//!   section mirrors its rise and fall); the top magnitude is shared by both
//!   sections, as in the paper.
//! - [`minimum_time`] is the optimum *of that family*; for `n = 3` the family
//!   contains the true jerk-limited optimum, for `n >= 4` the unrestricted
//!   optimum may be asymmetric within a section.
//! - [`optimize`] is a local method: it converges to the optimum on the
//!   paper's inputs and on all but ~1 in 1,700 random ones (see
//!   `examples/optimize_sweep.rs`), not provably on all.

mod divide;
mod error;
mod exact;
mod jerk;
mod optimize;
mod request;
mod section;
mod state;

pub use divide::divide_and_concur;
pub use error::{Field, MintimeError, QpStatus};
pub use exact::minimum_time;
pub use jerk::{JerkLimited, JerkLimits};
pub use optimize::{
    optimize, Objective, OptimizeSettings, CONSTRAINT_TOLERANCE, MAX_EFFORT_WEIGHT,
};
pub use request::{LayerCaps, Method, Reached, Request, Solution, COVERAGE_TOLERANCE};
pub use section::NEGATIVE_SEGMENT_TOLERANCE;
pub use state::{
    stop, to_rest, LineState, StateLimits, StateTrajectory, PROFILE_SCAN, STATE_TOLERANCE,
};
