//! The general balance condition of an object resting on a moving tray:
//! the zero-moment point of the contact inside the support region and the
//! contact force inside the friction cone, for any tray orientation,
//! acceleration and rotation (docs/math.md, "The balance condition").
//!
//! Eqs. 3-6 are its special case: a level tray accelerating horizontally
//! along one direction.
//!
//! Everything is expressed in the payload frame `P`: origin on the tray
//! surface, `z` along the tray normal, `x` the payload's own `x` axis (the
//! axis of its inclined-plane trials).
//!
//! The condition is written on the *normalised load* `sigma = (c - p) / h`,
//! with `p` the zero-moment point on the tray, `c` the centre of mass's
//! ground point and `h` its height:
//!
//! ```text
//! f     = a_c - g_P                    contact force per unit mass (m/s^2)
//! a_c   = a_o + al x c + w x (w x c)   centre-of-mass acceleration
//! tau   = K al + w x (K w)             moment about the centre of mass per unit mass, K = I_c / m
//! sigma = ((f_x + tau_y / h) / f_z, (f_y - tau_x / h) / f_z)
//! ```
//!
//! The object keeps still while `f_z > 0` (it presses on the tray), `sigma`
//! lies in the [`SupportRegion`] (the footprint seen from the centre of mass,
//! intersected with what the trials measured), and `|f_xy| <= mu f_z`.
//! A level tray accelerating at `a` horizontally gives `sigma = a / g`, so
//! the region's extent along a direction is `tan(theta*)` of eq. 5.

use crate::error::{Result, StabilityError};
use crate::limits::{LimitSource, TippingLimit};
use crate::motion::TrayMotion;

/// A line of the support region: `normal . sigma <= critical / gravity`,
/// i.e. the load that tips the object about one edge, as an acceleration
/// of a level tray along `normal`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupportLine {
    /// Unit normal in the load plane (payload frame).
    pub normal: [f64; 2],
    /// The critical level-tray acceleration along `normal` (m/s^2, >= 0):
    /// `g b / h` for a footprint edge `b` away from the centre of mass, or
    /// a trial's `g tan(theta*)`.
    pub critical: f64,
    /// Which description of the payload this line comes from.
    pub source: LimitSource,
}

/// The set of normalised loads `sigma` the object tolerates without
/// tipping: the intersection of half-planes [`SupportLine`]. Convex, and
/// contains `sigma = 0` (the object stands at rest on a level tray).
///
/// Built by [`crate::Payload::balance`]: the footprint's edges (from the
/// geometry) and, with inclined-plane trials, the two lines
/// `sigma_x <= tan(theta_back)` and `-sigma_x <= tan(theta_front)`. A
/// direction's limit is therefore never above what either the trials or
/// the geometry support, and it changes continuously with the direction.
#[derive(Clone, Debug, PartialEq)]
pub struct SupportRegion {
    lines: Vec<SupportLine>,
    gravity: f64,
    /// The gauge's polar points `u_i = g n_i / c_i` of the lines with a
    /// positive critical value: their convex hull, counter-clockwise,
    /// vertex `j` starting edge `j`, rotated so that the edges' outward
    /// normal angles (`normal_angles`) increase. The gauge is `max(0, max_i
    /// u_i . sigma)`, the hull's support function: a binary search.
    hull: Vec<[f64; 2]>,
    normal_angles: Vec<f64>,
    /// The normals of lines through the origin (critical 0).
    through_origin: Vec<[f64; 2]>,
}

/// Hulls with fewer vertices than this are searched linearly by
/// [`SupportRegion::gauge`].
const LINEAR_GAUGE: usize = 16;

/// The convex hull of `points`, counter-clockwise from the lowest-leftmost
/// (Andrew's monotone chain; collinear points dropped).
fn convex_hull(mut points: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(points.len() + 1);
    for pass in 0..2 {
        let start = hull.len();
        let ordered: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(points.iter())
        } else {
            Box::new(points.iter().rev())
        };
        for &p in ordered {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop(); // the last point starts the other chain
    }
    hull
}

/// How far the region reaches along a direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reach {
    /// The largest level-tray acceleration along the direction (m/s^2);
    /// infinite when no line bounds it.
    pub critical: f64,
    /// The source of the binding line (`None` when unbounded).
    pub source: Option<LimitSource>,
}

impl SupportRegion {
    /// A region from its lines, at gravity `gravity` (m/s^2).
    ///
    /// # Errors
    /// [`StabilityError::InvalidValue`] for a non-positive gravity, a line
    /// with a zero or non-finite normal, or a negative or non-finite
    /// critical acceleration.
    pub fn new(lines: Vec<SupportLine>, gravity: f64) -> Result<Self> {
        crate::error::positive("gravity", gravity)?;
        let mut unit_lines = Vec::with_capacity(lines.len());
        for (i, line) in lines.into_iter().enumerate() {
            let norm = line.normal[0].hypot(line.normal[1]);
            // (the names are formatted only for an error: a cylinder has
            // thousands of lines)
            if !(norm > 0.0 && norm.is_finite()) {
                crate::error::check(
                    &format!("support line {i} normal"),
                    norm,
                    false,
                    "> 0 in length",
                )?;
            }
            if !(line.critical >= 0.0 && line.critical.is_finite()) {
                crate::error::non_negative(&format!("support line {i} critical"), line.critical)?;
            }
            unit_lines.push(SupportLine {
                normal: [line.normal[0] / norm, line.normal[1] / norm],
                ..line
            });
        }
        let mut through_origin = Vec::new();
        let mut polar = Vec::with_capacity(unit_lines.len());
        for line in &unit_lines {
            if line.critical > 0.0 {
                let scale = gravity / line.critical;
                polar.push([line.normal[0] * scale, line.normal[1] * scale]);
            } else {
                through_origin.push(line.normal);
            }
        }
        let mut hull = convex_hull(polar);
        let mut normal_angles: Vec<f64> = (0..hull.len())
            .map(|j| {
                let (a, b) = (hull[j], hull[(j + 1) % hull.len()]);
                // outward normal of a counter-clockwise edge: (e_y, -e_x)
                (-(b[0] - a[0])).atan2(b[1] - a[1])
            })
            .collect();
        if let Some(first) = normal_angles
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(j, _)| j)
        {
            hull.rotate_left(first);
            normal_angles.rotate_left(first);
        }
        Ok(Self {
            lines: unit_lines,
            gravity,
            hull,
            normal_angles,
            through_origin,
        })
    }

    /// Does a line face every horizontal direction, so that the region is
    /// bounded (a payload with parts), or is it open (tipping trials along
    /// one axis only: nothing is known sideways)? The outward normals'
    /// angles leave no gap of pi or more.
    pub fn is_bounded(&self) -> bool {
        let mut angles: Vec<f64> = self
            .lines
            .iter()
            .map(|l| l.normal[1].atan2(l.normal[0]))
            .collect();
        angles.sort_by(f64::total_cmp);
        let Some((&first, &last)) = angles.first().zip(angles.last()) else {
            return false;
        };
        let widest = angles
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(first + std::f64::consts::TAU - last, f64::max);
        widest < std::f64::consts::PI
    }

    /// The lines.
    pub fn lines(&self) -> &[SupportLine] {
        &self.lines
    }

    /// The gravity the critical accelerations are given at (m/s^2).
    pub fn gravity(&self) -> f64 {
        self.gravity
    }

    /// The gauge of `sigma`: the smallest `s >= 0` with `sigma` in `s`
    /// times the region. 1 on its boundary (the static tipping limit),
    /// `margin` on the boundary of the region shrunk by a safety margin;
    /// infinite outside a line through the origin, NaN for a NaN load.
    /// Allocation-free.
    pub fn gauge(&self, sigma: [f64; 2]) -> f64 {
        if !(sigma[0].is_finite() && sigma[1].is_finite()) {
            return f64::NAN;
        }
        for n in &self.through_origin {
            if n[0] * sigma[0] + n[1] * sigma[1] > 0.0 {
                return f64::INFINITY;
            }
        }
        let dot = |u: &[f64; 2]| u[0] * sigma[0] + u[1] * sigma[1];
        let hull = &self.hull;
        if hull.len() < LINEAR_GAUGE {
            return hull.iter().map(dot).fold(0.0, f64::max);
        }
        // the vertex between the edges whose outward normals bracket
        // sigma's direction maximises u . sigma; its neighbours are
        // evaluated too, against rounding in the angles
        let angle = sigma[1].atan2(sigma[0]);
        let j = self.normal_angles.partition_point(|&a| a < angle) % hull.len();
        let n = hull.len();
        dot(&hull[(j + n - 1) % n])
            .max(dot(&hull[j]))
            .max(dot(&hull[(j + 1) % n]))
            .max(0.0)
    }

    /// [`Self::gauge`] by a scan of every line (the definition), for tests
    /// of the fast search.
    pub fn gauge_by_scan(&self, sigma: [f64; 2]) -> f64 {
        if !(sigma[0].is_finite() && sigma[1].is_finite()) {
            return f64::NAN;
        }
        let mut gauge = 0.0f64;
        for line in &self.lines {
            let towards = line.normal[0] * sigma[0] + line.normal[1] * sigma[1];
            if towards > 0.0 {
                let used = towards * self.gravity / line.critical;
                gauge = gauge.max(if used.is_nan() { f64::INFINITY } else { used });
            }
        }
        gauge
    }

    /// How far the region reaches along `direction` (normalised here): the
    /// critical level-tray acceleration along it, the smallest
    /// `critical / (normal . u)` over the lines facing `u`.
    ///
    /// # Errors
    /// [`StabilityError::InvalidValue`] for a zero or non-finite direction.
    pub fn reach(&self, direction: [f64; 2]) -> Result<Reach> {
        let u = crate::geometry::unit(direction)?;
        let mut best = Reach {
            critical: f64::INFINITY,
            source: None,
        };
        for line in &self.lines {
            let towards = line.normal[0] * u[0] + line.normal[1] * u[1];
            if towards > 0.0 {
                let critical = line.critical / towards;
                if critical < best.critical {
                    best = Reach {
                        critical,
                        source: Some(line.source),
                    };
                }
            }
        }
        Ok(best)
    }

    /// The static tipping limits along the unit `u` (normalised here): how
    /// far the region reaches along `+u` (speed-up: the object leans back)
    /// and `-u` (braking), as critical level-tray accelerations and their
    /// angles `atan(critical / g)`.
    ///
    /// # Errors
    /// [`StabilityError::InvalidValue`] for a bad direction,
    /// [`StabilityError::DirectionNotCovered`] when no line bounds a side.
    pub fn tipping_limits(&self, u: [f64; 2]) -> Result<(TippingLimit, TippingLimit)> {
        if !self.is_bounded() {
            // An open region (tipping trials along one axis, no parts)
            // says nothing sideways: only a direction along a line's
            // normal is known, not one that a line bounds at a grazing
            // angle (9e15 m/s^2 at 1.5708 rad from the trials' axis).
            let v = crate::geometry::unit(u)?;
            let along = self.lines.iter().any(|line| {
                let cross = line.normal[0] * v[1] - line.normal[1] * v[0];
                cross.abs() <= KNOWN_AXIS_TOLERANCE
            });
            if !along {
                return Err(StabilityError::DirectionNotCovered { x: u[0], y: u[1] });
            }
        }
        let limit = |v: [f64; 2]| -> Result<TippingLimit> {
            let reach = self.reach(v)?;
            match reach.source {
                Some(source) if reach.critical.is_finite() => Ok(TippingLimit {
                    tipping_angle: (reach.critical / self.gravity).atan(),
                    critical_acceleration: reach.critical,
                    source,
                }),
                _ => Err(StabilityError::DirectionNotCovered { x: u[0], y: u[1] }),
            }
        };
        Ok((limit(u)?, limit([-u[0], -u[1]])?))
    }
}

/// How far (the sine of the angle) a direction may be from the axis of an
/// open support region ([`SupportRegion::is_bounded`]) and still be planned
/// along it: 1e-6, a sideways acceleration of a millionth of the move's.
pub const KNOWN_AXIS_TOLERANCE: f64 = 1e-6;

/// The mass distribution the rotation terms need: the centre of mass and
/// the inertia about it per unit mass, in the payload frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassDistribution {
    /// Centre of mass `c` (m), `c_z = h > 0`.
    pub centre_of_mass: [f64; 3],
    /// Inertia about the centre of mass divided by the mass (m^2),
    /// symmetric.
    pub inertia_per_mass: [[f64; 3]; 3],
}

/// What the balance condition finds for one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalanceState {
    /// Contact force per unit mass `f = a_c - g_P` (m/s^2); `f_z` is the
    /// normal load, positive while the object presses on the tray.
    pub contact_force: [f64; 3],
    /// The normalised load `sigma = (c - p) / h`.
    pub load: [f64; 2],
    /// The zero-moment point `p` on the tray (m, payload frame); `None`
    /// without a mass distribution.
    pub zero_moment_point: Option<[f64; 2]>,
    /// The gauge of `load` in the support region: 1 at the static tipping
    /// limit; infinite once `f_z <= 0`.
    pub tipping_usage: f64,
    /// `|f_xy| / (mu f_z)`: 1 at the onset of sliding; `None` without a
    /// friction coefficient.
    pub sliding_usage: Option<f64>,
}

/// Why the object does not stay put.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Imbalance {
    /// `f_z <= 0`: the tray falls away from the object (or the load is
    /// NaN).
    LiftsOff,
    /// The zero-moment point leaves the (margin-shrunk) support region.
    TipsOver,
    /// The contact force leaves the (margin-shrunk) friction cone.
    Slides,
}

impl BalanceState {
    /// `Ok` while `f_z > 0`, the tipping usage is at most `bound` and the
    /// sliding usage (when known) too; `bound` is the safety margin (1 =
    /// the static limits). NaN fails.
    ///
    /// # Errors
    /// The first [`Imbalance`] in the order lift-off, tipping, sliding.
    pub fn within(&self, bound: f64) -> std::result::Result<(), Imbalance> {
        // Each test is written so that NaN fails it.
        let pressing = self.contact_force[2] > 0.0;
        if !pressing {
            return Err(Imbalance::LiftsOff);
        }
        let upright = self.tipping_usage <= bound;
        if !upright {
            return Err(Imbalance::TipsOver);
        }
        match self.sliding_usage {
            Some(s) if s.is_nan() || s > bound => Err(Imbalance::Slides),
            _ => Ok(()),
        }
    }
}

/// The relative inset of [`BalanceCondition::level_step`] from the exact
/// edge of the admissible set (rounding).
pub const LEVEL_STEP_INSET: f64 = 1e-12;

/// The balance condition of one payload: its support region, friction and
/// (when known) mass distribution. Immutable; [`Self::evaluate`] does not
/// allocate.
///
/// ```
/// use waiter_stability::{Payload, TrayMotion};
/// let json = r#"{"name": "cube", "friction": 0.5,
///   "parts": [{"box": {"size": [0.1, 0.1, 0.1]}, "mass": 1.0, "position": [0, 0, 0.05]}]}"#;
/// let cube = Payload::from_json(json)?;
/// let balance = cube.balance(&Default::default())?;
/// // Level tray, 2 m/s^2 along x: load 2 / 9.81 against b / h = 1.
/// let state = balance.evaluate(&TrayMotion::level([2.0, 0.0, 0.0], 9.81))?;
/// assert!((state.tipping_usage - 2.0 / 9.81).abs() < 1e-15);
/// assert!((state.sliding_usage.unwrap() - 2.0 / (0.5 * 9.81)).abs() < 1e-15);
/// // The zero-moment point moves back by h a / g.
/// let p = state.zero_moment_point.unwrap();
/// assert!((p[0] + 0.05 * 2.0 / 9.81).abs() < 1e-15);
/// assert!(state.within(1.0).is_ok());
/// # Ok::<(), waiter_stability::StabilityError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct BalanceCondition {
    region: SupportRegion,
    friction: Option<f64>,
    mass: Option<MassDistribution>,
}

impl BalanceCondition {
    /// A condition from its parts (see [`crate::Payload::balance`]).
    ///
    /// # Errors
    /// [`StabilityError::InvalidValue`] for a negative or non-finite
    /// friction, a centre of mass not above the tray or a non-finite
    /// inertia.
    pub fn new(
        region: SupportRegion,
        friction: Option<f64>,
        mass: Option<MassDistribution>,
    ) -> Result<Self> {
        if let Some(mu) = friction {
            crate::error::non_negative("friction", mu)?;
        }
        if let Some(m) = &mass {
            for (i, &c) in m.centre_of_mass.iter().enumerate() {
                crate::error::finite(&format!("centre_of_mass[{i}]"), c)?;
            }
            crate::error::positive("centre_of_mass[2]", m.centre_of_mass[2])?;
            for row in &m.inertia_per_mass {
                for &k in row {
                    crate::error::finite("inertia_per_mass", k)?;
                }
            }
        }
        Ok(Self {
            region,
            friction,
            mass,
        })
    }

    /// The support region.
    pub fn region(&self) -> &SupportRegion {
        &self.region
    }

    /// The static friction coefficient, if known.
    pub fn friction(&self) -> Option<f64> {
        self.friction
    }

    /// The mass distribution, if known (payloads with parts).
    pub fn mass_distribution(&self) -> Option<&MassDistribution> {
        self.mass.as_ref()
    }

    /// The largest `s` in `[0, 1]` for which a level, non-rotating tray
    /// accelerating at `base + s step` (payload frame, m/s^2) keeps the
    /// object within `bound` (tipping and, when the friction is known,
    /// sliding usage at most `bound`, and `f_z > 0`). The constraints are
    /// linear in the acceleration (the zero-moment point's lines, written
    /// as `n . f_xy g / critical <= bound f_z`) or a cone (friction), so
    /// the answer is closed-form. 0 when `base` itself is outside, or for
    /// a non-finite input. Allocation-free.
    ///
    /// A controller adds a correction to a planned acceleration `base`
    /// with it: at most that fraction of the step keeps the object within
    /// the bound.
    pub fn level_step(&self, base: [f64; 3], step: [f64; 3], bound: f64) -> f64 {
        let g = self.region.gravity;
        let f0 = [base[0], base[1], base[2] + g];
        self.step_of_force(f0, step, [0.0; 2], [0.0; 2], bound)
            .unwrap_or(0.0)
    }

    /// The largest `s` in `[0, 1]` for which the tray moving as `base`
    /// with its acceleration and angular acceleration changed by `s`
    /// times `acceleration` and `angular_acceleration` (payload frame,
    /// m/s^2 and rad/s^2; gravity and angular velocity held) keeps the
    /// object within `bound`, as [`Self::evaluate`] and
    /// [`BalanceState::within`] judge it. For a fixed angular velocity the
    /// contact force and the moment are affine in both accelerations, so
    /// the answer is closed-form as in [`Self::level_step`]. 0 when `base`
    /// itself is outside, for a non-finite input, or for a rotating tray
    /// when the payload has no mass distribution. Allocation-free.
    ///
    /// ```
    /// use waiter_stability::{Payload, TrayMotion};
    /// let json = r#"{"name": "cube", "friction": 0.5,
    ///   "parts": [{"box": {"size": [0.1, 0.1, 0.1]}, "mass": 1.0, "position": [0, 0, 0.05]}]}"#;
    /// let balance = Payload::from_json(json)?.balance(&Default::default())?;
    /// // spinning about the vertical at 2 rad/s, accelerating along x
    /// let base = TrayMotion {
    ///     angular_velocity: [0.0, 0.0, 2.0],
    ///     ..TrayMotion::level([1.0, 0.0, 0.0], 9.81)
    /// };
    /// let s = balance.step(&base, [8.0, 0.0, 0.0], [0.0, 3.0, 0.0], 0.8);
    /// let at = |s: f64| TrayMotion {
    ///     acceleration: [1.0 + 8.0 * s, 0.0, 0.0],
    ///     angular_acceleration: [0.0, 3.0 * s, 0.0],
    ///     ..base
    /// };
    /// // the edge of the admissible set, from either side
    /// assert!(balance.evaluate(&at(s))?.within(0.8).is_ok());
    /// assert!(balance.evaluate(&at(s + 1e-9))?.within(0.8).is_err());
    /// # Ok::<(), waiter_stability::StabilityError>(())
    /// ```
    pub fn step(
        &self,
        base: &TrayMotion,
        acceleration: [f64; 3],
        angular_acceleration: [f64; 3],
        bound: f64,
    ) -> f64 {
        self.step_within(base, acceleration, angular_acceleration, bound)
            .unwrap_or(0.0)
    }

    /// [`Self::step`], `None` when `base` itself is outside the bound (or
    /// cannot be judged): one evaluation tells both whether the base is
    /// admissible and how far the step may go. Allocation-free.
    pub fn step_within(
        &self,
        base: &TrayMotion,
        acceleration: [f64; 3],
        angular_acceleration: [f64; 3],
        bound: f64,
    ) -> Option<f64> {
        let (c, k) = match &self.mass {
            Some(m) => (m.centre_of_mass, m.inertia_per_mass),
            None if base.rotates() || angular_acceleration.iter().any(|&x| x != 0.0) => {
                return None
            }
            None => ([0.0; 3], [[0.0; 3]; 3]),
        };
        let w = base.angular_velocity;
        let al = base.angular_acceleration;
        let centripetal = cross(w, cross(w, c));
        let tangential = cross(al, c);
        let d_tangential = cross(angular_acceleration, c);
        let mut f0 = [0.0; 3];
        let mut df = [0.0; 3];
        for i in 0..3 {
            f0[i] = base.acceleration[i] + tangential[i] + centripetal[i] - base.gravity[i];
            df[i] = acceleration[i] + d_tangential[i];
        }
        let kw = mat_vec(&k, w);
        let k_al = mat_vec(&k, al);
        let gyro = cross(w, kw);
        let tau0 = [k_al[0] + gyro[0], k_al[1] + gyro[1]];
        let dtau = mat_vec(&k, angular_acceleration);
        let h = c[2];
        let (m0, dm) = if h > 0.0 {
            ([tau0[1] / h, -tau0[0] / h], [dtau[1] / h, -dtau[0] / h])
        } else {
            ([0.0; 2], [0.0; 2])
        };
        self.step_of_force(f0, df, m0, dm, bound)
    }

    /// The largest `s` in `[0, 1]` with the contact force `f0 + s df` and
    /// the moment term `m0 + s dm` (the load is `(f_xy + m) / f_z`) within
    /// `bound`.
    fn step_of_force(
        &self,
        f0: [f64; 3],
        df: [f64; 3],
        m0: [f64; 2],
        dm: [f64; 2],
        bound: f64,
    ) -> Option<f64> {
        let g = self.region.gravity;
        if !(f0
            .iter()
            .chain(&df)
            .chain(&m0)
            .chain(&dm)
            .all(|x| x.is_finite())
            && bound > 0.0)
            || f0[2] <= 0.0
        {
            return None;
        }
        let mut s = 1.0f64;
        // keep pressing on the tray
        if df[2] < 0.0 {
            s = s.min(f0[2] / -df[2] * (1.0 - 1e-12));
        }
        for line in &self.region.lines {
            let n = line.normal;
            let k = g / line.critical;
            let c0 = (n[0] * (f0[0] + m0[0]) + n[1] * (f0[1] + m0[1])) * k - bound * f0[2];
            let c1 = (n[0] * (df[0] + dm[0]) + n[1] * (df[1] + dm[1])) * k - bound * df[2];
            if c0 > 0.0 || c0.is_nan() {
                return None;
            }
            if c1 > 0.0 {
                s = s.min(-c0 / c1);
            }
        }
        if let Some(mu) = self.friction {
            // |f0_xy + s df_xy|^2 - (mu bound (f0_z + s df_z))^2 <= 0
            let m = mu * bound;
            let a = df[0] * df[0] + df[1] * df[1] - m * m * df[2] * df[2];
            let b = 2.0 * (f0[0] * df[0] + f0[1] * df[1] - m * m * f0[2] * df[2]);
            let c = f0[0] * f0[0] + f0[1] * f0[1] - m * m * f0[2] * f0[2];
            if c > 0.0 {
                return None;
            }
            // the feasible s form an interval from 0 (a convex cone, f_z > 0):
            // its end is the first root above 0 where q turns positive
            let end = if a.abs() <= 1e-300 {
                if b > 0.0 {
                    -c / b
                } else {
                    f64::INFINITY
                }
            } else {
                let disc = b * b - 4.0 * a * c;
                if disc < 0.0 {
                    f64::INFINITY
                } else {
                    let r = disc.sqrt();
                    // roots without cancellation
                    let qq = -0.5 * (b + b.signum() * r);
                    let (r1, r2) = if qq != 0.0 {
                        (qq / a, c / qq)
                    } else {
                        (0.0, 0.0)
                    };
                    let (lo, hi) = (r1.min(r2), r1.max(r2));
                    if a > 0.0 {
                        hi
                    } else if lo >= 0.0 {
                        lo
                    } else {
                        f64::INFINITY
                    }
                }
            };
            s = s.min(end.max(0.0));
        }
        // a hair inside the edge, so that the state at `s` is within the
        // bound after rounding
        if s < 1.0 {
            s *= 1.0 - LEVEL_STEP_INSET;
        }
        Some(s.clamp(0.0, 1.0))
    }

    /// The balance state under `motion`. Allocation-free.
    ///
    /// # Errors
    /// [`StabilityError::MassUnknown`] for a rotating tray when the payload
    /// has no parts (the rotation terms need the centre of mass and the
    /// inertia).
    pub fn evaluate(&self, motion: &TrayMotion) -> Result<BalanceState> {
        let (c, k) = match &self.mass {
            Some(m) => (m.centre_of_mass, m.inertia_per_mass),
            None if motion.rotates() => {
                return Err(StabilityError::MassUnknown {
                    what: "the balance condition on a rotating tray",
                })
            }
            None => ([0.0; 3], [[0.0; 3]; 3]),
        };
        let w = motion.angular_velocity;
        let al = motion.angular_acceleration;
        let centripetal = cross(w, cross(w, c));
        let tangential = cross(al, c);
        let mut f = [0.0; 3];
        for i in 0..3 {
            f[i] = motion.acceleration[i] + tangential[i] + centripetal[i] - motion.gravity[i];
        }
        let kw = mat_vec(&k, w);
        let k_al = mat_vec(&k, al);
        let gyro = cross(w, kw);
        let tau = [k_al[0] + gyro[0], k_al[1] + gyro[1], k_al[2] + gyro[2]];
        let h = c[2];
        let (mx, my) = if h > 0.0 {
            (tau[1] / h, -tau[0] / h)
        } else {
            (0.0, 0.0)
        };
        let load = [(f[0] + mx) / f[2], (f[1] + my) / f[2]];
        let tipping_usage = if f[2] > 0.0 {
            self.region.gauge(load)
        } else if f[2].is_nan() {
            f64::NAN
        } else {
            f64::INFINITY
        };
        let shear = f[0].hypot(f[1]);
        let sliding_usage = self.friction.map(|mu| {
            if shear == 0.0 && f[2] > 0.0 {
                0.0
            } else if f[2] > 0.0 {
                shear / (mu * f[2])
            } else if f[2].is_nan() || shear.is_nan() {
                f64::NAN
            } else {
                f64::INFINITY
            }
        });
        let zero_moment_point = self
            .mass
            .as_ref()
            .map(|_| [c[0] - h * load[0], c[1] - h * load[1]]);
        Ok(BalanceState {
            contact_force: f,
            load,
            zero_moment_point,
            tipping_usage,
            sliding_usage,
        })
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn mat_vec(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

#[cfg(test)]
#[path = "balance_tests.rs"]
mod tests;
