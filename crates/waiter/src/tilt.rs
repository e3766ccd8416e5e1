//! Tilting the tray like a waiter (docs/math.md §7): the tray's normal
//! follows the payload's effective gravity `g - a`, so the object feels
//! its weight and the inertial force together as one load along the
//! normal, with no shear and no tipping moment from them.
//!
//! With `a` the planned acceleration of the payload's centre of mass
//! (world frame) and `g = (0, 0, -g)`, the load per unit mass is
//! `f = a - g = (a_x, a_y, g + a_z)`, and the tray's normal is
//!
//! ```text
//! n(t) = f / |f|,    tilt(t) = atan(|a_h| / (g + a_z))
//! ```
//!
//! reached from the start orientation `R_0` by the smallest rotation that
//! takes `z` to `n` (no twist about the vertical): `R(t) = Rot(z -> n) R_0`.
//! The tray turns about the payload's centre of mass `c` (tray frame), so
//! the tray's origin is at `o(t) = p(t) + R_0 c - R(t) c` and the centre of
//! mass follows the planned path `p(t) + R_0 c` exactly.
//!
//! The tilt follows the acceleration, so its rate follows the jerk (`~ j /
//! g`), its angular acceleration the snap and its angular jerk the
//! crackle: an order-5 profile (crackle piecewise constant) is the lowest
//! whose joint jerk stays bounded. The rotation's own terms (the payload's
//! inertia times the angular acceleration, the centripetal terms) are left
//! to the balance condition, which judges every replayed tick.
//!
//! The acceleration is capped by the tilt cap, `|a_h| <= tan(max_tilt) (g +
//! a_z)`; within it the load is compensated in full. What binds then is the
//! arm: [`crate::tilt_search::plan_tilted`] searches the jerk, snap and crackle of the profile
//! within the user's caps for the shortest plan that verifies, and reports
//! the constraint that stopped it.
//!
//! # Limitations
//! - Full compensation only: the tray never tilts less than `g - a` asks
//!   (up to the cap), even where the payload would tolerate part of the
//!   load on a level tray.
//! - The redundancy resolution weights the joints by their acceleration
//!   limits ([`crate::request::Redundancy::LimitWeighted`]); it is not optimised for the
//!   tilt (joint 5 binds in the default move).
//! - The search is over three caps by line searches on candidates screened
//!   on a linearization of the arm ([`crate::tilt_search`]); it finds the
//!   shortest verified plan of that family it reaches, not a proven
//!   optimum.

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::error::{Result, WaiterError};
use crate::path::PathState;

/// The default tilt cap (rad): 0.35 rad (20 degrees). Full compensation
/// up to it allows a horizontal acceleration of `g tan(0.35) = 3.58 m/s^2`.
pub const DEFAULT_MAX_TILT: f64 = 0.35;

/// The smallest tilt cap accepted (rad): a microradian. A cap that small
/// allows no useful acceleration (the level plan answers), and below it
/// the profile's durations leave floating point.
pub const MIN_TILT_CAP: f64 = 1e-6;

/// The largest tilt cap accepted (rad): 45 degrees.
pub const MAX_TILT_CAP: f64 = std::f64::consts::FRAC_PI_4;

/// The lowest profile order a tilting tray can execute: with order 5 the
/// crackle is piecewise constant and the tray's angular jerk bounded; an
/// order-4 profile steps the snap, so the angular acceleration, and the
/// robot sees a joint jerk spike of `delta snap / (g * period)`.
pub const MIN_TILT_ORDER: usize = 5;

/// What a tilting plan is asked for; plain data with documented defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tilt {
    /// The largest tilt of the tray from level (rad), `(0, pi/4]`. Default
    /// [`DEFAULT_MAX_TILT`].
    pub max_tilt: f64,
    /// Snap cap (m/s^4); `None`: the planner's choice, unbounded.
    pub snap: Option<f64>,
    /// Crackle cap (m/s^5); `None`: the planner's choice, unbounded.
    pub crackle: Option<f64>,
    /// The share of the load's angle the tray tilts by, `(0, 1]`; `None`:
    /// the planner's choice among [`COMPENSATIONS`].
    pub compensation: Option<f64>,
    /// The share of every joint velocity, acceleration and jerk limit the
    /// search may use, `(0, 1]`. Default [`JOINT_USAGE_TARGET`] (0.97) for a
    /// stream played as planned; a plan for the closed loop takes
    /// [`TRACKED_JOINT_SHARE`], leaving the tracker room to correct.
    pub joint_share: f64,
}

impl Default for Tilt {
    fn default() -> Self {
        Self {
            max_tilt: DEFAULT_MAX_TILT,
            snap: None,
            crackle: None,
            compensation: None,
            joint_share: JOINT_USAGE_TARGET,
        }
    }
}

impl Tilt {
    /// Check every field.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] naming it.
    pub fn validate(&self) -> Result<()> {
        if !(self.max_tilt >= MIN_TILT_CAP && self.max_tilt <= MAX_TILT_CAP) {
            return Err(WaiterError::InvalidArgument {
                name: "max_tilt",
                value: crate::error::short(self.max_tilt),
                reason: format!("must be in [1e-6, {MAX_TILT_CAP:.4}] rad (45 degrees)"),
            });
        }
        if let Some(k) = self.compensation {
            if !(k > 0.0 && k <= 1.0) {
                return Err(WaiterError::InvalidArgument {
                    name: "compensation",
                    value: crate::error::short(k),
                    reason: "must be in (0, 1]: the share of the load's angle the tray tilts by"
                        .into(),
                });
            }
        }
        if !(self.joint_share > MIN_JOINT_SHARE && self.joint_share <= 1.0) {
            return Err(WaiterError::InvalidArgument {
                name: "joint_share",
                value: crate::error::short(self.joint_share),
                reason: format!(
                    "must be in ({MIN_JOINT_SHARE}, 1]: the share of every joint limit the \
                     tilting search may use"
                ),
            });
        }
        for (name, value) in [("snap", self.snap), ("crackle", self.crackle)] {
            if let Some(v) = value {
                if !(v.is_finite() && (MIN_TILT_CAP..=1e9).contains(&v)) {
                    return Err(WaiterError::InvalidArgument {
                        name,
                        value: crate::error::short(v),
                        reason: "must be in [1e-6, 1e9] (SI units)".into(),
                    });
                }
            }
        }
        Ok(())
    }
}

/// The tray normal that cancels the load of acceleration `a` (world
/// frame, m/s^2) under gravity `gravity` along `-z`: `(a + g z) / |a + g
/// z|`.
pub fn compensating_normal(acceleration: &Vector3<f64>, gravity: f64) -> Vector3<f64> {
    let f = Vector3::new(acceleration.x, acceleration.y, acceleration.z + gravity);
    f / f.norm()
}

/// The tray normal turned from `z` towards the load `a + g z` by the share
/// `compensation` of its angle `phi = atan(|a_h| / (g + a_z))`:
/// `(sin(k phi) a_h / |a_h|, cos(k phi))`. 1 is [`compensating_normal`];
/// below 1 the payload takes the rest, the angle `(1 - k) phi`, as a load
/// it tolerates. Smooth in `a` (at `a_h = 0` too).
///
/// ```
/// use nalgebra::Vector3;
/// use waiter::tilt::{compensating_normal, partial_normal};
/// let a = Vector3::new(2.0, -1.0, 0.5);
/// assert!((partial_normal(&a, 9.81, 1.0) - compensating_normal(&a, 9.81)).norm() < 1e-15);
/// let half = partial_normal(&a, 9.81, 0.5);
/// let phi = a.xy().norm().atan2(9.81 + a.z);
/// assert!((half.z.acos() - 0.5 * phi).abs() < 1e-12);
/// ```
pub fn partial_normal(
    acceleration: &Vector3<f64>,
    gravity: f64,
    compensation: f64,
) -> Vector3<f64> {
    if compensation == 1.0 {
        // the full angle: the load's own direction (no trigonometry)
        return compensating_normal(acceleration, gravity);
    }
    let horizontal = acceleration.x.hypot(acceleration.y);
    let vertical = gravity + acceleration.z;
    let phi = horizontal.atan2(vertical);
    let (sin, cos) = (compensation * phi).sin_cos();
    // sin(k phi) / |a_h|, its limit k / (g + a_z) at a_h = 0
    let per = if horizontal > 1e-12 * vertical.abs() {
        sin / horizontal
    } else {
        compensation / vertical
    };
    Vector3::new(acceleration.x * per, acceleration.y * per, cos)
}

/// The tilt from level (rad) that cancels acceleration `a`:
/// `atan(|a_h| / (g + a_z))`.
pub fn compensating_tilt(acceleration: &Vector3<f64>, gravity: f64) -> f64 {
    acceleration
        .x
        .hypot(acceleration.y)
        .atan2(gravity + acceleration.z)
}

/// The smallest rotation taking `z` to the unit vector `n` (`n_z > -1`),
/// in closed form (Rodrigues with axis `z x n`): no twist about the
/// vertical.
///
/// ```
/// use nalgebra::Vector3;
/// let n = Vector3::new(0.3, -0.2, 0.9).normalize();
/// let r = waiter::tilt::rotation_to(&n);
/// assert!((r * Vector3::z() - n).norm() < 1e-15);
/// assert!((r.transpose() * r - nalgebra::Matrix3::identity()).norm() < 1e-15);
/// ```
pub fn rotation_to(n: &Vector3<f64>) -> Matrix3<f64> {
    let k = 1.0 / (1.0 + n.z);
    Matrix3::new(
        1.0 - n.x * n.x * k,
        -n.x * n.y * k,
        n.x,
        -n.x * n.y * k,
        1.0 - n.y * n.y * k,
        n.y,
        -n.x,
        -n.y,
        n.z,
    )
}

/// How a tilting tray's pose follows the planned path: immutable, `Copy`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TiltReference {
    /// The tray's orientation at the start (level).
    pub start_rotation: Matrix3<f64>,
    /// The payload's centre of mass in the tray frame (m): the point the
    /// tray turns about.
    pub centre_of_mass: Vector3<f64>,
    /// Gravity (m/s^2, along world `-z`).
    pub gravity: f64,
    /// The tilt cap (rad): verification fails a replayed tray beyond it
    /// (by more than the orientation tolerance).
    pub max_tilt: f64,
    /// The share of the load's angle the tray tilts by, `(0, 1]`
    /// ([`partial_normal`]); 1 is full compensation.
    pub compensation: f64,
}

impl TiltReference {
    /// The tray orientation for the path state: `Rot(z -> n(a)) R_0`.
    pub fn rotation(&self, state: &PathState) -> Matrix3<f64> {
        rotation_to(&partial_normal(
            &state.acceleration,
            self.gravity,
            self.compensation,
        )) * self.start_rotation
    }

    /// The tray origin and orientation for the path state (whose position
    /// is the tray origin's as if it stayed level): the centre of mass
    /// stays on the path.
    pub fn pose(&self, state: &PathState) -> (Vector3<f64>, Matrix3<f64>) {
        let rotation = self.rotation(state);
        let position = state.position + (self.start_rotation - rotation) * self.centre_of_mass;
        (position, rotation)
    }
}

/// What the robot-limited search found (in the plan's summary).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TiltReport {
    /// The tilt cap (rad).
    pub max_tilt_cap: f64,
    /// The largest tilt of the replayed tray from level (rad).
    pub max_rad: f64,
    /// The same request with a level tray at the same caps: its stream's
    /// duration (s). The level plan is streamed and verified only when the
    /// tilting one is not faster than its path; `None` when that plan does
    /// not verify (or its path cannot be planned): the level tray then
    /// needs lower caps, and [`crate::plan::plan_fit`] gives the fitted
    /// level plan's duration here (and returns that plan when it is
    /// faster).
    pub level_duration: Option<f64>,
    /// Candidates ruled out by their lower bound without a screen.
    pub pruned: usize,
    /// The share of the load's angle the tray tilts by (1 = full
    /// compensation).
    pub compensation: f64,
    /// The caps of the plan's profile: acceleration cap (from the tilt
    /// cap, m/s^2), jerk, snap, crackle.
    pub acceleration: f64,
    /// Jerk used (m/s^3).
    pub jerk: f64,
    /// Snap used (m/s^4).
    pub snap: f64,
    /// Crackle used (m/s^5).
    pub crackle: f64,
    /// The constraint closest to its limit in the plan kept.
    pub binding: Binding,
    /// The joint limit closest to its limit (velocity, acceleration or
    /// jerk as the robot differentiates the commands).
    pub joint_binding: Binding,
    /// Candidates streamed and verified by the search.
    pub evaluations: usize,
    /// Candidates screened on the arm's linearization along a streamed one
    /// (no stream: [`crate::tilt_search`]).
    pub screened: usize,
    /// Ticks streamed or screened by the search.
    pub search_ticks: usize,
    /// The search stopped at [`TILT_SEARCH_TICKS`] before it had tried
    /// every candidate it would have.
    pub search_cut: bool,
}

/// Why a tilting request got the level plan: no tilting candidate could be
/// faster (in the plan's summary).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TiltDeclined {
    /// The tilt cap (rad).
    pub max_tilt_cap: f64,
    /// The level plan's path duration (s, profile time).
    pub level_duration: f64,
    /// The shortest a tilting plan could be (s, profile time): the best
    /// verified one's, or where none was verified, the lower bound that
    /// ruled them out; infinite (`null` in JSON) when candidates were
    /// searched and none verified (or, from [`crate::plan::plan_fit`], when
    /// no tilting plan verifies at all and the level plan is fitted).
    pub tilted_duration: f64,
    /// Candidates streamed and verified by the search.
    pub evaluations: usize,
    /// Candidates screened on the arm's linearization.
    pub screened: usize,
    /// Candidates ruled out by their lower bound without a plan.
    pub pruned: usize,
    /// Ticks streamed and verified by the search.
    pub search_ticks: usize,
    /// The search stopped at [`TILT_SEARCH_TICKS`].
    pub search_cut: bool,
}

/// The constraint closest to its limit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Binding {
    /// What it is: `joint velocity`, `joint acceleration`, `joint jerk`,
    /// `tray tilt`, `payload tipping`, `jerk cap`, `velocity cap`, ...
    pub constraint: String,
    /// The joint (1-based), for a joint limit.
    pub joint: Option<usize>,
    /// Its usage (1 = at the limit).
    pub usage: f64,
}

/// The share of every joint velocity, acceleration and jerk limit the
/// search may use: 0.97. The stream is executed as verified (the
/// robot's own differences of the commands), but a real arm lags its
/// commands; the last 3% are kept against that.
pub const JOINT_USAGE_TARGET: f64 = 0.97;

/// The share of every joint limit a tilting plan for the closed loop may
/// use: 0.9. The tracker's safety filter keeps its commands within 95% of
/// the limits; a reference already at 97% would leave it nothing to correct
/// a disturbance with.
pub const TRACKED_JOINT_SHARE: f64 = 0.9;

/// The smallest joint share accepted (exclusive): 0.1. Below it the
/// search's candidates crawl (a share of 1e-3 makes every candidate a
/// thousand times longer) and the level tray answers anyway.
pub const MIN_JOINT_SHARE: f64 = 0.1;

/// The jerks the search tries, as shares of the jerk cap, largest first:
/// a lower jerk lowers the tray's tilt rate (`~ j / g`) and frees joint
/// velocity for the snap and crackle.
pub const JERK_SHARES: [f64; 6] = [1.0, 0.8, 0.6, 0.45, 0.3, 0.2];

/// The compensations the search tries, full first: a tray that tilts by
/// less than the load's angle turns less (less joint load from the
/// rotation) and leaves the payload the rest, within its
/// [`crate::tilt_search::residual_angle`].
pub const COMPENSATIONS: [f64; 5] = [1.0, 0.8, 0.6, 0.4, 0.2];

/// The share of the payload's own tolerance (the margin's level-tray
/// limit, as an angle) a partly compensating tray leaves it to take: 0.5;
/// the rest is kept for the rotation terms (the payload's inertia times the
/// tray's angular acceleration shifts its zero-moment point).
pub const PAYLOAD_SHARE: f64 = 0.5;

/// The most ticks the tilting search streams and verifies over all its
/// candidates: 400,000, a screened tick counting an eighth (the default
/// move at J = 30 takes about 7,000). The screens and bases may use three
/// quarters of it; the rest is kept to stream and verify the best
/// candidate. A search that would need more keeps the best plan found so
/// far, and says so (`search_cut`); so that every request answers within a
/// second or two, whatever its caps (a snap of 1e-7 m/s^4 makes every
/// candidate minutes long).
pub const TILT_SEARCH_TICKS: usize = 400_000;
