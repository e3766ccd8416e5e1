//! Rigid payloads made of boxes and vertical cylinders (issue 4, item 4).

use crate::error::{check, finite, positive, Result, StabilityError};
use crate::polygon::{ConvexPolygon, BOUNDARY_TOLERANCE};

/// A part whose bottom face is within this distance of `z = 0` touches the
/// tray (m).
pub const CONTACT_TOLERANCE: f64 = 1e-9;

/// Two parts overlap when they interpenetrate by more than this (m);
/// touching parts are allowed.
pub const OVERLAP_TOLERANCE: f64 = 1e-9;

/// Vertices of the polygon inscribed in a cylinder's circular contact face.
/// Inscribing is conservative: support distances shrink by at most
/// `1 - cos(pi / 4096)` = 2.9e-7 of the radius.
pub const CIRCLE_VERTICES: usize = 4096;

/// The smallest length of a part (box edge, radius, height) accepted (m):
/// a micrometre. Below it the support geometry is rounding.
pub const MIN_LENGTH: f64 = 1e-6;

/// The largest length of a part, and the largest distance of a part's
/// centre from the payload origin, accepted (m): 100 m is far beyond any
/// tray, and bounds every computation (an area of `1e200 x 1e200` would
/// overflow).
pub const MAX_LENGTH: f64 = 100.0;

/// The lightest part accepted (kg): a microgram.
pub const MIN_MASS: f64 = 1e-9;

/// The heaviest part accepted (kg): ten tonnes, far beyond any arm.
pub const MAX_MASS: f64 = 1e4;

/// The shape of a part, axis-aligned in the payload frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A box with edge lengths `[lx, ly, lz]` (m).
    Box {
        /// Edge lengths along x, y, z (m).
        size: [f64; 3],
    },
    /// A cylinder with a vertical axis.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Height (m).
        height: f64,
    },
}

/// One rigid part: a shape, its mass and the position of its centre in the
/// payload frame (origin on the tray surface, z up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Part {
    /// The shape.
    pub shape: Shape,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of the part (m).
    pub position: [f64; 3],
}

impl Part {
    /// A box with edge lengths `size` (m) of `mass` (kg) centred at
    /// `position` (m, payload frame). Validated by [`Geometry::new`].
    pub fn cuboid(size: [f64; 3], mass: f64, position: [f64; 3]) -> Self {
        Self {
            shape: Shape::Box { size },
            mass,
            position,
        }
    }

    /// A vertical cylinder of `radius` and `height` (m) and `mass` (kg)
    /// centred at `position` (m, payload frame).
    pub fn cylinder(radius: f64, height: f64, mass: f64, position: [f64; 3]) -> Self {
        Self {
            shape: Shape::Cylinder { radius, height },
            mass,
            position,
        }
    }

    fn half_height(&self) -> f64 {
        match self.shape {
            Shape::Box { size } => 0.5 * size[2],
            Shape::Cylinder { height, .. } => 0.5 * height,
        }
    }

    fn z_range(&self) -> (f64, f64) {
        let h = self.half_height();
        (self.position[2] - h, self.position[2] + h)
    }

    fn validate(&self, index: usize) -> Result<()> {
        let field = |name: &str| format!("parts[{index}].{name}");
        let length = |name: String, value: f64| {
            check(
                &name,
                value,
                (MIN_LENGTH..=MAX_LENGTH).contains(&value),
                "in [1e-6, 100] m",
            )
        };
        match self.shape {
            Shape::Box { size } => {
                for (axis, &s) in size.iter().enumerate() {
                    length(format!("parts[{index}].box.size[{axis}]"), s)?;
                }
            }
            Shape::Cylinder { radius, height } => {
                length(format!("parts[{index}].cylinder.radius"), radius)?;
                length(format!("parts[{index}].cylinder.height"), height)?;
            }
        }
        check(
            &field("mass"),
            self.mass,
            (MIN_MASS..=MAX_MASS).contains(&self.mass),
            "in [1e-9, 1e4] kg",
        )?;
        for (axis, &p) in self.position.iter().enumerate() {
            check(
                &format!("parts[{index}].position[{axis}]"),
                p,
                p.abs() <= MAX_LENGTH,
                "within 100 m of the payload origin",
            )?;
        }
        let (bottom, _) = self.z_range();
        if bottom < -CONTACT_TOLERANCE {
            return Err(StabilityError::BelowTray {
                field: format!("parts[{index}]"),
                bottom,
            });
        }
        Ok(())
    }

    fn touches_tray(&self) -> bool {
        self.z_range().0.abs() <= CONTACT_TOLERANCE
    }

    /// The x-interval of the top-down projection and the y-interval at `x`.
    fn x_range(&self) -> (f64, f64) {
        let half = match self.shape {
            Shape::Box { size } => 0.5 * size[0],
            Shape::Cylinder { radius, .. } => radius,
        };
        (self.position[0] - half, self.position[0] + half)
    }

    fn y_interval(&self, x: f64) -> Option<(f64, f64)> {
        let (lo, hi) = self.x_range();
        if x < lo || x > hi {
            return None;
        }
        let half = match self.shape {
            Shape::Box { size } => 0.5 * size[1],
            Shape::Cylinder { radius, .. } => {
                let dx = x - self.position[0];
                (radius * radius - dx * dx).max(0.0).sqrt()
            }
        };
        Some((self.position[1] - half, self.position[1] + half))
    }

    fn bottom_area(&self) -> f64 {
        match self.shape {
            Shape::Box { size } => size[0] * size[1],
            Shape::Cylinder { radius, .. } => std::f64::consts::PI * radius * radius,
        }
    }

    fn contact_points(&self, out: &mut Vec<[f64; 2]>) {
        let [x, y, _] = self.position;
        match self.shape {
            Shape::Box { size } => {
                let (hx, hy) = (0.5 * size[0], 0.5 * size[1]);
                out.extend([
                    [x - hx, y - hy],
                    [x + hx, y - hy],
                    [x + hx, y + hy],
                    [x - hx, y + hy],
                ]);
            }
            Shape::Cylinder { radius, .. } => {
                out.extend((0..CIRCLE_VERTICES).map(|i| {
                    let phi = std::f64::consts::TAU * i as f64 / CIRCLE_VERTICES as f64;
                    [x + radius * phi.cos(), y + radius * phi.sin()]
                }));
            }
        }
    }

    /// Inertia tensor about the part's centre (kg m^2), diagonal.
    fn central_inertia(&self) -> [f64; 3] {
        let m = self.mass;
        match self.shape {
            Shape::Box { size: [a, b, c] } => [
                m * (b * b + c * c) / 12.0,
                m * (a * a + c * c) / 12.0,
                m * (a * a + b * b) / 12.0,
            ],
            Shape::Cylinder {
                radius: r,
                height: h,
            } => {
                let side = m * (3.0 * r * r + h * h) / 12.0;
                [side, side, 0.5 * m * r * r]
            }
        }
    }
}

fn overlaps(a: &Part, b: &Part) -> bool {
    let (a0, a1) = a.z_range();
    let (b0, b1) = b.z_range();
    if a1.min(b1) - a0.max(b0) <= OVERLAP_TOLERANCE {
        return false;
    }
    let (pa, pb) = (a.position, b.position);
    match (a.shape, b.shape) {
        (Shape::Box { size: sa }, Shape::Box { size: sb }) => (0..2).all(|k| {
            let lo = (pa[k] - 0.5 * sa[k]).max(pb[k] - 0.5 * sb[k]);
            let hi = (pa[k] + 0.5 * sa[k]).min(pb[k] + 0.5 * sb[k]);
            hi - lo > OVERLAP_TOLERANCE
        }),
        (Shape::Cylinder { radius: ra, .. }, Shape::Cylinder { radius: rb, .. }) => {
            let d = ((pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2)).sqrt();
            d < ra + rb - OVERLAP_TOLERANCE
        }
        (Shape::Box { size }, Shape::Cylinder { radius, .. }) => box_circle(pa, size, pb, radius),
        (Shape::Cylinder { radius, .. }, Shape::Box { size }) => box_circle(pb, size, pa, radius),
    }
}

fn box_circle(centre: [f64; 3], size: [f64; 3], circle: [f64; 3], radius: f64) -> bool {
    let dx = ((circle[0] - centre[0]).abs() - 0.5 * size[0]).max(0.0);
    let dy = ((circle[1] - centre[1]).abs() - 0.5 * size[1]).max(0.0);
    (dx * dx + dy * dy).sqrt() < radius - OVERLAP_TOLERANCE
}

/// Distances that decide tipping along one horizontal direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Support {
    /// Height of the centre of mass above the tray, `h` (m).
    pub height: f64,
    /// From the centre of mass's ground point, backwards (along `-u`) to the
    /// footprint's edge: the lever `b` for tipping while speeding up (m).
    pub rear: f64,
    /// Forwards (along `+u`) to the footprint's edge: the lever `b` for
    /// tipping while braking (m).
    pub front: f64,
}

/// A validated rigid payload: mass, centre of mass, support footprint.
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    parts: Vec<Part>,
    mass: f64,
    centre_of_mass: [f64; 3],
    footprint: ConvexPolygon,
    contact_area: f64,
    projected_area: f64,
}

impl Geometry {
    /// Validate `parts` and compute the payload's mass properties.
    ///
    /// # Errors
    /// [`StabilityError::InvalidValue`] naming `parts[i]....` for a bad
    /// number, [`StabilityError::BelowTray`], [`StabilityError::PartsOverlap`],
    /// [`StabilityError::NoSupport`] (no part at `z = 0`; `name` is used in the
    /// message) and [`StabilityError::CentreOfMassOutsideSupport`].
    pub fn new(name: &str, parts: Vec<Part>) -> Result<Self> {
        for (i, part) in parts.iter().enumerate() {
            part.validate(i)?;
        }
        for i in 0..parts.len() {
            for j in i + 1..parts.len() {
                if overlaps(&parts[i], &parts[j]) {
                    return Err(StabilityError::PartsOverlap {
                        first: i,
                        second: j,
                    });
                }
            }
        }
        let mut points = Vec::new();
        let mut contact_area = 0.0;
        for part in parts.iter().filter(|p| p.touches_tray()) {
            part.contact_points(&mut points);
            contact_area += part.bottom_area();
        }
        if points.is_empty() {
            return Err(StabilityError::NoSupport {
                name: name.to_string(),
            });
        }
        let footprint = ConvexPolygon::hull(&points);
        let mass: f64 = parts.iter().map(|p| p.mass).sum();
        let mut centre_of_mass = [0.0; 3];
        for part in &parts {
            for (c, p) in centre_of_mass.iter_mut().zip(part.position) {
                *c += part.mass * p / mass;
            }
        }
        if footprint.inset([centre_of_mass[0], centre_of_mass[1]]) < -BOUNDARY_TOLERANCE {
            return Err(StabilityError::CentreOfMassOutsideSupport {
                x: centre_of_mass[0],
                y: centre_of_mass[1],
            });
        }
        let projected_area = projected_area(&parts);
        Ok(Self {
            parts,
            mass,
            centre_of_mass,
            footprint,
            contact_area,
            projected_area,
        })
    }

    /// The parts.
    pub fn parts(&self) -> &[Part] {
        &self.parts
    }

    /// Total mass (kg).
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Centre of mass in the payload frame (m).
    pub fn centre_of_mass(&self) -> [f64; 3] {
        self.centre_of_mass
    }

    /// The footprint's edges (counter-clockwise): each one's outward unit
    /// normal and the distance to it, along that normal, from the ground
    /// point of `c` (a centre of mass, payload frame). Degenerate edges
    /// are skipped.
    pub fn edge_levers(&self, c: [f64; 3]) -> Vec<([f64; 2], f64)> {
        let vertices = self.footprint().vertices();
        let n = vertices.len();
        (0..n)
            .filter_map(|i| {
                let (a, b) = (vertices[i], vertices[(i + 1) % n]);
                let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                let length = ex.hypot(ey);
                (length > 0.0).then(|| {
                    let outward = [ey / length, -ex / length];
                    (
                        outward,
                        outward[0] * (a[0] - c[0]) + outward[1] * (a[1] - c[1]),
                    )
                })
            })
            .collect()
    }

    /// The support footprint: the convex hull of the bottom faces at `z = 0`.
    pub fn footprint(&self) -> &ConvexPolygon {
        &self.footprint
    }

    /// The contact area `A_b` of eq. 1 (m^2): the bottom faces at `z = 0`.
    pub fn contact_area(&self) -> f64 {
        self.contact_area
    }

    /// The projected area `A_p` of eq. 1 (m^2): the union of the parts'
    /// top-down projections.
    pub fn projected_area(&self) -> f64 {
        self.projected_area
    }

    /// The stability index `tanh(A_b / A_p)` of eq. 1.
    pub fn stability_index(&self) -> f64 {
        (self.contact_area / self.projected_area).min(1.0).tanh()
    }

    /// Support distances for a move along the horizontal unit vector
    /// `direction` (normalised here).
    ///
    /// The object tips when the resultant of gravity and the inertial force
    /// meets the tray outside the footprint (eqs. 3-5): at acceleration `a`
    /// along `u` that point sits `a h / g` behind the centre of mass's ground
    /// point, so the lever `b` is how far that point can travel, along `-u`
    /// (speeding up) or `+u` (braking), before leaving the footprint. For
    /// `u` normal to a footprint edge this is the distance to that edge.
    ///
    /// # Errors
    /// [`StabilityError::InvalidValue`] for a zero or non-finite direction.
    pub fn support(&self, direction: [f64; 2]) -> Result<Support> {
        let u = unit(direction)?;
        let c = [self.centre_of_mass[0], self.centre_of_mass[1]];
        Ok(Support {
            height: self.centre_of_mass[2],
            rear: self.footprint.exit_distance(c, [-u[0], -u[1]]),
            front: self.footprint.exit_distance(c, u),
        })
    }

    /// The inertia tensor about the centre of mass divided by the mass
    /// (m^2), payload frame: each part's central inertia plus the parallel
    /// axis term `m (|d|^2 E - d d^T)`.
    pub fn inertia_per_mass(&self) -> [[f64; 3]; 3] {
        let mut k = [[0.0; 3]; 3];
        for p in &self.parts {
            let own = p.central_inertia();
            let d: [f64; 3] = std::array::from_fn(|i| p.position[i] - self.centre_of_mass[i]);
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            for i in 0..3 {
                for j in 0..3 {
                    let diagonal = if i == j { own[i] + p.mass * d2 } else { 0.0 };
                    k[i][j] += (diagonal - p.mass * d[i] * d[j]) / self.mass;
                }
            }
        }
        k
    }

    /// Moment of inertia about the horizontal axis through the centre of
    /// mass perpendicular to `direction`, i.e. for rocking in the vertical
    /// plane that contains the move (kg m^2).
    ///
    /// # Errors
    /// [`StabilityError::InvalidValue`] for a zero or non-finite direction.
    pub fn rocking_inertia(&self, direction: [f64; 2]) -> Result<f64> {
        let u = unit(direction)?;
        let axis = [-u[1], u[0], 0.0];
        Ok(self
            .parts
            .iter()
            .map(|p| {
                let i = p.central_inertia();
                let own = axis[0] * axis[0] * i[0] + axis[1] * axis[1] * i[1];
                let d: Vec<f64> = (0..3)
                    .map(|k| p.position[k] - self.centre_of_mass[k])
                    .collect();
                let along = d[0] * axis[0] + d[1] * axis[1];
                own + p.mass * (d.iter().map(|x| x * x).sum::<f64>() - along * along)
            })
            .sum())
    }
}

/// Normalise a horizontal direction.
pub(crate) fn unit(direction: [f64; 2]) -> Result<[f64; 2]> {
    finite("direction[0]", direction[0])?;
    finite("direction[1]", direction[1])?;
    let norm = direction[0].hypot(direction[1]);
    positive("direction length", norm)?;
    Ok([direction[0] / norm, direction[1] / norm])
}

/// Area of the union of the parts' top-down projections, by adaptive
/// Simpson integration over x of the union length of the y-intervals,
/// split at every part's x-extent.
fn projected_area(parts: &[Part]) -> f64 {
    let union_length = |x: f64| -> f64 {
        let mut intervals: Vec<(f64, f64)> = parts.iter().filter_map(|p| p.y_interval(x)).collect();
        intervals.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut total = 0.0;
        let mut current: Option<(f64, f64)> = None;
        for (lo, hi) in intervals {
            match current {
                Some((clo, chi)) if lo <= chi => current = Some((clo, chi.max(hi))),
                Some((clo, chi)) => {
                    total += chi - clo;
                    current = Some((lo, hi));
                }
                None => current = Some((lo, hi)),
            }
        }
        if let Some((lo, hi)) = current {
            total += hi - lo;
        }
        total
    };
    let mut breaks: Vec<f64> = parts
        .iter()
        .flat_map(|p| {
            let (lo, hi) = p.x_range();
            [lo, hi]
        })
        .collect();
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let scale = breaks.last().copied().unwrap_or(0.0) - breaks.first().copied().unwrap_or(0.0);
    let tolerance = 1e-14 * scale * scale.max(1e-3);
    breaks
        .windows(2)
        .map(|w| adaptive_simpson(&union_length, w[0], w[1], tolerance, 48))
        .sum()
}

fn adaptive_simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tolerance: f64, depth: u32) -> f64 {
    #[allow(clippy::too_many_arguments)]
    fn recurse(
        f: &dyn Fn(f64) -> f64,
        a: f64,
        b: f64,
        fa: f64,
        fm: f64,
        fb: f64,
        whole: f64,
        tolerance: f64,
        depth: u32,
    ) -> f64 {
        let m = 0.5 * (a + b);
        let (lm, rm) = (0.5 * (a + m), 0.5 * (m + b));
        let (flm, frm) = (f(lm), f(rm));
        let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
        let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
        let delta = left + right - whole;
        // (a non-finite estimate cannot improve by halving: stop)
        if depth == 0 || delta.abs() <= 15.0 * tolerance || !delta.is_finite() {
            left + right + delta / 15.0
        } else {
            recurse(f, a, m, fa, flm, fm, left, 0.5 * tolerance, depth - 1)
                + recurse(f, m, b, fm, frm, fb, right, 0.5 * tolerance, depth - 1)
        }
    }
    let (fa, fm, fb) = (f(a), f(0.5 * (a + b)), f(b));
    let whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    recurse(f, a, b, fa, fm, fb, whole, tolerance, depth)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cuboid(size: [f64; 3], mass: f64, position: [f64; 3]) -> Part {
        Part::cuboid(size, mass, position)
    }

    #[test]
    fn projected_area_of_a_disc_and_overlapping_boxes() {
        let disc = Part::cylinder(0.03, 0.1, 0.1, [0.0, 0.0, 0.05]);
        let area = projected_area(&[disc]);
        let exact = std::f64::consts::PI * 0.03 * 0.03;
        assert!((area - exact).abs() < 1e-9 * exact, "{area} vs {exact}");
        // A 2x2 base with a 1x1 box stacked on a corner half outside.
        let base = cuboid([0.2, 0.2, 0.1], 1.0, [0.0, 0.0, 0.05]);
        let top = cuboid([0.1, 0.1, 0.1], 0.1, [0.1, 0.1, 0.15]);
        let area = projected_area(&[base, top]);
        let exact = 0.04 + 0.01 - 0.0025;
        assert!((area - exact).abs() < 1e-12, "{area} vs {exact}");
    }

    #[test]
    fn overlap_rules() {
        let a = cuboid([0.1, 0.1, 0.1], 1.0, [0.0, 0.0, 0.05]);
        let touching = cuboid([0.1, 0.1, 0.1], 1.0, [0.1, 0.0, 0.05]);
        let stacked = cuboid([0.1, 0.1, 0.1], 1.0, [0.0, 0.0, 0.15]);
        let inside = cuboid([0.1, 0.1, 0.1], 1.0, [0.05, 0.05, 0.05]);
        assert!(!overlaps(&a, &touching));
        assert!(!overlaps(&a, &stacked));
        assert!(overlaps(&a, &inside));
        let can = Part::cylinder(0.05, 0.1, 1.0, [0.09, 0.0, 0.05]);
        assert!(overlaps(&a, &can));
        assert!(overlaps(&can, &a));
        let far_can = Part {
            position: [0.2, 0.0, 0.05],
            ..can
        };
        assert!(!overlaps(&a, &far_can));
    }
}
