//! Stability of a payload on a moving tray (paper section II, eqs. 1-6).
//!
//! An object on a tray that accelerates horizontally at `a` stays upright
//! while the resultant of gravity and the inertial force meets the tray
//! inside the object's footprint: `a <= g tan(theta*)` with
//! `tan(theta*) = b / h` (eqs. 3-6), `b` the distance from the line of gravity
//! to the tipping edge and `h` the height of the centre of mass. Asymmetric
//! objects have two limits: `speed_up` (it leans back, about the rear edge)
//! and `braking` (it leans forward). This crate provides:
//!
//! - [`stability_index`]: `k = tanh(A_b / A_p)` (eq. 1).
//! - [`TippingTrials`] / [`TrialSummary`]: inclined-plane trials reduced as
//!   Table III (per-trial `g tan(theta)`, means, spread, minimum).
//! - [`Geometry`]: a rigid object of boxes and vertical cylinders -> mass,
//!   centre of mass, footprint, the levers `b` for any move direction, the
//!   stability index and the rocking inertia.
//! - [`Payload`]: trials and/or geometry (and friction, eq. 2), from JSON;
//!   [`Payload::limits`] -> [`LimitReport`] with [`TrayLimits`] for a move
//!   direction: the smaller of tipping, sliding and the drag-corrected limit
//!   `g tan(theta*) - F_drag / m`, times a safety margin.
//! - [`BalanceCondition`] ([`Payload::balance`]): the general balance
//!   condition for any tray orientation, acceleration and rotation
//!   ([`TrayMotion`], in the payload frame): the zero-moment point of the
//!   contact inside the [`SupportRegion`] (the footprint's edges intersected
//!   with the trials' lines), the contact force inside the friction cone,
//!   and a positive normal load. Eqs. 3-6 are its level-tray,
//!   one-direction case, and [`Payload::limits`] is computed from it, so
//!   the limits are continuous in the direction and never above what the
//!   trials or the geometry support.
//! - [`simulate`]: rocking of a rigid [`Block`] under any tray acceleration
//!   `a(t)`, with impacts and overturning -> [`Verdict`].
//!
//! Units: SI throughout (m, kg, s, m/s^2), angles in radians.
//!
//! ```
//! use waiter_stability::{Payload, TippingTrials, LimitSettings};
//! // Table III's first three trials of the plywood block.
//! let trials = TippingTrials {
//!     backward: vec![0.0930, 0.0834, 0.0858],
//!     forward: vec![0.0596, 0.0548, 0.0584],
//! };
//! let block = Payload::new("plywood", None, Some(trials), None, Some(0.012))?;
//! let report = block.limits([1.0, 0.0], &LimitSettings::default())?;
//! assert!(report.speed_up.critical_acceleration > report.braking.critical_acceleration);
//! assert!((report.limits.braking - 0.7 * report.braking.critical_acceleration).abs() < 1e-15);
//! # Ok::<(), waiter_stability::StabilityError>(())
//! ```
//!
//! # Limitations
//! - Quasi-static balance of a rigid body on a flat, rigid tray: the
//!   balance condition says when the object starts to move, not how it
//!   moves afterwards; no vibration or compliance.
//! - Inclined-plane trials measure the levers along the payload's `x` axis
//!   only; sideways levers come from the parts. A payload of trials and no
//!   parts is covered only in directions with an `x` component (its limit
//!   grows as `1 / |cos|` off the axis) and cannot be judged on a rotating
//!   tray.
//! - Drag ([`Drag`]) lowers [`Payload::limits`] only; the balance
//!   condition does not model it.
//! - Parts are axis-aligned boxes and vertical cylinders; a cylinder's
//!   contact face enters the footprint as an inscribed polygon of
//!   [`CIRCLE_VERTICES`] vertices (conservative by at most 2.9e-7 of its radius).
//! - The rocking model is planar: the block rocks in the vertical plane of
//!   the move about edges normal to it, at the levers [`Geometry::support`]
//!   gives; it does not slide while rocking (the sliding flag only reports
//!   `|a| > g mu`) and does not bounce vertically.
//! - The drag correction subtracts `F_drag / m` from both sections'
//!   tipping limits (conservative while braking).

mod balance;
mod error;
mod geometry;
mod index;
mod limits;
mod motion;
mod payload;
mod polygon;
mod rocking;
mod trials;

pub use balance::{
    BalanceCondition, BalanceState, Imbalance, MassDistribution, Reach, SupportLine, SupportRegion,
    KNOWN_AXIS_TOLERANCE, LEVEL_STEP_INSET,
};
pub use error::{Result, StabilityError};
pub use geometry::{
    Geometry, Part, Shape, Support, CIRCLE_VERTICES, CONTACT_TOLERANCE, MAX_LENGTH, MAX_MASS,
    MIN_LENGTH, MIN_MASS, OVERLAP_TOLERANCE,
};
pub use index::{stability_index, MAX_STABILITY_INDEX};
pub use limits::{
    Drag, LimitReport, LimitSettings, LimitSource, TippingLimit, TrayLimits, TrialStatistic,
    AIR_DENSITY, DEFAULT_SAFETY_MARGIN, MIN_SAFETY_MARGIN,
};
pub use motion::TrayMotion;
pub use payload::{Payload, Uncertainty, MAX_FRICTION, MIN_FRICTION};
pub use polygon::ConvexPolygon;
pub use rocking::{
    simulate, simulate_observed, Block, Edge, RockingOutcome, RockingSample, RockingSettings,
    Verdict, IMPACT_TIME_TOLERANCE, REST_RATE,
};
pub use trials::{TippingTrials, TrialSummary, PAPER_GRAVITY};
