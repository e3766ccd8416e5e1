//! Tray paths in 3D: straight segments through via points, each a
//! rest-to-rest minimum-time s-curve under the payload's limits along its
//! own direction, overlapped in time at the via points (blended corners).
//!
//! The tray position is the start plus the sum of the segments'
//! displacements,
//!
//! ```text
//! p(t) = p_0 + sum_i u_i s_i(t - t_i),
//! ```
//!
//! `u_i` the unit direction of segment `i`, `s_i` its s-curve (0 before it
//! starts, its length `L_i` after it ends) and `t_i` its start time. Every
//! `s_i` starts and ends at rest, so every layer of `p` below the top one is
//! continuous and each is an exact piecewise polynomial. Stop-and-go is
//! `t_{i+1} = t_i + D_i`; a blend starts segment `i + 1` an overlap `o_i`
//! earlier, while segment `i` brakes. During an overlap only the two
//! segments move (`o_{i-1} + o_i <= D_i`), and the overlap is the largest
//! for which, at every sample of it,
//!
//! - the speed `|v|` is within the cap `V`,
//! - the acceleration vector (tangential and normal together, 3D) is inside
//!   the payload's admissible region with the margin (the balance condition
//!   of `waiter-stability` on a level tray), and its vertical part within
//!   `margin * g`,
//! - the tray passes the via point within the blend radius `R`.
//!
//! Two shapes are tried at each corner and the one that ends the next
//! segment sooner is kept: the segments as planned, and the segments with
//! the braking of the first and the speed-up of the second planned to the
//! same acceleration cap (`min(A2_i, A1_{i+1})`), so that the two velocity
//! profiles mirror each other and their sum stays near `V` through the
//! corner instead of exceeding it.
//!
//! Each segment's caps come from its 3D direction `u = (u_h, u_z)`: the
//! payload's horizontal limits `c` along `u_h` (speed-up and braking apart,
//! in the payload frame) scale with the effective gravity `g + a_z`, so a
//! speed-up of magnitude `A` is admissible while `A |u_h| <= c (g + A u_z) /
//! g`, i.e. `A <= c / (|u_h| - c u_z / g)`, and a braking of magnitude `B`
//! while `B <= c / (|u_h| + c u_z / g)`; the vertical acceleration is
//! capped at `margin * g` either way, so `g + a_z` never falls below
//! `(1 - margin) g`. A horizontal segment gets exactly the payload's
//! limits.

use nalgebra::Vector3;
use waiter_mintime::{LayerCaps, Method, Request, Solution};
use waiter_stability::{TrayLimits, TrayMotion};

pub use crate::carried::PathObject;
use crate::error::{Result, WaiterError};
use crate::profile::plan_profile;

/// The default blend radius (m): the tray may pass a via point 3 cm away.
pub const DEFAULT_BLEND: f64 = 0.03;

/// The most points (via points and the end) a path may have.
pub const MAX_PATH_POINTS: usize = 64;

/// A segment shorter than this (m) is refused: its direction is not
/// defined.
pub const MIN_SEGMENT_LENGTH: f64 = 1e-6;

/// The blend search samples each overlap at this rate (Hz).
pub const BLEND_SAMPLE_RATE: f64 = 1000.0;

/// Overlaps tried on a uniform grid before bisection refines the largest
/// admissible one.
const BLEND_GRID: usize = 8;

/// Bisections between the largest admissible grid overlap and the next:
/// the overlap to 1 / (8 * 2^16) of its range, below a microsecond.
const BLEND_BISECTIONS: usize = 16;

/// Rounding allowed on the acceleration bounds in the blend search
/// (relative).
const ROUNDING: f64 = 1e-9;

/// The blend search holds the speed this fraction below the cap: between
/// two samples `h` apart `|v|` can rise by at most `M h^2 / 8`, `M` its
/// second derivative's bound (`2 J + |a|^2 / |v|`), which is below 1e-4 of
/// the cap for the caps the payloads allow.
pub const SPEED_HEADROOM: f64 = 1e-4;

/// One straight segment of a path.
#[derive(Clone, Debug)]
pub struct Segment {
    /// Unit direction in the base frame.
    pub direction: Vector3<f64>,
    /// Length (m).
    pub length: f64,
    /// When it starts moving (s).
    pub start_time: f64,
    /// The acceleration caps along it (speed-up, braking; m/s^2).
    pub limits: TrayLimits,
    /// Its rest-to-rest profile (position along the segment, m).
    pub solution: Solution,
}

impl Segment {
    /// Its duration (s).
    pub fn duration(&self) -> f64 {
        self.solution.duration()
    }

    /// When it comes to rest (s).
    pub fn end_time(&self) -> f64 {
        self.start_time + self.duration()
    }

    /// `[position, velocity, acceleration, jerk]` along the segment at path
    /// time `t` (0 before it starts, at rest at its length after it ends).
    #[inline]
    pub fn state_at(&self, t: f64) -> [f64; 4] {
        let local = t - self.start_time;
        if local <= 0.0 {
            return [0.0; 4];
        }
        let s = self.solution.profile.state_at(local);
        [s.position(), s.velocity(), s.acceleration(), s.jerk()]
    }
}

/// The tray's position, velocity, acceleration and jerk on a path (base
/// frame, SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathState {
    /// Position (m).
    pub position: Vector3<f64>,
    /// Velocity (m/s).
    pub velocity: Vector3<f64>,
    /// Acceleration (m/s^2).
    pub acceleration: Vector3<f64>,
    /// Jerk (m/s^3); a step where a segment's profile switches jerk.
    pub jerk: Vector3<f64>,
}

/// A planned tray path: immutable, query it with [`TrayPath::state_at`].
#[derive(Clone, Debug)]
pub struct TrayPath {
    points: Vec<Vector3<f64>>,
    segments: Vec<Segment>,
    blend: f64,
    stop_and_go_duration: f64,
}

impl TrayPath {
    /// The absolute points: the start, the via points, the end (m).
    pub fn points(&self) -> &[Vector3<f64>] {
        &self.points
    }

    /// The segments, in order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The blend radius it was planned with (m).
    pub fn blend(&self) -> f64 {
        self.blend
    }

    /// The length of the polyline through its points (m).
    pub fn length(&self) -> f64 {
        self.segments.iter().map(|s| s.length).sum()
    }

    /// When the last segment comes to rest (s).
    pub fn duration(&self) -> f64 {
        self.segments
            .iter()
            .map(Segment::end_time)
            .fold(0.0, f64::max)
    }

    /// The duration stopping at every via point: the sum of the segments'
    /// rest-to-rest minimum times at their own caps (s).
    pub fn stop_and_go_duration(&self) -> f64 {
        self.stop_and_go_duration
    }

    /// The tray position at `t` (m, base frame). Does not allocate.
    #[inline]
    pub fn position(&self, t: f64) -> Vector3<f64> {
        let mut p = self.points[0];
        for s in &self.segments {
            p += s.direction * s.state_at(t)[0];
        }
        p
    }

    /// The tray's state at `t`. Does not allocate.
    pub fn state_at(&self, t: f64) -> PathState {
        let mut state = PathState {
            position: self.points[0],
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            jerk: Vector3::zeros(),
        };
        for s in &self.segments {
            let [p, v, a, j] = s.state_at(t);
            state.position += s.direction * p;
            state.velocity += s.direction * v;
            state.acceleration += s.direction * a;
            state.jerk += s.direction * j;
        }
        state
    }

    /// The segment that is moving at `t` (the later one during a blend;
    /// the last one after the end).
    pub fn segment_at(&self, t: f64) -> usize {
        self.segments
            .iter()
            .rposition(|s| s.start_time <= t)
            .unwrap_or(0)
    }
}

/// What a path is planned from (lengths in m, SI units throughout).
#[derive(Clone, Copy, Debug)]
pub struct PathLimits<'a> {
    /// The objects carried, each judged on its own: the caps are the
    /// tightest over them (one for a plan of one payload).
    pub objects: &'a [PathObject<'a>],
    /// Safety margin, as in the payload's limits.
    pub margin: f64,
    /// Gravity (m/s^2).
    pub gravity: f64,
    /// Overrides of the payload's horizontal speed-up and braking limits.
    pub overrides: (Option<f64>, Option<f64>),
    /// The limit settings (margin, gravity, trial statistic).
    pub settings: &'a waiter_stability::LimitSettings,
    /// Velocity cap (m/s).
    pub velocity: f64,
    /// Jerk cap (m/s^3).
    pub jerk: f64,
    /// Profile order.
    pub order: usize,
    /// Planner.
    pub method: Method,
    /// Eq. 24's weight (optimize only).
    pub effort_weight: Option<f64>,
    /// Scale of every cap (`--fit`), `(0, 1]`.
    pub scale: f64,
    /// `Some(angle)` (rad) when the tray tilts to cancel the inertial load
    /// ([`crate::tilt`]): the acceleration is then bounded by the angle of
    /// the load `a - g` from the vertical, `|a_h| <= tan(angle) (g + a_z)`,
    /// instead of the payload's level-tray limits (the tilt takes the load
    /// off the payload, up to what it leaves, which the angle accounts
    /// for).
    pub tilt: Option<f64>,
    /// Explicit caps of the layers above the jerk (snap, crackle, ...),
    /// in order; a layer beyond the slice gets the default growth
    /// ([`profile_request`]). Not scaled by `scale`.
    pub higher: &'a [f64],
}

impl PathLimits<'_> {
    /// The payload's horizontal limits along base-frame horizontal unit
    /// direction `horizontal` (speed-up, braking), overrides applied.
    fn horizontal(
        &self,
        horizontal: [f64; 2],
        first: bool,
        segment: Option<usize>,
    ) -> Result<(f64, f64)> {
        if let Some(angle) = self.tilt {
            // compensated up to the load angle, in every direction
            let cap = self.gravity * angle.tan();
            return Ok((
                self.overrides.0.map_or(cap, |a| a.min(cap)),
                self.overrides.1.map_or(cap, |a| a.min(cap)),
            ));
        }
        let (mut speed_up, mut braking) = (f64::INFINITY, f64::INFINITY);
        for object in self.objects {
            let r = &object.base_to_payload;
            let d = if first {
                object.first_direction
            } else {
                [
                    r[0][0] * horizontal[0] + r[0][1] * horizontal[1],
                    r[1][0] * horizontal[0] + r[1][1] * horizontal[1],
                ]
            };
            let report = object
                .carried
                .limits(d, self.settings)
                .map_err(|e| object.carried.name_uncovered(e.into(), segment))?;
            speed_up = speed_up.min(report.limits.speed_up);
            braking = braking.min(report.limits.braking);
        }
        Ok((
            self.overrides.0.unwrap_or(speed_up),
            self.overrides.1.unwrap_or(braking),
        ))
    }

    /// The speed-up and braking caps along 3D unit direction `u` (see the
    /// module documentation), before the fit scale; `first` for the first
    /// segment with a horizontal part (its payload direction is
    /// [`PathObject::first_direction`]).
    pub fn along(&self, u: &Vector3<f64>, first: bool) -> Result<TrayLimits> {
        self.along_segment(u, first, None)
    }

    /// [`PathLimits::along`] for segment `segment` (1-based, named in the
    /// errors).
    fn along_segment(
        &self,
        u: &Vector3<f64>,
        first: bool,
        segment: Option<usize>,
    ) -> Result<TrayLimits> {
        let h = u.x.hypot(u.y);
        let vertical = self.margin * self.gravity;
        let (mut speed_up, mut braking) = (f64::INFINITY, f64::INFINITY);
        if h > 0.0 {
            let (c_up, c_down) = self.horizontal([u.x / h, u.y / h], first, segment)?;
            if u.z == 0.0 {
                // level: the payload's limits themselves (h is 1 to rounding)
                (speed_up, braking) = (c_up, c_down);
            } else {
                let k_up = h - c_up * u.z / self.gravity;
                if k_up > 0.0 {
                    speed_up = c_up / k_up;
                }
                let k_down = h + c_down * u.z / self.gravity;
                if k_down > 0.0 {
                    braking = c_down / k_down;
                }
            }
        }
        if u.z != 0.0 {
            speed_up = speed_up.min(vertical / u.z.abs());
            braking = braking.min(vertical / u.z.abs());
        }
        for (name, value) in [("speed-up limit", speed_up), ("braking limit", braking)] {
            if value.is_nan() || value <= 0.0 || value.is_infinite() {
                return Err(WaiterError::InvalidArgument {
                    name: "payload",
                    value: crate::error::short(value),
                    reason: format!("the payload's {name} is not positive: it cannot be moved"),
                });
            }
        }
        Ok(TrayLimits { speed_up, braking })
    }

    /// The profile request of a segment of `length` with `caps` (already
    /// scaled).
    fn request(&self, length: f64, caps: TrayLimits) -> Request {
        profile_request_with(
            self.order,
            length,
            self.velocity * self.scale,
            self.jerk * self.scale,
            caps,
            self.higher,
        )
    }

    fn solve(&self, length: f64, caps: TrayLimits) -> Result<Solution> {
        plan_profile(&self.request(length, caps), self.method, self.effort_weight)
    }

    /// The horizontal acceleration (per unit of `(g + a_z) / g`) that is
    /// admissible in every direction: the margin times the smallest
    /// critical value of the region's lines (the gauge is at most `|sigma|`
    /// over it) and of friction, `g mu`; a little below, for rounding.
    pub fn inner_radius(&self) -> f64 {
        if let Some(angle) = self.tilt {
            let overrides = self
                .overrides
                .0
                .unwrap_or(f64::INFINITY)
                .min(self.overrides.1.unwrap_or(f64::INFINITY));
            return (self.gravity * angle.tan()).min(overrides) * (1.0 - 1e-6);
        }
        let radius = self
            .objects
            .iter()
            .map(|o| crate::carried::smallest_limit(&o.carried.balance, self.gravity))
            .fold(f64::INFINITY, f64::min);
        self.margin * radius * (1.0 - 1e-6)
    }

    /// Is the acceleration `a` (base frame) admissible: inside the region
    /// with the margin, and its vertical part within `margin * g`?
    /// `inner_radius` is [`PathLimits::inner_radius`]: inside it the answer
    /// is yes without the balance condition's evaluation.
    fn admissible(&self, a: &Vector3<f64>, inner_radius: f64) -> bool {
        if a.z.abs() > self.margin * self.gravity * (1.0 + ROUNDING) {
            return false;
        }
        let effective = (self.gravity + a.z) / self.gravity;
        if a.x.hypot(a.y) <= inner_radius * effective {
            return true;
        }
        if self.tilt.is_some() {
            // the tilt cap is the whole condition
            return false;
        }
        // every object at once (on a level tray without rotation each
        // feels the same acceleration)
        self.objects.iter().all(|object| {
            let r = &object.base_to_payload;
            let local = [
                r[0][0] * a.x + r[0][1] * a.y + r[0][2] * a.z,
                r[1][0] * a.x + r[1][1] * a.y + r[1][2] * a.z,
                r[2][0] * a.x + r[2][1] * a.y + r[2][2] * a.z,
            ];
            match object
                .carried
                .balance
                .evaluate(&TrayMotion::level(local, self.gravity))
            {
                Ok(state) => state.within(self.margin * (1.0 + ROUNDING)).is_ok(),
                Err(_) => false,
            }
        })
    }
}

/// The profile request for an order-`order` move of `distance` with speed
/// cap `velocity`, jerk `jerk` and acceleration caps `caps`: layers above
/// the acceleration are capped at `J (J / A)^(k-3)`, the top layer likewise
/// (for order 2 the top layer is the acceleration).
pub fn profile_request(
    order: usize,
    distance: f64,
    velocity: f64,
    jerk: f64,
    caps: TrayLimits,
) -> Request {
    profile_request_with(order, distance, velocity, jerk, caps, &[])
}

/// [`profile_request`] with explicit caps of the layers above the jerk:
/// `higher[0]` the snap, `higher[1]` the crackle, ...; the layers beyond
/// `higher` keep the growth `J / A` per layer from the last one given.
///
/// ```
/// use waiter_stability::TrayLimits;
/// let caps = TrayLimits { speed_up: 3.0, braking: 3.0 };
/// let r = waiter::path::profile_request_with(5, 0.4, 1.0, 9.0, caps, &[100.0, 2000.0]);
/// assert_eq!(r.layers[2].speed_up, 100.0);
/// assert_eq!(r.top, 2000.0);
/// ```
pub fn profile_request_with(
    order: usize,
    distance: f64,
    velocity: f64,
    jerk: f64,
    caps: TrayLimits,
    higher: &[f64],
) -> Request {
    let (a1, a2) = (caps.speed_up, caps.braking);
    let mut layers = Vec::new();
    let top = if order == 2 {
        a1.min(a2)
    } else {
        layers.push(LayerCaps {
            speed_up: a1,
            braking: a2,
        });
        let ratio = jerk / a1.min(a2);
        let mut cap = jerk;
        for k in 3..order {
            layers.push(LayerCaps {
                speed_up: cap,
                braking: cap,
            });
            cap = higher.get(k - 3).copied().unwrap_or(cap * ratio);
        }
        cap
    };
    Request {
        order,
        distance,
        velocity,
        layers,
        top,
    }
}

/// The directions and lengths of the segments from the start through
/// `points` (relative to the start, so the first segment is exactly its
/// point).
fn polyline(points: &[Vector3<f64>]) -> Result<Vec<(Vector3<f64>, f64)>> {
    let mut from = Vector3::zeros();
    let mut out = Vec::with_capacity(points.len());
    for (i, &to) in points.iter().enumerate() {
        let d = to - from;
        // a horizontal segment's direction as the straight planner had it
        let length = if d.z == 0.0 { d.x.hypot(d.y) } else { d.norm() };
        if length.is_nan() || length < MIN_SEGMENT_LENGTH || length.is_infinite() {
            return Err(WaiterError::InvalidArgument {
                name: "points",
                value: format!("segment {} of length {length:e} m", i + 1),
                reason: format!(
                    "every segment must be at least {MIN_SEGMENT_LENGTH} m long (two equal points?)"
                ),
            });
        }
        out.push((d / length, length));
        from = to;
    }
    Ok(out)
}

/// Plans the path from `start` (absolute, base frame) through `points`
/// (relative to `start`: the via points, then the end): every segment's
/// minimum-time profile at its own caps, then the largest admissible
/// overlap at each via point (none with `blend = 0`).
///
/// # Errors
/// [`WaiterError::InvalidArgument`] for a degenerate segment or a payload
/// that cannot move along one; planner errors for a segment.
pub fn plan_path(
    start: Vector3<f64>,
    points: &[Vector3<f64>],
    blend: f64,
    limits: &PathLimits,
) -> Result<TrayPath> {
    let legs = polyline(points)?;
    let mut caps = Vec::with_capacity(legs.len());
    let mut segments: Vec<Segment> = Vec::with_capacity(legs.len());
    let mut first = true;
    for (index, (u, length)) in legs.iter().enumerate() {
        let c = limits.along_segment(u, first && u.x.hypot(u.y) > 0.0, Some(index + 1))?;
        first &= u.x.hypot(u.y) == 0.0;
        let c = TrayLimits {
            speed_up: c.speed_up * limits.scale,
            braking: c.braking * limits.scale,
        };
        caps.push(c);
        segments.push(Segment {
            direction: *u,
            length: *length,
            start_time: 0.0,
            limits: c,
            solution: limits.solve(*length, c)?,
        });
    }
    let stop_and_go_duration = segments.iter().map(Segment::duration).sum();
    let mut all = Vec::with_capacity(points.len() + 1);
    all.push(start);
    all.extend(points.iter().map(|p| start + p));
    // stop-and-go first; then each corner in turn
    for i in 1..segments.len() {
        segments[i].start_time = segments[i - 1].end_time();
    }
    if blend > 0.0 {
        for corner in 0..segments.len().saturating_sub(1) {
            blend_corner(&mut segments, &caps, corner, blend, limits)?;
        }
    }
    Ok(TrayPath {
        points: all,
        segments,
        blend,
        stop_and_go_duration,
    })
}

/// The largest overlap at the via point where segment `corner` ends, over
/// the two corner shapes; shifts the later segments with it.
fn blend_corner(
    segments: &mut [Segment],
    caps: &[TrayLimits],
    corner: usize,
    blend: f64,
    limits: &PathLimits,
) -> Result<()> {
    let (first, second) = (corner, corner + 1);
    // the plain shape, then the matched one
    let matched = caps[first].braking.min(caps[second].speed_up);
    let mut best: Option<(f64, Segment, Segment)> = None;
    for shape in 0..2 {
        let mut a = segments[first].clone();
        let mut b = segments[second].clone();
        if shape == 1 {
            if matched >= a.limits.braking && matched >= b.limits.speed_up {
                continue; // the same as the plain shape
            }
            a.limits.braking = matched;
            a.solution = limits.solve(a.length, a.limits)?;
            b.limits.speed_up = matched;
            b.solution = limits.solve(b.length, b.limits)?;
            // the changed first segment must still pass its earlier corner
            if corner > 0 {
                let before = &segments[corner - 1];
                if a.start_time < before.end_time()
                    && !corner_admissible(before, &a, limits).is_some_and(|d| d <= blend)
                {
                    continue;
                }
            }
        }
        // segment `first` may not overlap both neighbours at once
        let earliest = if corner > 0 {
            segments[corner - 1].end_time().max(a.start_time)
        } else {
            a.start_time
        };
        let largest = (a.end_time() - earliest).min(b.duration()).max(0.0);
        let ok = |overlap: f64, b: &mut Segment| -> bool {
            b.start_time = a.end_time() - overlap;
            corner_admissible(&a, b, limits).is_some_and(|d| d <= blend)
        };
        // the largest admissible overlap on a grid, then bisection up to
        // the next grid point (which is not admissible)
        let mut found = 0.0;
        for k in 1..=BLEND_GRID {
            let overlap = largest * k as f64 / BLEND_GRID as f64;
            if ok(overlap, &mut b) {
                found = overlap;
            }
        }
        if found < largest {
            let (mut good, mut bad) = (found, found + largest / BLEND_GRID as f64);
            for _ in 0..BLEND_BISECTIONS {
                let mid = 0.5 * (good + bad);
                if ok(mid, &mut b) {
                    good = mid;
                } else {
                    bad = mid;
                }
            }
            found = good;
        }
        b.start_time = a.end_time() - found;
        let end = b.end_time();
        if best.as_ref().is_none_or(|(e, _, _)| end < *e) {
            best = Some((end, a, b));
        }
    }
    if let Some((_, a, b)) = best {
        let shift = b.start_time - segments[second].start_time;
        segments[first] = a;
        segments[second] = b;
        for s in &mut segments[second + 1..] {
            s.start_time += shift;
        }
    }
    Ok(())
}

/// Over the overlap of `a` and the following `b`: `None` if the speed or
/// the acceleration leaves its bounds at a sample, else the smallest
/// distance from the point where `a` ends (the via point) to the path.
fn corner_admissible(a: &Segment, b: &Segment, limits: &PathLimits) -> Option<f64> {
    let (from, to) = (b.start_time, a.end_time());
    if to <= from {
        return Some(0.0);
    }
    let samples = ((to - from) * BLEND_SAMPLE_RATE).ceil().max(1.0) as usize;
    let speed_cap = limits.velocity * limits.scale * (1.0 - SPEED_HEADROOM);
    // The admissible accelerations are a convex set (the support region's
    // cone and the friction cone, scaled by g + a_z), and for order 3 the
    // acceleration is linear between the profiles' knots: checking it at
    // every knot in the window, besides the uniform samples, checks it
    // everywhere.
    fn knots(s: &Segment, from: f64, to: f64) -> impl Iterator<Item = f64> + '_ {
        let start = s.start_time;
        s.solution
            .profile
            .knots()
            .iter()
            .map(move |k| start + k)
            .filter(move |t| *t > from && *t < to)
    }
    let uniform = (0..=samples).map(|k| from + (to - from) * k as f64 / samples as f64);
    let inner_radius = limits.inner_radius();
    let mut closest = f64::INFINITY;
    for t in uniform.chain(knots(a, from, to)).chain(knots(b, from, to)) {
        let [pa, va, aa, _] = a.state_at(t);
        let [pb, vb, ab, _] = b.state_at(t);
        let offset = a.direction * (pa - a.length) + b.direction * pb;
        let v = a.direction * va + b.direction * vb;
        let acc = a.direction * aa + b.direction * ab;
        let speed = v.norm();
        if speed.is_nan() || speed > speed_cap || !limits.admissible(&acc, inner_radius) {
            return None;
        }
        closest = closest.min(offset.norm());
    }
    Some(closest)
}
