//! A real waiter's tray (issue 26, first part): several objects, each at
//! its place and heading on the tray, read from a tray file and judged one
//! by one. On a level tray moving without rotation every object feels the
//! same acceleration, so the tray's limit along a direction is the tightest
//! of its objects' own limits (each turned into its own frame), and the
//! object that sets it is the binding one.
//!
//! ```
//! # fn main() -> Result<(), waiter::error::WaiterError> {
//! let tray = waiter::tray::Tray::load(std::path::Path::new(concat!(
//!     env!("CARGO_MANIFEST_DIR"),
//!     "/../../robots/trays/two-glasses-and-block.json"
//! )))?;
//! // along the tray's x the plywood block, 12 mm thin that way, binds
//! let along_x = tray.limits([1.0, 0.0], &Default::default())?;
//! assert_eq!(along_x.binding_speed_up, "block");
//! // across it the flute (b / h = 0.2) does
//! let along_y = tray.limits([0.0, 1.0], &Default::default())?;
//! assert_eq!(along_y.binding_speed_up, "flute");
//! # Ok(()) }
//! ```
//!
//! # Limitations
//! - Judged on a level tray without rotation: the rotation terms, which
//!   differ from object to object, are not in these limits.
//! - Stacks (`on`): an object on another is judged on its own footprint
//!   with the friction between them (its entry's `friction`), and the one
//!   below carries the stack above as one rigid body (its centre of mass
//!   over the lower footprint's edges: the quasi-static load of the objects
//!   above is their weight and inertial force at their centre of mass).
//!   The upper footprint must lie on the lower's top face (the top of its
//!   highest parts). A stack is quasi-static: no rocking of one object on
//!   the other is simulated.
//! - An uncertain object (`uncertainty`) is refused in a stack: the stack
//!   is judged at its objects' nominal centres of mass.
//! - [`crate::plan::PlanRequest::tray`] plans with a tray
//!   ([`crate::carried`] judges every object at its place);
//!   [`crate::robot::Robot::with_mount`] applies its mount.

use std::path::Path;

use serde::Deserialize;
use waiter_stability::{LimitReport, LimitSettings, Payload, Shape, StabilityError, TrayLimits};

use crate::carried::Carried;
use crate::error::{short, Result, WaiterError};

/// The farthest an object may sit from the tray frame's origin (m): 10.
pub const MAX_OBJECT_OFFSET: f64 = 10.0;

/// Footprints may touch, but overlap by no more than this (m): 1e-9.
pub const OVERLAP_TOLERANCE: f64 = 1e-9;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TrayFile {
    #[serde(default)]
    mount: Option<MountFile>,
    objects: Vec<ObjectFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MountFile {
    tip: String,
    #[serde(default)]
    xyz: Option<[f64; 3]>,
    #[serde(default)]
    rpy: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    name: String,
    /// A payload file's path (relative to the tray file), or the payload
    /// itself.
    payload: serde_json::Value,
    position: Vec<f64>,
    #[serde(default)]
    yaw: Option<f64>,
    #[serde(default)]
    on: Option<String>,
    #[serde(default)]
    friction: Option<f64>,
}

/// Where the tray frame sits on the arm: on link `tip`, offset by `xyz`
/// (m) and turned by `rpy` (rad, roll-pitch-yaw).
#[derive(Clone, Debug, PartialEq)]
pub struct Mount {
    /// The link the tray is mounted on.
    pub tip: String,
    /// Offset from the link's frame (m).
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw from the link's frame (rad).
    pub rpy: [f64; 3],
}

/// One object on the tray.
#[derive(Clone, Debug, PartialEq)]
pub struct TrayObject {
    /// Its name (unique on the tray).
    pub name: String,
    /// The object.
    pub payload: Payload,
    /// Its reference point in the tray frame (m); in the frame of the
    /// object below for one `on` another.
    pub position: [f64; 2],
    /// Its heading: its `x` axis from the tray's (rad).
    pub yaw: f64,
    /// The object it stands on, if not the tray.
    pub on: Option<String>,
}

/// The objects on a tray, and its mount.
#[derive(Clone, Debug, PartialEq)]
pub struct Tray {
    /// Where the tray sits on the arm; `None`: the robot's built-in tray
    /// frame.
    pub mount: Option<Mount>,
    /// The objects (at least one).
    pub objects: Vec<TrayObject>,
}

/// One object's limits along a tray direction.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectLimits {
    /// The object.
    pub name: String,
    /// The direction in the object's own frame.
    pub direction: [f64; 2],
    /// Its limits there (the payload's report).
    pub report: LimitReport,
}

/// A tray's limits along a direction: each object's, the tightest, and the
/// objects that set them.
#[derive(Clone, Debug, PartialEq)]
pub struct TrayReport {
    /// Every object's, in the file's order.
    pub objects: Vec<ObjectLimits>,
    /// The tightest speed-up and braking limits over the objects.
    pub limits: TrayLimits,
    /// The object with the tightest speed-up limit.
    pub binding_speed_up: String,
    /// The object with the tightest braking limit.
    pub binding_braking: String,
}

fn invalid(name: &'static str, value: String, reason: String) -> WaiterError {
    WaiterError::InvalidArgument {
        name,
        value,
        reason,
    }
}

impl Tray {
    /// Read a tray file; payload paths are relative to the file's folder.
    ///
    /// # Errors
    /// [`WaiterError::Io`] for a file that cannot be read,
    /// [`WaiterError::InvalidArgument`] naming `tray` and the field, and
    /// every error of [`Tray::validate`].
    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::output::read_text(path)?;
        Self::from_json(&text, path.parent().unwrap_or(Path::new(".")))
    }

    /// Parse a tray file's text, payload paths relative to `folder`.
    ///
    /// # Errors
    /// As [`Tray::load`].
    pub fn from_json(text: &str, folder: &Path) -> Result<Self> {
        let file: TrayFile = serde_json::from_str(text).map_err(|e| {
            invalid(
                "tray",
                "a malformed tray file".into(),
                format!("{e} (fields: mount {{tip, xyz, rpy}}, objects [{{name, payload, position, yaw, on, friction}}])"),
            )
        })?;
        let mount = file.mount.map(|m| Mount {
            tip: m.tip,
            xyz: m.xyz.unwrap_or([0.0; 3]),
            rpy: m.rpy.unwrap_or([0.0; 3]),
        });
        let mut objects = Vec::with_capacity(file.objects.len());
        for (i, o) in file.objects.into_iter().enumerate() {
            let payload = match &o.payload {
                serde_json::Value::String(file) => {
                    let path = folder.join(file);
                    crate::stability::load_payload(Some(&path)).map_err(|e| match e {
                        // a file that cannot be read is I/O (exit 1), with
                        // the path it was looked for at
                        io @ WaiterError::Io { .. } => io,
                        other => invalid(
                            "tray",
                            format!("objects[{i}] `{}`: payload {}", o.name, path.display()),
                            other.to_string(),
                        ),
                    })?
                }
                inline @ serde_json::Value::Object(_) => Payload::from_json(&inline.to_string())
                    .map_err(|e| {
                        invalid(
                            "tray",
                            format!("objects[{i}] `{}`: payload", o.name),
                            e.to_string(),
                        )
                    })?,
                other => {
                    return Err(invalid(
                        "tray",
                        format!("objects[{i}] `{}`: payload {other}", o.name),
                        "must be a payload file's path or a payload object".into(),
                    ))
                }
            };
            let payload = match o.friction {
                Some(mu) => payload.with_friction(mu).map_err(|e| {
                    invalid(
                        "tray",
                        format!("objects[{i}] `{}`: friction", o.name),
                        e.to_string(),
                    )
                })?,
                None => payload,
            };
            let [x, y] = o.position[..] else {
                return Err(invalid(
                    "tray",
                    format!("objects[{i}] `{}`: position", o.name),
                    format!(
                        "needs 2 numbers (x, y in m, tray frame), got {}",
                        o.position.len()
                    ),
                ));
            };
            objects.push(TrayObject {
                name: o.name,
                payload,
                position: [x, y],
                yaw: o.yaw.unwrap_or(0.0),
                on: o.on,
            });
        }
        let tray = Self { mount, objects };
        tray.validate()?;
        Ok(tray)
    }

    /// Check the tray: at least one object, unique names, finite places
    /// within [`MAX_OBJECT_OFFSET`] and headings within `2 pi`, every `on`
    /// naming another object (no cycle), a finite mount, and no two
    /// footprints on the same surface overlapping (each object then needs
    /// its parts: a footprint).
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] naming `tray` and the object.
    pub fn validate(&self) -> Result<()> {
        if self.objects.is_empty() {
            return Err(invalid(
                "tray",
                "no objects".into(),
                "give at least one object".into(),
            ));
        }
        if let Some(m) = &self.mount {
            if m.tip.trim().is_empty() {
                return Err(invalid(
                    "tray",
                    "mount.tip".into(),
                    "must name a link".into(),
                ));
            }
            for (what, v) in m
                .xyz
                .iter()
                .map(|v| ("mount.xyz", *v))
                .chain(m.rpy.iter().map(|v| ("mount.rpy", *v)))
            {
                if !(v.is_finite() && v.abs() <= MAX_OBJECT_OFFSET) {
                    return Err(invalid(
                        "tray",
                        format!("{what} has {}", short(v)),
                        "must be finite, within 10 (m or rad)".into(),
                    ));
                }
            }
        }
        for (i, o) in self.objects.iter().enumerate() {
            let at = |what: &str| format!("objects[{i}] `{}`: {what}", o.name);
            if o.name.trim().is_empty() {
                return Err(invalid(
                    "tray",
                    format!("objects[{i}]"),
                    "needs a name".into(),
                ));
            }
            if self.objects[..i].iter().any(|p| p.name == o.name) {
                return Err(invalid("tray", at("name"), "names must be unique".into()));
            }
            let reach = o.position[0].hypot(o.position[1]);
            if !(reach.is_finite() && reach <= MAX_OBJECT_OFFSET) {
                return Err(invalid(
                    "tray",
                    at(&format!(
                        "position [{}, {}]",
                        short(o.position[0]),
                        short(o.position[1])
                    )),
                    "must be finite, within 10 m of the tray frame's origin".into(),
                ));
            }
            if !(o.yaw.is_finite() && o.yaw.abs() <= std::f64::consts::TAU) {
                return Err(invalid(
                    "tray",
                    at(&format!("yaw {}", short(o.yaw))),
                    "must be finite, |yaw| <= 2 pi".into(),
                ));
            }
            if let Some(below) = &o.on {
                if below == &o.name || !self.objects.iter().any(|p| &p.name == below) {
                    return Err(invalid(
                        "tray",
                        at(&format!("on `{below}`")),
                        "must name another object on the tray".into(),
                    ));
                }
            }
        }
        // no cycle of `on`
        for o in &self.objects {
            let mut seen = vec![o.name.as_str()];
            let mut here = o;
            while let Some(below) = &here.on {
                if seen.contains(&below.as_str()) {
                    return Err(invalid(
                        "tray",
                        format!("`{}` on `{below}`", here.name),
                        "objects stand on each other in a circle".into(),
                    ));
                }
                seen.push(below);
                here = self
                    .objects
                    .iter()
                    .find(|p| &p.name == below)
                    .expect("checked above");
            }
        }
        // an object stands on the top face of the one below
        for o in &self.objects {
            let Some(below) = &o.on else { continue };
            let lower = self.object(below);
            let (Some(upper_geometry), Some(lower_geometry)) =
                (o.payload.geometry(), lower.payload.geometry())
            else {
                return Err(invalid(
                    "tray",
                    format!("`{}` on `{below}`", o.name),
                    "a stack needs both objects' parts (the footprint above, the top face below)"
                        .into(),
                ));
            };
            // the stack is judged as one body at the nominal centres of
            // mass: an uncertain one would not be covered
            for part in [o, lower] {
                if part.payload.uncertainty().is_some() {
                    return Err(invalid(
                        "tray",
                        format!("`{}` on `{below}`", o.name),
                        format!(
                            "`{}` is uncertain (`uncertainty`), and a stack is judged at its \
                             objects' nominal centres of mass: stack known objects only",
                            part.name
                        ),
                    ));
                }
            }
            let footprint = placed(upper_geometry.footprint().vertices(), o.position, o.yaw);
            if !footprint.iter().all(|v| on_top(lower_geometry, *v)) {
                return Err(invalid(
                    "tray",
                    format!("`{}` on `{below}`", o.name),
                    format!("its footprint leaves `{below}`'s top face"),
                ));
            }
        }
        // footprints on the same surface do not overlap
        if self.objects.len() > 1 {
            let mut shapes = Vec::with_capacity(self.objects.len());
            for (i, o) in self.objects.iter().enumerate() {
                let Some(geometry) = o.payload.geometry() else {
                    return Err(invalid(
                        "tray",
                        format!("objects[{i}] `{}`", o.name),
                        "a tray of several objects needs each object's parts (its footprint, to check that none overlap)".into(),
                    ));
                };
                shapes.push(placed(geometry.footprint().vertices(), o.position, o.yaw));
            }
            for i in 0..shapes.len() {
                for j in 0..i {
                    let (a, b) = (&self.objects[i], &self.objects[j]);
                    if a.on == b.on && overlap(&shapes[i], &shapes[j]) {
                        return Err(invalid(
                            "tray",
                            format!("`{}` and `{}`", a.name, b.name),
                            "their footprints overlap: move them apart".into(),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// Every object, placed on the tray and judged as a plan judges it
    /// ([`Carried`]), in the file's order.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] naming the tray and the object.
    pub fn carried(&self, settings: &LimitSettings) -> Result<Vec<Carried>> {
        let tray = self;
        // a bad setting is the setting's error, not an object's
        settings.validate()?;
        tray.validate()?;
        let named = |name: &str, e: StabilityError| WaiterError::InvalidArgument {
            name: "tray",
            value: format!("`{name}`"),
            reason: e.to_string(),
        };
        tray.objects
            .iter()
            .map(|o| {
                let (offset, heading) = tray.placement(o);
                let stack = if tray.carries_others(o) {
                    Some(tray.stack(o).map_err(|e| named(&o.name, e))?)
                } else {
                    None
                };
                let balance = match &stack {
                    None => o.payload.balance(settings),
                    Some(s) => crate::carried::stack_balance(&o.payload, s, settings),
                }
                .map_err(|e| named(&o.name, e))?;
                Ok(Carried {
                    name: o.name.clone(),
                    payload: o.payload.clone(),
                    balance,
                    offset,
                    in_tray: crate::carried::heading_matrix(heading),
                    heading,
                    stack,
                    settings: *settings,
                    on_tray: true,
                })
            })
            .collect()
    }

    /// The tray's limits along `direction` (tray frame) on a level tray
    /// without rotation: each object's own limits along the direction
    /// turned into its frame, the tightest over them, and the objects that
    /// set them. An object carrying others is judged with the stack above
    /// it as one body over its own footprint (see the module's
    /// limitations).
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] naming the object for every error of
    /// its limits.
    pub fn limits(&self, direction: [f64; 2], settings: &LimitSettings) -> Result<TrayReport> {
        let length = direction[0].hypot(direction[1]);
        if !(length.is_finite() && length > 0.0) {
            return Err(invalid(
                "direction",
                format!("{}, {}", short(direction[0]), short(direction[1])),
                "must be a finite, nonzero horizontal direction".into(),
            ));
        }
        // (the fields are public: a tray built by hand is checked here too)
        let carried = self.carried(settings)?;
        let mut objects = Vec::with_capacity(carried.len());
        for c in &carried {
            // the tray direction in the object's frame
            let r = c.in_tray;
            let d = [
                r[(0, 0)] * direction[0] + r[(1, 0)] * direction[1],
                r[(0, 1)] * direction[0] + r[(1, 1)] * direction[1],
            ];
            let report = c.limits(d, settings).map_err(|e| {
                invalid(
                    "tray",
                    format!(
                        "`{}` along {}, {} of its frame",
                        c.name,
                        short(d[0]),
                        short(d[1])
                    ),
                    e.to_string(),
                )
            })?;
            objects.push(ObjectLimits {
                name: c.name.clone(),
                direction: d,
                report,
            });
        }
        let tightest = |pick: fn(&TrayLimits) -> f64| {
            objects
                .iter()
                .min_by(|a, b| pick(&a.report.limits).total_cmp(&pick(&b.report.limits)))
                .expect("at least one object")
        };
        let up = tightest(|l| l.speed_up);
        let down = tightest(|l| l.braking);
        Ok(TrayReport {
            limits: TrayLimits {
                speed_up: up.report.limits.speed_up,
                braking: down.report.limits.braking,
            },
            binding_speed_up: up.name.clone(),
            binding_braking: down.name.clone(),
            objects,
        })
    }
}

impl Tray {
    /// The object `name`.
    fn object(&self, name: &str) -> &TrayObject {
        self.objects
            .iter()
            .find(|o| o.name == name)
            .expect("validated")
    }

    /// Does any object stand on `o`?
    pub(crate) fn carries_others(&self, o: &TrayObject) -> bool {
        self.objects
            .iter()
            .any(|u| u.on.as_deref() == Some(&o.name))
    }

    /// Where `o`'s frame is in the tray frame: its origin (m) and heading
    /// (rad), through the objects it stands on (each on the top face of the
    /// one below).
    pub(crate) fn placement(&self, o: &TrayObject) -> (nalgebra::Vector3<f64>, f64) {
        match &o.on {
            None => (
                nalgebra::Vector3::new(o.position[0], o.position[1], 0.0),
                o.yaw,
            ),
            Some(below) => {
                let lower = self.object(below);
                let (origin, heading) = self.placement(lower);
                let top = lower.payload.geometry().map_or(0.0, top_of);
                let (sin, cos) = heading.sin_cos();
                let (x, y) = (o.position[0], o.position[1]);
                (
                    origin + nalgebra::Vector3::new(cos * x - sin * y, sin * x + cos * y, top),
                    heading + o.yaw,
                )
            }
        }
    }

    /// `o` and everything standing on it as one rigid body, in `o`'s
    /// frame.
    ///
    /// # Errors
    /// [`StabilityError::MassUnknown`] for an object without parts.
    pub(crate) fn stack(
        &self,
        o: &TrayObject,
    ) -> std::result::Result<crate::carried::Stack, StabilityError> {
        // each body's mass, centre of mass and central inertia (kg m^2)
        let mut bodies = Vec::new();
        self.bodies(o, &nalgebra::Isometry3::identity(), &mut bodies)?;
        let mass: f64 = bodies.iter().map(|b| b.0).sum();
        let mut c = nalgebra::Vector3::zeros();
        for (m, at, _) in &bodies {
            c += *m * at;
        }
        c /= mass;
        let mut inertia = nalgebra::Matrix3::zeros();
        for (m, at, own) in &bodies {
            let d = at - c;
            inertia +=
                own + *m * (nalgebra::Matrix3::identity() * d.norm_squared() - d * d.transpose());
        }
        inertia /= mass;
        Ok(crate::carried::Stack {
            mass,
            centre_of_mass: c.into(),
            inertia_per_mass: std::array::from_fn(|i| std::array::from_fn(|j| inertia[(i, j)])),
        })
    }

    /// Push `o`'s body and those of the objects on it, placed by `pose`
    /// (`o`'s frame in the frame they are gathered in): mass, centre of
    /// mass, central inertia.
    #[allow(clippy::type_complexity)]
    fn bodies(
        &self,
        o: &TrayObject,
        pose: &nalgebra::Isometry3<f64>,
        into: &mut Vec<(f64, nalgebra::Vector3<f64>, nalgebra::Matrix3<f64>)>,
    ) -> std::result::Result<(), StabilityError> {
        let geometry = o.payload.geometry().ok_or(StabilityError::MassUnknown {
            what: "an object in a stack (its parts give its mass and centre of mass)",
        })?;
        let m = geometry.mass();
        let k = nalgebra::Matrix3::from_fn(|i, j| geometry.inertia_per_mass()[i][j]);
        let r = pose.rotation.to_rotation_matrix();
        into.push((
            m,
            (pose * nalgebra::Point3::from(geometry.centre_of_mass())).coords,
            r.matrix() * (m * k) * r.matrix().transpose(),
        ));
        let top = top_of(geometry);
        for u in self
            .objects
            .iter()
            .filter(|u| u.on.as_deref() == Some(&o.name))
        {
            let here = nalgebra::Isometry3::new(
                nalgebra::Vector3::new(u.position[0], u.position[1], top),
                nalgebra::Vector3::z() * u.yaw,
            );
            self.bodies(u, &(pose * here), into)?;
        }
        Ok(())
    }
}

/// `point` (payload frame, m) lies on the payload's top face: within a
/// part whose top is the payload's top (to [`OVERLAP_TOLERANCE`]).
fn on_top(geometry: &waiter_stability::Geometry, point: [f64; 2]) -> bool {
    let top = top_of(geometry);
    geometry.parts().iter().any(|p| {
        let (dx, dy) = (point[0] - p.position[0], point[1] - p.position[1]);
        match p.shape {
            Shape::Box { size } => {
                p.position[2] + 0.5 * size[2] >= top - OVERLAP_TOLERANCE
                    && dx.abs() <= 0.5 * size[0] + OVERLAP_TOLERANCE
                    && dy.abs() <= 0.5 * size[1] + OVERLAP_TOLERANCE
            }
            Shape::Cylinder { radius, height } => {
                p.position[2] + 0.5 * height >= top - OVERLAP_TOLERANCE
                    && dx.hypot(dy) <= radius + OVERLAP_TOLERANCE
            }
        }
    })
}

/// The height of a payload's top (m): the highest part's top face.
fn top_of(geometry: &waiter_stability::Geometry) -> f64 {
    geometry
        .parts()
        .iter()
        .map(|p| {
            p.position[2]
                + match p.shape {
                    Shape::Box { size } => 0.5 * size[2],
                    Shape::Cylinder { height, .. } => 0.5 * height,
                }
        })
        .fold(0.0, f64::max)
}

/// A footprint's vertices turned by `yaw` and moved to `position`.
fn placed(vertices: &[[f64; 2]], position: [f64; 2], yaw: f64) -> Vec<[f64; 2]> {
    let (sin, cos) = yaw.sin_cos();
    vertices
        .iter()
        .map(|v| {
            [
                position[0] + cos * v[0] - sin * v[1],
                position[1] + sin * v[0] + cos * v[1],
            ]
        })
        .collect()
}

/// Two convex polygons overlap by more than [`OVERLAP_TOLERANCE`]: no edge
/// normal of either separates them (the separating axis theorem).
fn overlap(a: &[[f64; 2]], b: &[[f64; 2]]) -> bool {
    // apart along x or y: no overlap (the axes' test, O(n), before the
    // O(n m) one; a cylinder's footprint has 4,096 vertices)
    let bounds = |s: &[[f64; 2]], i: usize| {
        s.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v[i]), hi.max(v[i]))
            })
    };
    for i in 0..2 {
        let ((a_lo, a_hi), (b_lo, b_hi)) = (bounds(a, i), bounds(b, i));
        if a_hi <= b_lo + OVERLAP_TOLERANCE || b_hi <= a_lo + OVERLAP_TOLERANCE {
            return false;
        }
    }
    for poly in [a, b] {
        let n = poly.len();
        for i in 0..n {
            let (p, q) = (poly[i], poly[(i + 1) % n]);
            let axis = [q[1] - p[1], p[0] - q[0]];
            let length = axis[0].hypot(axis[1]);
            if length == 0.0 {
                continue;
            }
            let project = |s: &[[f64; 2]]| {
                s.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                        let x = (axis[0] * v[0] + axis[1] * v[1]) / length;
                        (lo.min(x), hi.max(x))
                    })
            };
            let (a_lo, a_hi) = project(a);
            let (b_lo, b_hi) = project(b);
            if a_hi <= b_lo + OVERLAP_TOLERANCE || b_hi <= a_lo + OVERLAP_TOLERANCE {
                return false;
            }
        }
    }
    true
}

/// The `waiter stability --tray --json` object: every object's limits,
/// the tightest and the binding objects.
pub fn tray_json(report: &TrayReport) -> serde_json::Value {
    serde_json::json!({
        "objects": report.objects.iter().map(|o| serde_json::json!({
            "name": o.name,
            "direction": o.direction,
            "limits": {"speed_up": o.report.limits.speed_up, "braking": o.report.limits.braking},
            "stability": crate::stability::stability_json(&o.report),
        })).collect::<Vec<_>>(),
        "limits": {"speed_up": report.limits.speed_up, "braking": report.limits.braking},
        "binding": {"speed_up": report.binding_speed_up, "braking": report.binding_braking},
    })
}
