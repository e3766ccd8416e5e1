//! What a plan carries: one payload at the tray's origin, or every object
//! of a [`Tray`](crate::tray::Tray), each at its place and heading and judged on its own
//! (issue 26). A plan's limits along a segment are the tightest over the
//! objects ([`Carried::limits`]); its verification replays each object's
//! own motion, the tray's at the object's place (`a + al x r + w x (w x
//! r)`), through that object's balance condition and rocking blocks.
//!
//! An object carrying others is judged with the stack above it as one rigid
//! body over its own footprint: the composite mass, centre of mass and
//! inertia ([`Stack`]); the objects above are judged on their own
//! footprints with the friction between them.
//!
//! # Limitations
//! - A stack is quasi-static: the upper object is judged on the lower's top
//!   face as if that face moved with the tray (the lower one is checked to
//!   stay put), and no rocking of one object on the other is simulated.
//! - Tilting compensates one body: the tray turns about the set's common
//!   centre of mass, and each object takes the rest of its load at its
//!   place.

use nalgebra::{Matrix3, Vector3};
use waiter_stability::{
    BalanceCondition, Block, LimitReport, LimitSettings, LimitSource, MassDistribution, Payload,
    StabilityError, SupportLine, SupportRegion, TrayLimits,
};

use crate::error::{Result, WaiterError};

/// The composite body of an object and every object standing on it, in
/// the lower object's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stack {
    /// The total mass (kg).
    pub mass: f64,
    /// The composite centre of mass (m, lower object's frame).
    pub centre_of_mass: [f64; 3],
    /// The composite inertia about it per unit mass (m^2).
    pub inertia_per_mass: [[f64; 3]; 3],
}

/// One object as a plan carries it.
#[derive(Clone, Debug)]
pub struct Carried {
    /// Its name (the payload's for a plan of one payload).
    pub name: String,
    /// The object (its entry's friction applied).
    pub payload: Payload,
    /// The condition it is judged by at every tick: its own, or, carrying
    /// others, the stack's ([`Carried::stack`]).
    pub balance: BalanceCondition,
    /// Its frame's origin in the tray frame (m): on the tray surface, or on
    /// the top face of the object below.
    pub offset: Vector3<f64>,
    /// Its frame's orientation in the tray frame (a rotation about the tray
    /// normal by `heading`).
    pub in_tray: Matrix3<f64>,
    /// Its heading: its `x` axis from the tray's (rad).
    pub heading: f64,
    /// `Some` for an object carrying others: the body it is judged as.
    pub stack: Option<Stack>,
    /// The settings `balance` was built with.
    pub settings: LimitSettings,
    /// Read from a tray file (its errors name the tray's entry), not a
    /// plan's one payload.
    pub on_tray: bool,
}

impl Carried {
    /// `error` with a payload known along one axis named as this object
    /// (the payload, or the tray's entry; a tray's object is named in its
    /// other payload errors too).
    pub(crate) fn name_uncovered(&self, error: WaiterError, segment: Option<usize>) -> WaiterError {
        match crate::error::name_uncovered_in(
            error,
            &self.payload,
            segment,
            self.on_tray.then_some(self.name.as_str()),
        ) {
            // any other payload error of a tray's object names the object
            WaiterError::Stability(e) if self.on_tray => WaiterError::InvalidArgument {
                name: "tray",
                value: format!("`{}`", self.name),
                reason: e.to_string(),
            },
            other => other,
        }
    }
}

impl Carried {
    /// One payload at the tray's origin, its `x` axis `heading` (rad) from
    /// the tray's.
    ///
    /// # Errors
    /// The payload's balance condition errors.
    pub fn payload(payload: &Payload, heading: f64, settings: &LimitSettings) -> Result<Self> {
        Ok(Self {
            name: payload.name().to_string(),
            payload: payload.clone(),
            balance: payload.balance(settings)?,
            offset: Vector3::zeros(),
            in_tray: heading_matrix(heading),
            heading,
            stack: None,
            settings: *settings,
            on_tray: false,
        })
    }

    /// Its limits along `direction` (its own frame) on a level tray without
    /// rotation: the payload's ([`Payload::limits`]), or carrying others,
    /// the stack's centre of mass over its footprint's edges and sliding at
    /// its friction.
    ///
    /// # Errors
    /// The stability crate's.
    pub fn limits(
        &self,
        direction: [f64; 2],
        settings: &LimitSettings,
    ) -> std::result::Result<LimitReport, StabilityError> {
        let Some(stack) = &self.stack else {
            // the condition built with these settings is reused (a
            // cylinder's region has 4,096 lines)
            return if *settings == self.settings {
                self.payload.limits_with(&self.balance, direction, settings)
            } else {
                self.payload.limits(direction, settings)
            };
        };
        let length = direction[0].hypot(direction[1]);
        let u = [direction[0] / length, direction[1] / length];
        let rebuilt;
        let balance = if *settings == self.settings {
            &self.balance
        } else {
            rebuilt = stack_balance(&self.payload, stack, settings)?;
            &rebuilt
        };
        let (speed_up, braking) = balance.region().tipping_limits(u)?;
        let g = settings.gravity;
        let sliding = self.payload.friction().map(|mu| g * mu);
        let limit =
            |tipping: f64| (settings.margin * sliding.map_or(tipping, |s| tipping.min(s))).max(0.0);
        Ok(LimitReport {
            limits: TrayLimits {
                speed_up: limit(speed_up.critical_acceleration),
                braking: limit(braking.critical_acceleration),
            },
            speed_up,
            braking,
            sliding_acceleration: sliding,
            drag_deceleration: 0.0,
            stability_index: self.payload.geometry().map(|g| g.stability_index()),
        })
    }

    /// The rigid block rocked for a move along `direction` (its own frame):
    /// the payload's ([`Payload::rocking_block`]), or carrying others, the
    /// stack's (its composite centre of mass over the lower footprint).
    ///
    /// # Errors
    /// The stability crate's.
    pub fn rocking_block(
        &self,
        direction: [f64; 2],
        gravity: f64,
    ) -> std::result::Result<Block, StabilityError> {
        let Some(stack) = &self.stack else {
            return self.payload.rocking_block(direction, gravity);
        };
        let geometry = self.payload.geometry().ok_or(StabilityError::MassUnknown {
            what: "an object carrying others",
        })?;
        let length = direction[0].hypot(direction[1]);
        let u = [direction[0] / length, direction[1] / length];
        let c = [stack.centre_of_mass[0], stack.centre_of_mass[1]];
        let axis = [-u[1], u[0], 0.0];
        let k = &stack.inertia_per_mass;
        let mut about = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                about += axis[i] * k[i][j] * axis[j];
            }
        }
        let block = Block {
            height: stack.centre_of_mass[2],
            rear: geometry.footprint().exit_distance(c, [-u[0], -u[1]]),
            front: geometry.footprint().exit_distance(c, u),
            mass: stack.mass,
            inertia: stack.mass * about,
        };
        block.validate()?;
        Ok(block)
    }
}

/// The smallest level-tray acceleration (m/s^2, per unit of the effective
/// gravity `(g + a_z) / g`) that reaches the static limit of `balance` in
/// any direction: its smallest support line's critical value, or `g mu`
/// when sliding comes first.
pub fn smallest_limit(balance: &BalanceCondition, gravity: f64) -> f64 {
    let tipping = balance
        .region()
        .lines()
        .iter()
        .map(|l| l.critical)
        .fold(f64::INFINITY, f64::min);
    let sliding = balance.friction().map_or(f64::INFINITY, |mu| mu * gravity);
    tipping.min(sliding)
}

/// The rotation about the tray normal by `heading` (rad).
pub fn heading_matrix(heading: f64) -> Matrix3<f64> {
    *nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), heading).matrix()
}

/// The balance condition of a stack over its lower object's footprint: the
/// composite centre of mass over the footprint's edges, the lower object's
/// friction, the composite mass distribution.
///
/// # Errors
/// [`StabilityError::MassUnknown`] for a lower object without parts.
pub fn stack_balance(
    lower: &Payload,
    stack: &Stack,
    settings: &LimitSettings,
) -> std::result::Result<BalanceCondition, StabilityError> {
    let geometry = lower.geometry().ok_or(StabilityError::MassUnknown {
        what: "an object carrying others (its footprint and mass)",
    })?;
    let c = stack.centre_of_mass;
    let g = settings.gravity;
    let lines = geometry
        .edge_levers(c)
        .into_iter()
        .map(|(outward, distance)| SupportLine {
            normal: [-outward[0], -outward[1]],
            critical: g * distance.max(0.0) / c[2],
            source: LimitSource::Geometry,
        })
        .collect();
    BalanceCondition::new(
        SupportRegion::new(lines, g)?,
        lower.friction(),
        Some(MassDistribution {
            centre_of_mass: c,
            inertia_per_mass: stack.inertia_per_mass,
        }),
    )
}

/// The most rocking blocks a path's verification simulates per object: 16,
/// spread evenly (by angle) over the support region's edge normals (up to
/// sign). A rectangular footprint has 2, a cylinder's 4,096-gon 2,048, each
/// block fed the acceleration's component along it: 16 of those, 11.25
/// degrees apart, come within 5.6 degrees of every direction (a component
/// at least 0.995 of the acceleration), and the balance condition judges
/// every direction exactly at every tick (it made a two-segment plan with
/// the flute take 0.69 s instead of 10 ms).
pub const MAX_ROCKING_BLOCKS: usize = 16;

/// An object placed for a plan: its frame against the base frame's while
/// the tray is level.
#[derive(Clone, Debug)]
pub struct Placed {
    /// The object.
    pub carried: Carried,
    /// Rotation from the base frame into the object's frame (a rotation
    /// about `z`), row-major.
    pub base_to_payload: [[f64; 3]; 3],
    /// The first segment's horizontal direction in the object's frame.
    pub first_direction: [f64; 2],
}

impl Placed {
    /// `carried` on a tray at `start_rotation` (level), the first segment
    /// along the base-frame horizontal unit `first_horizontal`: its
    /// heading from the first segment seen from the tray is its yaw as a
    /// payload's (`--payload-yaw`), so that one object at the tray's origin
    /// headed along the first segment is that payload, to the last bit.
    pub fn on_tray(
        carried: Carried,
        start_rotation: &Matrix3<f64>,
        first_horizontal: &Vector3<f64>,
    ) -> Self {
        let along_tray = start_rotation.transpose() * first_horizontal;
        let yaw = carried.heading - along_tray.y.atan2(along_tray.x);
        let heading = first_horizontal.y.atan2(first_horizontal.x) + yaw;
        let (sin, cos) = heading.sin_cos();
        Self {
            carried,
            base_to_payload: [[cos, sin, 0.0], [-sin, cos, 0.0], [0.0, 0.0, 1.0]],
            first_direction: [yaw.cos(), -yaw.sin()],
        }
    }

    /// The path's view of it.
    pub fn path_object(&self) -> PathObject<'_> {
        PathObject {
            carried: &self.carried,
            base_to_payload: self.base_to_payload,
            first_direction: self.first_direction,
        }
    }

    /// Its limits along the first segment.
    ///
    /// # Errors
    /// The stability crate's, the object named for a direction its payload
    /// does not cover.
    pub fn first_limits(&self, settings: &LimitSettings) -> Result<LimitReport> {
        self.carried
            .limits(self.first_direction, settings)
            .map_err(|e| self.carried.name_uncovered(e.into(), Some(1)))
    }

    /// The rocking blocks the verification replays, each with its axis
    /// (base frame): for a straight move (`straight`: its horizontal unit
    /// direction, base frame) along the move (its acceleration
    /// keeps that direction); for a path, whose acceleration turns, one
    /// block per edge normal of the support region (up to sign, at most
    /// [`MAX_ROCKING_BLOCKS`]), fed the acceleration's component along it:
    /// the region's usage is the largest of those components over their
    /// critical values.
    ///
    /// # Errors
    /// The object's, naming it.
    pub fn rocking_blocks(
        &self,
        straight: Option<[f64; 2]>,
        gravity: f64,
    ) -> Result<Vec<(Block, [f64; 2])>> {
        let directions: Vec<[f64; 2]> = if straight.is_some() {
            vec![self.first_direction]
        } else {
            // the edge normals up to sign, by angle in [0, pi) (n log n: a
            // round footprint has thousands)
            let mut unique: Vec<(f64, [f64; 2])> = self
                .carried
                .balance
                .region()
                .lines()
                .iter()
                .map(|line| {
                    let n = line.normal;
                    let n = if n[1] < 0.0 || n[1] == 0.0 && n[0] < 0.0 {
                        [-n[0], -n[1]]
                    } else {
                        n
                    };
                    (n[1].atan2(n[0]), n)
                })
                .collect();
            unique.sort_by(|a, b| a.0.total_cmp(&b.0));
            unique.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-9);
            // a round footprint has thousands of edges: rock a spread of
            // them (the balance condition judges every direction at every
            // tick)
            let step = unique.len().div_ceil(MAX_ROCKING_BLOCKS).max(1);
            unique.into_iter().step_by(step).map(|(_, n)| n).collect()
        };
        directions
            .iter()
            .map(|&d| {
                let axis = if let Some(axis) = straight {
                    axis
                } else {
                    // the same direction in the base frame (object -> base
                    // is the transpose of base_to_payload)
                    let r = &self.base_to_payload;
                    [
                        r[0][0] * d[0] + r[1][0] * d[1],
                        r[0][1] * d[0] + r[1][1] * d[1],
                    ]
                };
                let block = self
                    .carried
                    .rocking_block(d, gravity)
                    .map_err(|e| self.carried.name_uncovered(e.into(), None))?;
                Ok((block, axis))
            })
            .collect()
    }
}

/// What a plan found for one object it carries.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PlannedObject {
    /// Its name.
    pub name: String,
    /// Its limits along the first segment (m/s^2): the robust ones for an
    /// uncertain object.
    pub limits: TrayLimits,
    /// An uncertain object's limits there at its nominal values; `None`
    /// for a known one.
    pub nominal_limits: Option<TrayLimits>,
    /// Does it set the plan's speed-up limit along the first segment (the
    /// tightest of the objects' limits there; the first in file order of
    /// equal ones; none on a path without a horizontal part)? The
    /// segment's cap may be lower still: a vertical component or a blend
    /// lowers it ([`crate::path`]).
    pub binds_speed_up: bool,
    /// Does it set the braking limit?
    pub binds_braking: bool,
    /// Its largest tipping usage over the stream (1 = the static limit).
    pub max_tipping_usage: f64,
    /// Its largest sliding usage; `None` without a friction coefficient.
    pub max_sliding_usage: Option<f64>,
    /// The largest tilt of its rocking blocks (rad).
    pub max_tilt_rad: f64,
}

/// One object as a path's caps judge it.
#[derive(Clone, Copy, Debug)]
pub struct PathObject<'a> {
    /// The object (its balance condition and limits).
    pub carried: &'a Carried,
    /// Rotation from the base frame into the object's frame (the tray
    /// stays level, so it is a rotation about `z`): row-major.
    pub base_to_payload: [[f64; 3]; 3],
    /// The first segment's horizontal direction in the object's frame (for
    /// one payload its `+x` turned by minus its yaw), used as it is for the
    /// first segment.
    pub first_direction: [f64; 2],
}

/// The common centre of mass of `objects` in the tray frame (m): each
/// one's own mass at its own centre of mass, at its place (a stack's lower
/// object's condition holds the composite's; its own parts are its own).
///
/// # Errors
/// The first object whose parts (its mass distribution and geometry) are
/// unknown.
pub(crate) fn common_centre_of_mass<'a>(
    objects: impl IntoIterator<Item = &'a Carried>,
) -> std::result::Result<Vector3<f64>, &'a Carried> {
    let mut moment = Vector3::zeros();
    let mut mass = 0.0;
    for c in objects {
        let (Some(_), Some(geometry)) = (c.balance.mass_distribution(), c.payload.geometry())
        else {
            return Err(c);
        };
        let own = geometry.centre_of_mass();
        moment += geometry.mass() * (c.offset + c.in_tray * Vector3::from(own));
        mass += geometry.mass();
    }
    Ok(moment / mass)
}
