//! What a plan is asked for and what it is: [`PlanRequest`] (checked by
//! its `validate`), [`PlanSettings`], [`Redundancy`], and the immutable
//! [`Plan`] a caller queries. The data of the pipeline ([`crate::plan`]),
//! shared by its stages ([`crate::level`], [`crate::tilt_search`]); no
//! planning here.

use nalgebra::{Matrix3, Vector3};
use waiter_kinematics::{Chain, ResolvedRate, ResolvedRateSettings};
use waiter_mintime::{Method, Solution};
use waiter_stability::{BalanceCondition, BalanceState, LimitReport, Payload, TrayLimits};

use crate::carried::{Carried, PlannedObject};
use crate::error::{Result, WaiterError};
use crate::path::{TrayPath, MAX_PATH_POINTS};
use crate::robot::Robot;
use crate::tilt::{Tilt, TiltDeclined, TiltReference, TiltReport, MIN_TILT_ORDER};
use crate::verify::{Verification, VerifySettings};

/// The paper's experiment: velocity cap 0.3 m/s.
pub const DEFAULT_VELOCITY: f64 = 0.3;
/// The paper's experiment: jerk 9 m/s^3.
pub const DEFAULT_JERK: f64 = 9.0;
/// The default move: 0.4 m along the base +y axis (a sideways sweep in
/// front of the robot).
pub const DEFAULT_MOVE: [f64; 3] = [0.0, 0.4, 0.0];

/// How far off level (rad) the tray may be at the start pose before a plan
/// is refused, unless [`PlanRequest::max_start_tilt`] allows more: 1 mrad
/// (0.057 degrees). A tilt `t` loads the payload as a level-tray
/// acceleration of `g tan(t)` would (0.0098 m/s^2 here, 2.5% of the
/// plywood block's braking limit); the balance check at every tick judges
/// whatever tilt remains.
pub const LEVEL_TOLERANCE: f64 = 1e-3;

pub use crate::carried::MAX_ROCKING_BLOCKS;

/// The longest stream planned (s): ten minutes at 1 kHz is 600,000
/// commands; a payload whose limits need longer is refused.
pub const MAX_STREAM_DURATION: f64 = 600.0;

/// The smallest velocity, acceleration or jerk cap accepted (SI units):
/// 1e-6. Below it a move is not slow but absurd (at 5e-324 m/s the
/// profile's durations overflow).
pub const MIN_CAP: f64 = 1e-6;

/// The largest velocity, acceleration or jerk cap accepted (SI units):
/// 1e6, far beyond any arm (the joint limits bind long before).
pub const MAX_CAP: f64 = 1e6;

/// What to plan. Lengths in metres, angles in radians.
#[derive(Clone, Debug)]
pub struct PlanRequest {
    /// The object on the tray.
    pub payload: Payload,
    /// Yaw of the payload's `+x` axis from the first segment's horizontal
    /// direction (rad); 0 puts `+x` along it. The tray keeps its start yaw,
    /// so later segments load the payload in other directions.
    pub payload_yaw: f64,
    /// Start configuration; `None` = the robot's default (the ready pose).
    pub start: Option<Vec<f64>>,
    /// The largest tilt of the tray from level at the start pose that is
    /// accepted (rad); default [`LEVEL_TOLERANCE`]. The tray keeps its start
    /// orientation during the move, and the balance check judges the
    /// payload under the real gravity direction at every tick.
    pub max_start_tilt: f64,
    /// The via points, then the end: `(dx, dy, dz)` from the start tray
    /// position in the base frame (m). One point is a straight move.
    pub points: Vec<[f64; 3]>,
    /// The largest distance the tray may pass from a via point (m); 0 stops
    /// at each one. Default [`crate::path::DEFAULT_BLEND`].
    pub blend: f64,
    /// Velocity cap (m/s).
    pub velocity: f64,
    /// Jerk cap (m/s^3).
    pub jerk: f64,
    /// Override of the payload's speed-up limit (m/s^2).
    pub accel: Option<f64>,
    /// Override of the payload's braking limit (m/s^2, positive).
    pub decel: Option<f64>,
    /// Safety margin on the payload's static limits, `(0, 1]`; `None` = the
    /// stability crate's default 0.7.
    pub margin: Option<f64>,
    /// Profile order (3 = jerk-limited; higher layers are capped at
    /// `J (J / A)^(k-3)`, the top layer likewise).
    pub order: usize,
    /// Planner.
    pub method: Method,
    /// Eq. 24's time/effort weight (optimize only).
    pub effort_weight: Option<f64>,
    /// `Some`: carry every object of this tray, each at its place
    /// ([`crate::tray`]), instead of [`PlanRequest::payload`] (which is
    /// then not used; `payload_yaw` must be 0: the tray gives each
    /// object's heading). `None` (default): the payload at the tray's
    /// origin.
    pub tray: Option<crate::tray::Tray>,
    /// `Some`: tilt the tray to cancel the inertial load
    /// ([`crate::tilt`]); the order must then be at least
    /// [`crate::tilt::MIN_TILT_ORDER`]. `None` (default): a level tray.
    pub tilt: Option<Tilt>,
}

impl PlanRequest {
    /// The embedded default: the plywood block, the ready pose, 0.4 m along
    /// base +y, V = 0.3 m/s, J = 9 m/s^3, minimum time.
    ///
    /// # Errors
    /// Only if the compiled-in payload were broken.
    pub fn paper_default() -> Result<Self> {
        Ok(Self {
            payload: crate::stability::load_payload(None)?,
            payload_yaw: 0.0,
            start: None,
            max_start_tilt: LEVEL_TOLERANCE,
            points: vec![DEFAULT_MOVE],
            blend: crate::path::DEFAULT_BLEND,
            velocity: DEFAULT_VELOCITY,
            jerk: DEFAULT_JERK,
            accel: None,
            decel: None,
            margin: None,
            order: 3,
            method: Method::MinimumTime,
            effort_weight: None,
            tray: None,
            tilt: None,
        })
    }

    fn argument(name: &'static str, value: f64, ok: bool, reason: &str) -> Result<()> {
        if value.is_finite() && ok {
            Ok(())
        } else {
            Err(WaiterError::InvalidArgument {
                name,
                value: crate::error::short(value),
                reason: reason.into(),
            })
        }
    }

    /// Check the plain numbers (the payload and planner check the rest).
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] naming the option.
    pub fn validate(&self) -> Result<()> {
        Self::argument(
            "payload_yaw",
            self.payload_yaw,
            self.payload_yaw.abs() <= std::f64::consts::TAU,
            "must be in [-2 pi, 2 pi] rad",
        )?;
        Self::argument(
            "max_start_tilt",
            self.max_start_tilt,
            (0.0..std::f64::consts::FRAC_PI_2).contains(&self.max_start_tilt),
            "must be in [0, pi/2) rad",
        )?;
        if self.points.is_empty() || self.points.len() > MAX_PATH_POINTS {
            return Err(WaiterError::InvalidArgument {
                name: "points",
                value: self.points.len().to_string(),
                reason: format!(
                    "a path has 1 to {MAX_PATH_POINTS} points (via points and the end)"
                ),
            });
        }
        for point in &self.points {
            for &d in point {
                // 1e3 m is far beyond any arm: refused here, not by IK
                Self::argument(
                    "points",
                    d,
                    d.abs() <= 1e3,
                    "must be finite and within 1 km (m)",
                )?;
            }
        }
        Self::argument(
            "blend",
            self.blend,
            self.blend >= 0.0 && self.blend <= 1e3,
            "must be in [0, 1e3] m",
        )?;
        let cap = |name, value: f64, unit: &str| {
            Self::argument(
                name,
                value,
                (MIN_CAP..=MAX_CAP).contains(&value),
                &format!("must be in [1e-6, 1e6] {unit}"),
            )
        };
        cap("velocity", self.velocity, "m/s")?;
        cap("jerk", self.jerk, "m/s^3")?;
        if let Some(a) = self.accel {
            cap("accel", a, "m/s^2")?;
        }
        if let Some(a) = self.decel {
            cap("decel", a, "m/s^2")?;
        }

        if !(2..=waiter_scurve::MAX_ORDER).contains(&self.order) {
            return Err(WaiterError::InvalidArgument {
                name: "order",
                value: self.order.to_string(),
                reason: format!("must be in 2..={}", waiter_scurve::MAX_ORDER),
            });
        }
        if let Some(tray) = &self.tray {
            tray.validate()?;
            Self::argument(
                "payload_yaw",
                self.payload_yaw,
                self.payload_yaw == 0.0,
                "must be 0 with a tray: the tray file gives each object's heading (yaw)",
            )?;
        }
        if let Some(tilt) = &self.tilt {
            tilt.validate()?;
            if self.order < MIN_TILT_ORDER {
                return Err(WaiterError::InvalidArgument {
                    name: "order",
                    value: self.order.to_string(),
                    reason: format!(
                        "a tilting tray needs order >= {MIN_TILT_ORDER}: its angular jerk follows \
                         the crackle, and a lower order steps the tray's angular velocity or \
                         acceleration"
                    ),
                });
            }
            if self.method != Method::MinimumTime {
                return Err(WaiterError::InvalidArgument {
                    name: "method",
                    value: self.method.name().into(),
                    reason: "a tilting plan is minimum time against the robot's limits".into(),
                });
            }
            if let Some(weight) = self.effort_weight {
                return Err(WaiterError::InvalidArgument {
                    name: "effort_weight",
                    value: crate::error::short(weight),
                    reason: "a tilting plan is minimum time against the robot's limits: it \
                             weighs no effort"
                        .into(),
                });
            }
        }
        Ok(())
    }

    /// The move direction in the payload frame: its `+x` axis is the first
    /// segment's horizontal direction turned by the payload's yaw.
    pub fn payload_direction(&self) -> [f64; 2] {
        [self.payload_yaw.cos(), -self.payload_yaw.sin()]
    }
}

/// How to generate and check the stream; plain data with documented
/// defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanSettings {
    /// Control rate (Hz). Default 1000 (the Panda's loop).
    pub rate: f64,
    /// Tray position error feedback gain (1/s). Default 500: half of the
    /// deadbeat gain at 1 kHz.
    pub position_gain: f64,
    /// Tray orientation error feedback gain (1/s). Default 500.
    pub orientation_gain: f64,
    /// Resolved-rate damping and posture settings; the rest posture is the
    /// start. Default: [`ResolvedRateSettings::default`] with the posture
    /// gain 0 (minimum-norm joint velocities): a posture pull would keep the
    /// joints moving when the tray stops, and the stream must end at rest.
    pub resolved_rate: ResolvedRateSettings,
    /// The checks' tolerances. Default [`VerifySettings::default`].
    pub verify: VerifySettings,
    /// How the arm's redundancy is resolved; `None` (default): the plan's
    /// choice, [`Redundancy::MinimumNorm`] for a level tray and
    /// [`Redundancy::LimitWeighted`] for a tilting one (its rotation loads
    /// the wrist: 1.130 -> 1.108 s for the default move at V = 1, J = 30).
    pub redundancy: Option<Redundancy>,
}

/// How the resolved rate shares a tray twist among the seven joints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Redundancy {
    /// The smallest `|dq|` (the plan's default).
    #[default]
    MinimumNorm,
    /// The smallest `sum (dq_i / a_i)^2`, `a_i` each joint's acceleration
    /// limit: a joint that may accelerate more takes more of the motion,
    /// so the joints' usages of their limits even out.
    LimitWeighted,
}

/// The resolved rate of `redundancy` on `chain`.
///
/// # Errors
/// Kinematics errors for bad settings.
pub fn resolved_rate(
    chain: &Chain,
    redundancy: Redundancy,
    settings: ResolvedRateSettings,
) -> Result<ResolvedRate> {
    Ok(match redundancy {
        Redundancy::MinimumNorm => ResolvedRate::new(chain, settings)?,
        Redundancy::LimitWeighted => {
            let limits: Vec<f64> = chain
                .joints()
                .iter()
                .map(|j| j.limits.acceleration)
                .collect();
            let mean = limits.iter().sum::<f64>() / limits.len().max(1) as f64;
            let scales: Vec<f64> = limits.iter().map(|a| a / mean).collect();
            ResolvedRate::with_scales(chain, settings, &scales)?
        }
    })
}

impl PlanSettings {
    /// Check every field: a finite positive rate and gains, and the
    /// resolved-rate and verification settings.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] naming the field, or the
    /// kinematics crate's error for the resolved-rate settings.
    pub fn validate(&self) -> Result<()> {
        crate::error::positive("rate", self.rate)?;
        crate::error::positive("position_gain", self.position_gain)?;
        crate::error::positive("orientation_gain", self.orientation_gain)?;
        self.resolved_rate.validate()?;
        self.verify.validate()
    }
}

impl Default for PlanSettings {
    fn default() -> Self {
        Self {
            rate: 1000.0,
            position_gain: 500.0,
            orientation_gain: 500.0,
            resolved_rate: ResolvedRateSettings {
                posture_gain: 0.0,
                ..ResolvedRateSettings::default()
            },
            verify: VerifySettings::default(),
            redundancy: None,
        }
    }
}

/// A verified plan: the profile, the stream, and what the checks measured.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Joint names (the chain's).
    pub joint_names: Vec<String>,
    /// The payload's limits along the first segment's horizontal direction
    /// (robust: for every parameter set of an uncertain payload).
    pub limit_report: LimitReport,
    /// An uncertain payload's limits along the same direction at its
    /// nominal values, beside the robust ones of `limit_report`; `None` for
    /// a payload known exactly.
    pub nominal_limits: Option<TrayLimits>,
    /// The caps the first segment's profile used (payload limits or
    /// overrides along its 3D direction, times the fit scale).
    pub limits: TrayLimits,
    /// The first segment's profile (the whole move for a straight one).
    pub solution: Solution,
    /// The tray path: every segment's profile and start time.
    pub path: TrayPath,
    /// Profile time over stream time (`<= 1`): the profile is stretched to a
    /// whole number of ticks.
    pub time_scale: f64,
    /// Control period (s).
    pub period: f64,
    /// Joint positions each command starts from (`ticks x dof`, row-major).
    pub positions: Vec<f64>,
    /// Joint-velocity commands (`ticks x dof`, row-major).
    pub velocities: Vec<f64>,
    /// What verification measured.
    pub verification: Verification,
    /// The scale `--fit` applied to the caps (1 without `--fit`).
    pub fit_scale: f64,
    /// The payload's balance condition (at the request's limit settings),
    /// for trackers that correct or stop the tray mid-motion.
    pub balance: BalanceCondition,
    /// Base frame -> payload frame rotation while the tray is level (the
    /// payload keeps its yaw).
    pub base_to_payload: Matrix3<f64>,
    /// The payload usage the plan was held to: the safety margin (0.7 of
    /// the static tipping limit by default).
    pub margin: f64,
    /// The tray speed cap the plan used (m/s, the request's times the fit
    /// scale).
    pub velocity_cap: f64,
    /// The tray jerk cap the plan used (m/s^3).
    pub jerk_cap: f64,
    /// What the tilting search found; `None` for a level tray.
    pub tilt: Option<TiltReport>,
    /// `Some` when a tilting tray was asked for and the level tray was
    /// faster: this plan is then the level one, and this says why.
    pub tilt_declined: Option<TiltDeclined>,
    /// How the tray turns with the acceleration; `None` for a level tray.
    pub tilt_reference: Option<TiltReference>,
    /// The tray's orientation at the start (base frame).
    pub start_rotation: Matrix3<f64>,
    /// The payload frame's orientation in the tray frame (a rotation about
    /// the tray normal).
    pub in_tray: Matrix3<f64>,
    /// How its stream resolved the arm's redundancy (a tracker resolves it
    /// the same way).
    pub redundancy: Redundancy,
    /// What it found for each object carried (one for a plan of one
    /// payload), in the tray file's order.
    pub objects: Vec<PlannedObject>,
    /// The objects carried, each at its place on the tray, as verification
    /// judged them (`balance`, `base_to_payload` and `in_tray` above are
    /// the first one's).
    pub carried: Vec<Carried>,
}

impl Plan {
    /// Number of moving joints.
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// Number of commands.
    pub fn ticks(&self) -> usize {
        self.velocities.len() / self.dof().max(1)
    }

    /// Time of the last command (s): `(ticks - 1) * period`.
    pub fn duration(&self) -> f64 {
        (self.ticks().saturating_sub(1)) as f64 * self.period
    }

    /// The joint positions command `tick` starts from.
    pub fn position(&self, tick: usize) -> &[f64] {
        let n = self.dof();
        &self.positions[tick * n..(tick + 1) * n]
    }

    /// The joint velocities of command `tick`.
    pub fn velocity(&self, tick: usize) -> &[f64] {
        let n = self.dof();
        &self.velocities[tick * n..(tick + 1) * n]
    }

    /// The payload's balance state at every tick as the robot executes the
    /// stream: forward kinematics of the joint positions each command
    /// starts from, then [`crate::verify::for_each_balance_state`] (the
    /// rotation terms included). The load `sigma` of each state is what
    /// the pictures trace inside the support region. For a tray, the first
    /// object's ([`Plan::object_load_trace`]).
    ///
    /// # Errors
    /// Kinematics errors for a robot other than the plan's; a
    /// [`WaiterError::Verification`] "payload model" failure.
    pub fn load_trace(&self, robot: &Robot) -> Result<Vec<BalanceState>> {
        self.object_load_trace(robot, 0)
    }

    /// [`Plan::load_trace`] of carried object `object` (in
    /// [`Plan::carried`]'s order) at its place on the tray.
    ///
    /// # Errors
    /// As [`Plan::load_trace`]; [`WaiterError::InvalidArgument`] for an
    /// object the plan does not carry.
    pub fn object_load_trace(&self, robot: &Robot, object: usize) -> Result<Vec<BalanceState>> {
        let carried = self
            .carried
            .get(object)
            .ok_or_else(|| WaiterError::InvalidArgument {
                name: "object",
                value: object.to_string(),
                reason: format!("the plan carries {} objects", self.carried.len()),
            })?;
        let chain = robot.working_chain();
        let mut positions = Vec::with_capacity(self.ticks());
        let mut rotations = Vec::with_capacity(self.ticks());
        for k in 0..self.ticks() {
            let tip = chain.tip_frame(self.position(k))?;
            positions.push(tip.translation + tip.rotation * carried.offset);
            rotations.push(tip.rotation);
        }
        let mut states = Vec::with_capacity(positions.len());
        crate::verify::for_each_balance_state(
            &positions,
            &rotations,
            self.period,
            &carried.balance,
            &carried.in_tray,
            carried.balance.region().gravity(),
            |_, state| {
                states.push(*state);
                Ok(())
            },
        )
        .map_err(WaiterError::Verification)?;
        Ok(states)
    }

    /// The planned tray pose at path time `t` (s): the tray origin (m,
    /// base frame) and its orientation; level at the start orientation, or
    /// turned about the payload's centre of mass on a tilting plan.
    pub fn tray_pose(&self, t: f64) -> (Vector3<f64>, Matrix3<f64>) {
        let state = self.path.state_at(t);
        match &self.tilt_reference {
            None => (state.position, self.start_rotation),
            Some(tilt) => tilt.pose(&state),
        }
    }
}

/// The caps of a tilting plan's profile (the search's variables).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TiltCaps {
    /// The share of the load's angle the tray tilts by, `(0, 1]`.
    pub compensation: f64,
    /// The largest angle of the load `a - g` from the vertical (rad).
    pub load_angle: f64,
    /// Jerk (m/s^3).
    pub jerk: f64,
    /// Snap, crackle (m/s^4, m/s^5).
    pub higher: [f64; 2],
}
