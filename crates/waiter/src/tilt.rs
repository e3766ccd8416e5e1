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
//! arm: [`plan_tilted`] searches the jerk, snap and crackle of the profile
//! within the user's caps for the shortest plan that verifies, and reports
//! the constraint that stopped it.
//!
//! # Limitations
//! - Full compensation only: the tray never tilts less than `g - a` asks
//!   (up to the cap), even where the payload would tolerate part of the
//!   load on a level tray.
//! - The redundancy resolution weights the joints by their acceleration
//!   limits ([`Redundancy::LimitWeighted`]); it is not optimised for the
//!   tilt (joint 5 binds in the default move).
//! - The search is over three caps on a grid with bisection; it finds the
//!   shortest verified plan of that family, not a proven optimum.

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
}

impl Default for Tilt {
    fn default() -> Self {
        Self {
            max_tilt: DEFAULT_MAX_TILT,
            snap: None,
            crackle: None,
            compensation: None,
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
        for (name, value) in [("snap", self.snap), ("crackle", self.crackle)] {
            if let Some(v) = value {
                if !(v.is_finite() && (crate::plan::MIN_CAP..=1e9).contains(&v)) {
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
    /// The same request planned with a level tray (s); `None` when it
    /// could not be planned.
    pub level_duration: Option<f64>,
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
    /// Plans tried by the search.
    pub evaluations: usize,
    /// Ticks streamed and verified by the search.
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
    /// ruled them out.
    pub tilted_duration: f64,
    /// Full plans tried by the search.
    pub evaluations: usize,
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

/// Bisections of the crackle (on a log scale) in the search: to within
/// `2^(1/2^3)` (9%) of the largest that verifies.
pub const TILT_BISECTIONS: usize = 3;

/// The jerks the search tries, as shares of the jerk cap, largest first:
/// a lower jerk lowers the tray's tilt rate (`~ j / g`) and frees joint
/// velocity for the snap and crackle.
pub const JERK_SHARES: [f64; 6] = [1.0, 0.8, 0.6, 0.45, 0.3, 0.2];

/// The compensations the search tries, full first: a tray that tilts by
/// less than the load's angle turns less (less joint load from the
/// rotation) and leaves the payload the rest, within its
/// [`residual_angle`].
pub const COMPENSATIONS: [f64; 5] = [1.0, 0.8, 0.6, 0.4, 0.2];

/// The share of the payload's own tolerance (the margin's level-tray
/// limit, as an angle) a partly compensating tray leaves it to take: 0.5;
/// the rest is kept for the rotation terms (the payload's inertia times the
/// tray's angular acceleration shifts its zero-moment point).
pub const PAYLOAD_SHARE: f64 = 0.5;

/// The snap grid's ratio: sqrt(2).
const SNAP_STEP: f64 = std::f64::consts::SQRT_2;

/// Bisections of the snap on either side of the best grid point (to
/// within `2^(1/8)`, 9%).
const SNAP_REFINEMENTS: usize = 2;

/// The most halvings (or doublings) of a cap in search of one that
/// verifies (or fails).
const HALVINGS: usize = 12;

/// A cap raised must shorten the path by this share to count (1e-4, a
/// tenth of a tick over a second): a cap
/// that no longer binds stops growing.
const DURATION_GAIN: f64 = 1e-4;

use crate::plan::{Plan, PlanRequest, PlanSettings, Redundancy, TiltCaps};
use crate::robot::Robot;

/// The largest joint usage of a verified plan (velocity, acceleration,
/// jerk), with what and which joint.
fn joint_binding(plan: &Plan) -> Binding {
    let usage = &plan.verification.joint_limit_usage;
    let mut best = Binding {
        constraint: "joint velocity".into(),
        joint: None,
        usage: 0.0,
    };
    for (name, values) in [
        ("joint velocity", &usage.velocity),
        ("joint acceleration", &usage.acceleration),
        ("joint jerk", &usage.jerk),
    ] {
        for (i, &u) in values.iter().enumerate() {
            if u > best.usage {
                best = Binding {
                    constraint: name.into(),
                    joint: Some(i + 1),
                    usage: u,
                };
            }
        }
    }
    best
}

/// The largest peak of profile layer `layer` (2 = acceleration, 3 =
/// jerk, 4 = snap) over the path's segments.
fn reached(plan: &Plan, layer: usize) -> f64 {
    plan.path
        .segments()
        .iter()
        .flat_map(|s| {
            let r = &s.solution.reached;
            [r.speed_up.get(layer - 2), r.braking.get(layer - 2)]
        })
        .flatten()
        .fold(0.0, |m: f64, &v| m.max(v))
}

/// The constraint closest to its limit, over the joints, the tilt cap, the
/// payload and the user's caps (the profile's peaks against them).
fn binding(plan: &Plan, request: &PlanRequest, jerk_cap: f64) -> Binding {
    let mut best = joint_binding(plan);
    let mut consider = |constraint: &str, usage: f64| {
        if usage > best.usage {
            best = Binding {
                constraint: constraint.into(),
                joint: None,
                usage,
            };
        }
    };
    if let Some(tilt) = &request.tilt {
        consider(
            "tray tilt",
            plan.verification.max_tray_tilt_rad / tilt.max_tilt,
        );
        if let Some(s) = tilt.snap {
            consider("snap cap", reached(plan, 4) / s);
        }
    }
    consider(
        "payload tipping",
        plan.verification.balance.max_tipping_usage / plan.verification.balance.bound,
    );
    consider("jerk cap", reached(plan, 3) / jerk_cap);
    let velocity = plan
        .path
        .segments()
        .iter()
        .map(|s| s.solution.reached.velocity)
        .fold(0.0, f64::max);
    consider("velocity cap", velocity / plan.velocity_cap);
    best
}

struct Search<'a> {
    robot: &'a Robot,
    request: &'a PlanRequest,
    settings: &'a PlanSettings,
    scale: f64,
    evaluations: usize,
    last_failure: Option<WaiterError>,
    /// Ticks streamed and verified so far.
    ticks: usize,
    /// The search has used [`TILT_SEARCH_TICKS`]: every further candidate
    /// is skipped.
    exhausted: bool,
}

/// The most ticks the tilting search streams and verifies over all its
/// candidates: 400,000 (the default move at J = 30 takes about 240,000;
/// a few tenths of a second). A search that would need more keeps the
/// best plan found so far, and says so; so that every request answers
/// within a second or two, whatever its caps (a snap of 1e-7 m/s^4 makes
/// every candidate minutes long).
pub const TILT_SEARCH_TICKS: usize = 400_000;

impl Search<'_> {
    /// The verified plan at `caps` with every joint within
    /// [`JOINT_USAGE_TARGET`]; `None` when it fails verification, or when
    /// the candidate does not fit in what is left of
    /// [`TILT_SEARCH_TICKS`].
    fn try_caps(&mut self, caps: &TiltCaps) -> Result<Option<Plan>> {
        if self.exhausted {
            return Ok(None);
        }
        let stage = match crate::plan::path_stage(self.robot, self.request, self.scale, Some(caps))
        {
            Ok(stage) => stage,
            Err(WaiterError::Mintime(_)) => return Ok(None),
            Err(other) => return Err(other),
        };
        let ticks = (stage.path.duration() * self.settings.rate).ceil();
        if !(ticks.is_finite() && self.ticks as f64 + ticks <= TILT_SEARCH_TICKS as f64) {
            self.exhausted = true;
            return Ok(None);
        }
        self.ticks += ticks as usize;
        self.evaluations += 1;
        match crate::plan::plan_from_stage(
            self.robot,
            self.request,
            self.settings,
            self.scale,
            Some(caps),
            stage,
        ) {
            Ok(plan) => {
                let joints = joint_binding(&plan);
                if joints.usage <= JOINT_USAGE_TARGET {
                    Ok(Some(plan))
                } else {
                    self.last_failure =
                        Some(WaiterError::Verification(crate::error::CheckFailure {
                            check: "joint usage target",
                            joint: joints.joint,
                            tick: 0,
                            value: joints.usage,
                            limit: JOINT_USAGE_TARGET,
                            segment: None,
                        }));
                    Ok(None)
                }
            }
            Err(WaiterError::Verification(failure)) => {
                self.last_failure = Some(WaiterError::Verification(failure));
                Ok(None)
            }
            Err(other) => Err(other),
        }
    }

    /// The shortest verified plan at snap `snap` over the crackle: the
    /// largest crackle that verifies, from `crackle` (halved until one
    /// verifies), doubled while it shortens the path, then bisected on a
    /// log scale below the first failure. `None` when no crackle down to
    /// `crackle / 2^HALVINGS` verifies.
    fn best_crackle(
        &mut self,
        template: &TiltCaps,
        snap: f64,
        crackle: f64,
        limit: Option<f64>,
    ) -> Result<Option<(TiltCaps, Plan)>> {
        let mut trial = TiltCaps {
            higher: [snap, limit.map_or(crackle, |l| crackle.min(l))],
            ..*template
        };
        let mut best = None;
        for _ in 0..HALVINGS {
            if let Some(plan) = self.try_caps(&trial)? {
                best = Some((trial, plan));
                break;
            }
            trial.higher[1] *= 0.5;
        }
        let Some(mut best) = best else {
            return Ok(None);
        };
        let mut good = best.0.higher[1];
        let mut bad = None;
        for _ in 0..HALVINGS {
            let next = limit.map_or(good * 2.0, |l| (good * 2.0).min(l));
            if next <= good {
                break;
            }
            trial.higher[1] = next;
            match self.try_caps(&trial)? {
                Some(plan) if faster(&plan, &best.1) => {
                    good = next;
                    best = (trial, plan);
                }
                Some(_) => break, // no faster: the crackle no longer binds
                None => {
                    bad = Some(next);
                    break;
                }
            }
        }
        if let Some(mut bad) = bad {
            for _ in 0..TILT_BISECTIONS {
                let mid = (good * bad).sqrt();
                trial.higher[1] = mid;
                match self.try_caps(&trial)? {
                    Some(plan) => {
                        good = mid;
                        if faster(&plan, &best.1) {
                            best = (trial, plan);
                        }
                    }
                    None => bad = mid,
                }
            }
        }
        Ok(Some(best))
    }
}

/// `plan` is shorter than `than` by more than [`DURATION_GAIN`].
fn faster(plan: &Plan, than: &Plan) -> bool {
    plan.path.duration() < than.path.duration() * (1.0 - DURATION_GAIN)
}

impl Search<'_> {
    /// The shortest verified plan at the template's jerk and compensation:
    /// the snap on a geometric grid ([`SNAP_STEP`]) from the default growth
    /// `J^2 / A` (halved until some crackle verifies), each snap with its
    /// best crackle ([`Search::best_crackle`]); up while the path gets
    /// shorter, else down, then bisected between the best snap and its
    /// neighbours.
    fn best_snap(
        &mut self,
        template: &TiltCaps,
        acceleration: f64,
        tilt: &Tilt,
    ) -> Result<Option<(TiltCaps, Plan)>> {
        let ratio = template.jerk / acceleration;
        let start = template.jerk * ratio;
        let mut snap = tilt.snap.map_or(start, |s| s.min(start));
        let mut crackle = snap * ratio;
        let mut here: Option<(TiltCaps, Plan)> = None;
        for _ in 0..HALVINGS {
            if let Some(found) = self.best_crackle(template, snap, crackle, tilt.crackle)? {
                crackle = found.0.higher[1];
                here = Some(found);
                break;
            }
            snap *= 0.5;
            crackle *= 0.25;
        }
        let Some(mut here) = here else {
            return Ok(None);
        };
        let capped = |s: f64| tilt.snap.map_or(s, |cap| s.min(cap));
        let (mut below, mut above) = (None, None);
        for up in [true, false] {
            for _ in 0..HALVINGS {
                let next = capped(if up {
                    snap * SNAP_STEP
                } else {
                    snap / SNAP_STEP
                });
                if next == snap {
                    break;
                }
                match self.best_crackle(template, next, crackle, tilt.crackle)? {
                    Some(found) if faster(&found.1, &here.1) => {
                        if up {
                            below = Some(snap);
                        } else {
                            above = Some(snap);
                        }
                        snap = next;
                        crackle = found.0.higher[1];
                        here = found;
                    }
                    _ => {
                        if up {
                            above = Some(next);
                        } else {
                            below = Some(next);
                        }
                        break;
                    }
                }
            }
            if below.is_some() {
                break; // it went up: no need to look down
            }
        }
        for side in [below, above] {
            let Some(mut other) = side else { continue };
            for _ in 0..SNAP_REFINEMENTS {
                let mid = (snap * other).sqrt();
                match self.best_crackle(template, mid, crackle, tilt.crackle)? {
                    Some(found) if faster(&found.1, &here.1) => {
                        other = snap;
                        snap = mid;
                        crackle = found.0.higher[1];
                        here = found;
                    }
                    _ => other = mid,
                }
            }
        }
        Ok(Some(here))
    }
}

/// The angle of the load from the vertical (rad) a tray tilting by the
/// share `compensation` of it may allow: the tilt `k phi` within
/// `max_tilt` and what is left, `(1 - k) phi`, within `residual`.
pub fn load_angle(max_tilt: f64, compensation: f64, residual: f64) -> f64 {
    let tilt = max_tilt / compensation;
    if compensation < 1.0 {
        tilt.min(residual / (1.0 - compensation))
    } else {
        tilt
    }
}

/// The angle (rad) of the load from the tray normal the payload is left to
/// take when the tray tilts by less than the full load angle:
/// [`PAYLOAD_SHARE`] of `atan(r / g)`, `r` the smallest level-tray
/// acceleration that reaches the margin in any direction (tipping or
/// sliding).
///
/// # Errors
/// The payload's balance condition errors.
pub fn residual_angle(request: &PlanRequest) -> Result<f64> {
    let mut settings = waiter_stability::LimitSettings::default();
    if let Some(m) = request.margin {
        settings.margin = m;
    }
    let balance = request.payload.balance(&settings)?;
    let g = settings.gravity;
    let tipping = balance
        .region()
        .lines()
        .iter()
        .map(|l| l.critical)
        .fold(f64::INFINITY, f64::min);
    let sliding = balance.friction().map_or(f64::INFINITY, |mu| mu * g);
    Ok(PAYLOAD_SHARE * (settings.margin * tipping.min(sliding) / g).atan())
}

/// Minimum time against the robot for a tilting tray (the request has
/// `tilt` set). For each compensation of [`COMPENSATIONS`] (or the one
/// asked for) and each jerk of [`JERK_SHARES`] times the jerk cap, the
/// snap and crackle are searched ([`Search::best_snap`]) for the shortest
/// plan that verifies with every joint within [`JOINT_USAGE_TARGET`]; the
/// shortest of all is kept, with its [`TiltReport`] and the level tray's
/// duration ([`plan_level_duration`]). The jerks are walked while they
/// gain (the first miss ends them), the compensations until two misses.
///
/// # Errors
/// [`WaiterError::InvalidArgument`] for a request without tilt or a
/// payload without parts; the last verification failure when no start
/// verifies (exit 3); any other planning error at once.
pub fn plan_tilted(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
    scale: f64,
) -> Result<Plan> {
    let tilt = request.tilt.ok_or_else(|| WaiterError::InvalidArgument {
        name: "tilt",
        value: "none".into(),
        reason: "plan_tilted needs a request with tilt".into(),
    })?;
    let jerk_cap = request.jerk * scale;
    let gravity = waiter_stability::LimitSettings::default().gravity;
    let residual = residual_angle(request)?;
    // the joints' limits share the rotation (unless the caller chose)
    let weighted = PlanSettings {
        redundancy: Some(settings.redundancy.unwrap_or(Redundancy::LimitWeighted)),
        ..*settings
    };
    let caller_settings = settings;
    let settings = &weighted;
    let mut search = Search {
        robot,
        request,
        settings,
        scale,
        evaluations: 0,
        last_failure: None,
        ticks: 0,
        exhausted: false,
    };
    let fixed = tilt.compensation.map(|k| [k]);
    let compensations: &[f64] = match &fixed {
        Some(k) => k,
        None => &COMPENSATIONS,
    };
    // The level tray first: a tilting candidate that cannot beat it is not
    // planned. A candidate's lower bound is the order-3 minimum time of
    // each segment at its caps (the velocity, the acceleration its load
    // angle allows, its jerk): an order-5 profile within the same caps is
    // a motion that problem admits, so it takes at least as long, and a
    // blended path at least as long as its longest segment.
    // (the level tray at the caller's settings: minimum-norm by default)
    let level = level_plan(robot, request, caller_settings, scale);
    let level_time = level.as_ref().map_or(f64::INFINITY, |p| p.path.duration());
    let bound_request = PlanRequest {
        order: 3,
        ..request.clone()
    };
    let lower_bound = |compensation: f64, angle: f64, jerk: f64| -> Result<f64> {
        let caps = TiltCaps {
            compensation,
            load_angle: angle,
            jerk,
            higher: [0.0; 2],
        };
        let stage = crate::plan::path_stage(robot, &bound_request, scale, Some(&caps))?;
        Ok(stage
            .path
            .segments()
            .iter()
            .map(|s| s.duration())
            .fold(0.0, f64::max))
    };
    let mut pruned = 0;
    let mut bounds_seen = f64::INFINITY;
    let mut best: Option<(TiltCaps, Plan)> = None;
    let better = |here: &(TiltCaps, Plan), best: &Option<(TiltCaps, Plan)>| {
        best.as_ref().is_none_or(|(_, b)| faster(&here.1, b))
    };
    let mut misses = 0;
    for &compensation in compensations {
        let angle = load_angle(tilt.max_tilt, compensation, residual);
        let acceleration = gravity * angle.tan();
        let mut best_here: Option<(TiltCaps, Plan)> = None;
        for share in JERK_SHARES {
            // the time to beat: the level plan's, or the best tilted one's
            let to_beat = best
                .as_ref()
                .map_or(level_time, |(_, b)| b.path.duration().min(level_time));
            let bound = match lower_bound(compensation, angle, jerk_cap * share) {
                Ok(bound) => bound,
                // caps no profile meets (a payload the angle cannot move)
                Err(e) if e.exit_code() == crate::error::EXIT_INVALID => return Err(e),
                Err(_) => f64::INFINITY,
            };
            bounds_seen = bounds_seen.min(bound);
            if bound >= to_beat * (1.0 - DURATION_GAIN) {
                // a lower jerk only lengthens the bound
                pruned +=
                    JERK_SHARES.len() - JERK_SHARES.iter().position(|&s| s == share).unwrap_or(0);
                break;
            }
            let template = TiltCaps {
                compensation,
                load_angle: angle,
                jerk: jerk_cap * share,
                higher: [0.0; 2],
            };
            match search.best_snap(&template, acceleration, &tilt)? {
                Some(here) if better(&here, &best_here) => best_here = Some(here),
                _ => {
                    if best_here.is_some() {
                        break;
                    }
                }
            }
        }
        match best_here {
            Some(here) if better(&here, &best) => {
                best = Some(here);
                misses = 0;
            }
            _ => {
                misses += 1;
                if misses == 2 && best.is_some() {
                    break;
                }
            }
        }
    }
    let tilted_wins = best
        .as_ref()
        .is_some_and(|(_, b)| b.path.duration() < level_time * (1.0 - DURATION_GAIN));
    if !tilted_wins {
        if let Ok(mut plan) = level {
            plan.tilt_declined = Some(TiltDeclined {
                max_tilt_cap: tilt.max_tilt,
                level_duration: plan.path.duration(),
                tilted_duration: best
                    .as_ref()
                    .map_or(bounds_seen, |(_, b)| b.path.duration()),
                evaluations: search.evaluations,
                pruned,
                search_ticks: search.ticks,
                search_cut: search.exhausted,
            });
            return Ok(plan);
        }
    }
    let Some((caps, mut plan)) = best else {
        return Err(search.last_failure.unwrap_or(WaiterError::InvalidArgument {
            name: "tilt",
            value: crate::error::short(tilt.max_tilt),
            reason: "no tilting plan was tried".into(),
        }));
    };
    plan.tilt = Some(TiltReport {
        max_tilt_cap: tilt.max_tilt,
        max_rad: plan.verification.max_tray_tilt_rad,
        level_duration: level.ok().map(|p| p.duration()),
        compensation: caps.compensation,
        acceleration: (gravity * caps.load_angle.tan()).min(request.accel.unwrap_or(f64::INFINITY)),
        jerk: caps.jerk,
        snap: caps.higher[0],
        crackle: caps.higher[1],
        binding: binding(&plan, request, jerk_cap),
        joint_binding: joint_binding(&plan),
        evaluations: search.evaluations,
        search_ticks: search.ticks,
        search_cut: search.exhausted,
    });
    Ok(plan)
}

/// The same request planned with a level tray (order 3 as the paper plans
/// it), at the tilting search's settings.
fn level_plan(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
    scale: f64,
) -> Result<Plan> {
    let level = PlanRequest {
        tilt: None,
        order: 3,
        ..request.clone()
    };
    crate::plan::plan_scaled(robot, &level, settings, scale)
}

/// The duration (s) of the same request planned with a level tray, for
/// comparison (order 3 as the paper plans it; `None` when a level tray
/// cannot do it).
pub fn plan_level_duration(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
) -> Option<f64> {
    level_plan(robot, request, settings, 1.0)
        .ok()
        .map(|p| p.duration())
}
