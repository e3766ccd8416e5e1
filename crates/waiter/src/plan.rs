//! The pipeline (paper section IV): payload -> tray limits along each
//! segment -> minimum-time profiles -> the level tray path through the via
//! points, blended ([`crate::path`]) -> closed-loop resolved rate at 1 kHz
//! -> joint-velocity stream -> independent verification.

use nalgebra::{Matrix3, Vector3, Vector6};
use waiter_kinematics::{
    Chain, Frame, IkSettings, InverseKinematics, ResolvedRate, ResolvedRateSettings,
};
use waiter_mintime::{Method, Solution};
use waiter_stability::{
    BalanceCondition, BalanceState, LimitReport, LimitSettings, Payload, RockingSettings,
    TrayLimits,
};

use crate::error::{CheckFailure, Result, WaiterError};
use crate::path::{plan_path, PathLimits, TrayPath, MAX_PATH_POINTS};
use crate::robot::Robot;
use crate::tilt::{Tilt, TiltDeclined, TiltReference, TiltReport, MIN_TILT_ORDER};
use crate::verify::{verify, PayloadCheck, Reference, Verification, VerifySettings};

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

/// The most rocking blocks a path's verification simulates: 16, spread
/// evenly (by angle) over the support region's edge normals (up to sign).
/// A rectangular footprint has 2, a cylinder's 4,096-gon 2,048, each block
/// fed the acceleration's component along it: 16 of those, 11.25 degrees
/// apart, come within 5.6 degrees of every direction (a component at least
/// 0.995 of the acceleration), and the balance condition judges every
/// direction exactly at every tick (it made a two-segment plan with the
/// flute take 0.69 s instead of 10 ms).
pub const MAX_ROCKING_BLOCKS: usize = 16;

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
            if self.method != Method::MinimumTime || self.effort_weight.is_some() {
                return Err(WaiterError::InvalidArgument {
                    name: "method",
                    value: self.method.name().into(),
                    reason: "a tilting plan is minimum time against the robot's limits".into(),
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
    /// The payload's limits along the first segment's horizontal direction.
    pub limit_report: LimitReport,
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
    /// the pictures trace inside the support region.
    ///
    /// # Errors
    /// Kinematics errors for a robot other than the plan's; a
    /// [`WaiterError::Verification`] "payload model" failure.
    pub fn load_trace(&self, robot: &Robot) -> Result<Vec<BalanceState>> {
        let chain = robot.working_chain();
        let mut positions = Vec::with_capacity(self.ticks());
        let mut rotations = Vec::with_capacity(self.ticks());
        for k in 0..self.ticks() {
            let tip = chain.tip_frame(self.position(k))?;
            positions.push(tip.translation);
            rotations.push(tip.rotation);
        }
        let mut states = Vec::with_capacity(positions.len());
        crate::verify::for_each_balance_state(
            &positions,
            &rotations,
            self.period,
            &self.balance,
            &self.in_tray,
            self.balance.region().gravity(),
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

/// Plan, generate and verify at the requested caps times `scale`.
///
/// # Errors
/// [`WaiterError::InvalidArgument`] / payload / planner / kinematics errors;
/// [`WaiterError::Verification`] naming the failed check, joint and tick.
pub fn plan_scaled(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
    scale: f64,
) -> Result<Plan> {
    request.validate()?;
    settings.validate()?;
    if let Some((joint, "velocity")) = robot.unknown_limit() {
        return Err(WaiterError::InvalidArgument {
            name: "urdf",
            value: format!("joint `{joint}` without a velocity limit"),
            reason: "a stream is checked against every joint's velocity limit: give the joint \
                     `<limit velocity=\"...\"/>` (> 0) in the URDF"
                .into(),
        });
    }
    if let Some((joint, what)) = robot.unknown_limit() {
        // a check that cannot be done is refused, never skipped
        return Err(WaiterError::InvalidArgument {
            name: "limits",
            value: format!("missing (joint `{joint}` has no {what} limit)"),
            reason: "a stream is checked against every joint's velocity, acceleration and jerk \
                     limits, and a URDF holds no acceleration or jerk limits: give them in a \
                     limits file (the format of robots/panda/limits.json)"
                .into(),
        });
    }
    if request.tilt.is_some() {
        return crate::tilt::plan_tilted(robot, request, settings, scale);
    }
    plan_with(robot, request, settings, scale, None)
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

/// The first stage of a plan: the start (checked), the payload's balance
/// condition and frame, and the tray path with every segment's profile;
/// no stream yet. Cheap next to the stream and its verification (a
/// profile per segment), so the tilting search bounds its candidates
/// with it.
pub(crate) struct PathStage {
    /// The start configuration.
    pub start: Vec<f64>,
    /// The tray frame there.
    pub start_frame: Frame,
    /// The payload's limit settings (the request's margin).
    pub limit_settings: LimitSettings,
    /// The payload's balance condition.
    pub balance: BalanceCondition,
    /// The first segment's horizontal direction (base frame).
    pub first_horizontal: Vector3<f64>,
    /// The move direction in the payload frame.
    pub payload_direction: [f64; 2],
    /// Base frame -> payload frame (level tray).
    pub base_to_payload: [[f64; 3]; 3],
    /// The tray path.
    pub path: TrayPath,
}

/// [`PathStage`] of a valid request.
pub(crate) fn path_stage(
    robot: &Robot,
    request: &PlanRequest,
    scale: f64,
    tilt_caps: Option<&TiltCaps>,
) -> Result<PathStage> {
    let (start, start_frame) = start_of(robot, request)?;
    let mut limit_settings = LimitSettings::default();
    if let Some(m) = request.margin {
        limit_settings.margin = m;
    }
    let origin = start_frame.translation;
    let relative: Vec<Vector3<f64>> = request
        .points
        .iter()
        .map(|p| Vector3::new(p[0], p[1], p[2]))
        .collect();
    // The payload's +x: the first segment with a horizontal part, turned
    // by the payload's yaw; the tray (and so the payload) keeps its yaw.
    let first_horizontal = {
        let mut from = Vector3::zeros();
        let mut found = Vector3::x();
        for &to in &relative {
            let d = to - from;
            let h = d.x.hypot(d.y);
            if h > 0.0 {
                found = Vector3::new(d.x / h, d.y / h, 0.0);
                break;
            }
            from = to;
        }
        found
    };
    let payload_direction = request.payload_direction();
    let balance = request.payload.balance(&limit_settings)?;
    let heading = first_horizontal.y.atan2(first_horizontal.x) + request.payload_yaw;
    let (sin, cos) = heading.sin_cos();
    // base -> payload: the transpose of the payload's axes in the base frame
    let base_to_payload = [[cos, sin, 0.0], [-sin, cos, 0.0], [0.0, 0.0, 1.0]];
    let path_limits = PathLimits {
        payload: &request.payload,
        balance: &balance,
        base_to_payload,
        margin: limit_settings.margin,
        gravity: limit_settings.gravity,
        first_direction: payload_direction,
        overrides: (request.accel, request.decel),
        settings: &limit_settings,
        velocity: request.velocity * tilt_caps.map_or(1.0, |_| scale),
        jerk: tilt_caps.map_or(request.jerk, |t| t.jerk),
        order: request.order,
        method: request.method,
        effort_weight: request.effort_weight,
        scale: tilt_caps.map_or(scale, |_| 1.0),
        tilt: tilt_caps.map(|t| t.load_angle),
        higher: tilt_caps.map_or(&[], |t| &t.higher),
    };
    let path = plan_path(origin, &relative, request.blend, &path_limits)?;
    Ok(PathStage {
        start,
        start_frame,
        limit_settings,
        balance,
        first_horizontal,
        payload_direction,
        base_to_payload,
        path,
    })
}

/// One plan: a level tray (`tilt` `None`), or a tilting one with the
/// profile's caps; the request is valid.
pub(crate) fn plan_with(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
    scale: f64,
    tilt_caps: Option<&TiltCaps>,
) -> Result<Plan> {
    let stage = path_stage(robot, request, scale, tilt_caps)?;
    plan_from_stage(robot, request, settings, scale, tilt_caps, stage)
}

/// The rest of [`plan_with`] after its [`PathStage`]: reachability, the
/// stream and its verification.
pub(crate) fn plan_from_stage(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
    scale: f64,
    tilt_caps: Option<&TiltCaps>,
    stage: PathStage,
) -> Result<Plan> {
    let chain = robot.working_chain();
    let PathStage {
        start,
        start_frame,
        limit_settings,
        balance,
        first_horizontal,
        payload_direction,
        base_to_payload,
        path,
    } = stage;
    let limit_report = request
        .payload
        .limits(payload_direction, &limit_settings)
        .map_err(|e| crate::path::name_uncovered(e.into(), &request.payload, Some(1)))?;
    let solution = path.segments()[0].solution.clone();
    let caps = path.segments()[0].limits;

    // Every point must be reachable: IK from the start, point by point
    // (typed error naming the segment, exit 3).
    let mut ik = InverseKinematics::new(chain, IkSettings::default())?;
    let mut seed = start.clone();
    let mut q_goal = vec![0.0; chain.dof()];
    for (i, point) in path.points()[1..].iter().enumerate() {
        let mut goal = start_frame;
        goal.translation = *point;
        ik.solve(chain, &goal.to_isometry(), &seed, &mut q_goal)
            .map_err(|source| WaiterError::Unreachable {
                segment: i + 1,
                source,
            })?;
        seed.copy_from_slice(&q_goal);
    }

    let period = 1.0 / settings.rate;
    let duration = path.duration();
    if duration > MAX_STREAM_DURATION {
        return Err(WaiterError::TooLong {
            duration,
            limit: MAX_STREAM_DURATION,
        });
    }
    let steps = (duration * settings.rate - 1e-9).ceil().max(1.0) as usize;
    let time_scale = duration / (steps as f64 * period);
    // The payload's x axis in the tray frame: the first segment seen from
    // the tray, turned by the payload's yaw.
    let along_tray = start_frame.rotation.transpose() * first_horizontal;
    let payload_angle = along_tray.y.atan2(along_tray.x) + request.payload_yaw;
    let in_tray = *nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), payload_angle).matrix();
    let tilt_reference = match (tilt_caps, request.tilt) {
        (Some(_), Some(asked)) => {
            let mass = balance
                .mass_distribution()
                .ok_or_else(|| WaiterError::InvalidArgument {
                    name: "payload",
                    value: request.payload.name().into(),
                    reason: "a tilting tray needs the payload's parts (its centre of mass and \
                             inertia) for the rotation terms"
                        .into(),
                })?;
            let c = mass.centre_of_mass;
            Some(TiltReference {
                start_rotation: start_frame.rotation,
                centre_of_mass: in_tray * Vector3::new(c[0], c[1], c[2]),
                gravity: limit_settings.gravity,
                max_tilt: asked.max_tilt,
                compensation: tilt_caps.map_or(1.0, |t| t.compensation),
            })
        }
        _ => None,
    };
    let reference = Reference {
        start: start_frame,
        path: &path,
        time_scale,
        period,
        steps,
        tilt: tilt_reference,
    };
    let (positions, velocities) = generate(chain, &start, &reference, settings)?;
    // The rocking block: along the move for a straight one (its
    // acceleration keeps that direction); for a path, whose acceleration
    // turns, one block per edge normal of the support region (up to sign),
    // fed the acceleration's component along it: the region's usage is the
    // largest of those components over their critical values.
    let directions: Vec<[f64; 2]> = if path.segments().len() == 1 {
        vec![payload_direction]
    } else {
        // the edge normals up to sign, by angle in [0, pi) (n log n: a
        // round footprint has thousands)
        let mut unique: Vec<(f64, [f64; 2])> = balance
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
        // a round footprint has thousands of edges: rock a spread of them
        // (the balance condition has judged every direction at every tick)
        let step = unique.len().div_ceil(MAX_ROCKING_BLOCKS).max(1);
        unique.into_iter().step_by(step).map(|(_, n)| n).collect()
    };
    let blocks = directions
        .iter()
        .map(|&d| {
            // the same direction in the base frame (payload -> base is the
            // transpose of base_to_payload)
            let r = &base_to_payload;
            let axis = [
                r[0][0] * d[0] + r[1][0] * d[1],
                r[0][1] * d[0] + r[1][1] * d[1],
            ];
            let axis = if path.segments().len() == 1 {
                let u = path.segments()[0].direction;
                let h = u.x.hypot(u.y);
                [u.x / h, u.y / h]
            } else {
                axis
            };
            Ok((
                request
                    .payload
                    .rocking_block(d, limit_settings.gravity)
                    .map_err(|e| crate::path::name_uncovered(e.into(), &request.payload, None))?,
                axis,
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    let rocking = RockingSettings {
        gravity: limit_settings.gravity,
        friction: request.payload.friction(),
        ..RockingSettings::default()
    };
    let payload_check = PayloadCheck {
        balance: &balance,
        in_tray,
        bound: (limit_settings.margin * (1.0 + settings.verify.acceleration_tolerance)).min(1.0),
        gravity: limit_settings.gravity,
        blocks: &blocks,
        rocking: &rocking,
    };
    let tilt_reference = reference.tilt;
    let verification = verify(
        chain,
        &start,
        &velocities,
        &reference,
        &payload_check,
        &settings.verify,
    )
    .map_err(|mut failure| {
        // name the segment moving at the failing tick
        if path.segments().len() > 1 {
            failure.segment = Some(path.segment_at(reference.time(failure.tick)) + 1);
        }
        WaiterError::Verification(failure)
    })?;
    Ok(Plan {
        joint_names: chain.joints().iter().map(|j| j.name.clone()).collect(),
        limit_report,
        limits: caps,
        solution,
        path,
        time_scale,
        period,
        positions,
        velocities,
        verification,
        fit_scale: scale,
        base_to_payload: Matrix3::from_row_slice(&[
            base_to_payload[0][0],
            base_to_payload[0][1],
            base_to_payload[0][2],
            base_to_payload[1][0],
            base_to_payload[1][1],
            base_to_payload[1][2],
            base_to_payload[2][0],
            base_to_payload[2][1],
            base_to_payload[2][2],
        ]),
        balance,
        margin: limit_settings.margin,
        velocity_cap: request.velocity * scale,
        jerk_cap: tilt_caps.map_or(request.jerk * scale, |t| t.jerk),
        tilt: None,
        tilt_declined: None,
        tilt_reference,
        start_rotation: start_frame.rotation,
        in_tray,
        redundancy: settings.redundancy.unwrap_or(Redundancy::MinimumNorm),
    })
}

/// The start configuration (the request's, else the robot's default: the
/// ready pose for the Panda, the middle of the joint ranges for a custom
/// chain) and the tray frame there, checked: the right length, finite,
/// strictly inside the joint limits and the tray level within
/// [`PlanRequest::max_start_tilt`]. Each refusal is invalid input naming
/// `start`, and says when the start was the default one.
///
/// # Errors
/// [`WaiterError::InvalidArgument`] naming `start`; kinematics errors for
/// a start of the wrong length.
pub fn start_of(robot: &Robot, request: &PlanRequest) -> Result<(Vec<f64>, Frame)> {
    let chain = robot.working_chain();
    let (start, given) = match &request.start {
        Some(s) => (s.clone(), true),
        None => (robot.default_configuration(), false),
    };
    let which = if given {
        String::new()
    } else if robot.is_panda() {
        "the default start (the ready pose): ".to_string()
    } else {
        "the default start (the middle of every joint's range): ".to_string()
    };
    let hint = if given {
        ""
    } else {
        "; give a start configuration"
    };
    // Typed errors for a bad start (length, NaN) before anything else, and
    // a start on or beyond a position limit is refused as the robot would.
    if start.len() != chain.dof() {
        return Err(WaiterError::InvalidArgument {
            name: "start",
            value: format!("{} numbers", start.len()),
            reason: format!(
                "the chain has {} joints: give one position each (rad)",
                chain.dof()
            ),
        });
    }
    for (i, (q, joint)) in start.iter().zip(chain.joints()).enumerate() {
        let l = joint.limits;
        if !(*q > l.lower && *q < l.upper) {
            return Err(WaiterError::InvalidArgument {
                name: "start",
                value: format!("{which}q{} = {}", i + 1, crate::error::short(*q)),
                reason: format!(
                    "must be strictly inside joint {} `{}`'s limits [{}, {}] rad{hint}",
                    i + 1,
                    joint.name,
                    crate::error::short(l.lower),
                    crate::error::short(l.upper)
                ),
            });
        }
    }
    let start_frame = chain.tip_frame(&start)?;
    // The tray must start level (its normal along world +z) unless a tilt
    // was asked for: "level" is not "as at the start pose".
    let normal = start_frame.rotation.column(2);
    let tilt = normal.x.hypot(normal.y).atan2(normal.z);
    if tilt.is_nan() || tilt > request.max_start_tilt {
        return Err(WaiterError::InvalidArgument {
            name: "start",
            value: format!("{which}a tray {} degrees off level", degrees(tilt)),
            reason: format!(
                "the tray must start level within {} degrees (max_start_tilt {} rad){hint}",
                degrees(request.max_start_tilt),
                crate::error::short(request.max_start_tilt)
            ),
        });
    }
    Ok((start, start_frame))
}

/// An angle (rad) in degrees for a message: three decimals, or three
/// significant digits below a thousandth of a degree.
fn degrees(angle: f64) -> String {
    let d = angle.to_degrees();
    if d.abs() >= 1e-3 || d == 0.0 {
        format!("{d:.3}")
    } else {
        format!("{d:.3e}")
    }
}

/// Plan at the requested caps.
///
/// # Errors
/// As [`plan_scaled`].
pub fn plan(robot: &Robot, request: &PlanRequest, settings: &PlanSettings) -> Result<Plan> {
    plan_scaled(robot, request, settings, 1.0)
}

/// The coarse scales `--fit` tries, largest first: 1, 0.95, ... 0.05.
pub fn fit_scales() -> impl Iterator<Item = f64> {
    (0..20).map(|i| 1.0 - 0.05 * i as f64)
}

/// Bisection steps `--fit` takes between the last failing and the first
/// passing coarse scale (the reported scale is within 0.05 / 2^8 = 2e-4
/// of the largest passing one, on the safe side).
pub const FIT_BISECTIONS: usize = 8;

/// `--fit`: the largest scale of the caps (velocity, accelerations, jerk)
/// at which every check passes, found on [`fit_scales`] and refined by
/// [`FIT_BISECTIONS`] bisections; `progress` is told each scale tried.
///
/// # Errors
/// [`WaiterError::FitFailed`] with the last failure; any non-verification
/// error at once.
pub fn plan_fit(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
    mut progress: impl FnMut(f64),
) -> Result<Plan> {
    if request.tilt.is_some() {
        // the tilting search already finds the fastest caps that verify
        progress(1.0);
        return plan_scaled(robot, request, settings, 1.0);
    }
    let mut last = None;
    let mut smallest = 1.0;
    let mut failing = None;
    for scale in fit_scales() {
        progress(scale);
        smallest = scale;
        match plan_scaled(robot, request, settings, scale) {
            Ok(mut passing) => {
                if let Some(mut bad) = failing {
                    let mut good = scale;
                    for _ in 0..FIT_BISECTIONS {
                        let mid = 0.5 * (good + bad);
                        progress(mid);
                        match plan_scaled(robot, request, settings, mid) {
                            Ok(plan) => {
                                good = mid;
                                passing = plan;
                            }
                            Err(WaiterError::Verification(_)) => bad = mid,
                            Err(other) => return Err(other),
                        }
                    }
                }
                return Ok(passing);
            }
            Err(WaiterError::Verification(failure)) => {
                last = Some(failure);
                failing = Some(scale);
            }
            Err(other) => return Err(other),
        }
    }
    Err(WaiterError::FitFailed {
        smallest,
        last: last.unwrap_or(CheckFailure {
            check: "fit",
            joint: None,
            tick: 0,
            value: 0.0,
            limit: 0.0,
            segment: None,
        }),
    })
}

/// Closed-loop resolved rate along the reference, integrated as the robot
/// integrates (`q[k+1] = q[k] + dq[k] * period`). Command 0 and the two
/// after the profile ends are zero (the stream starts and ends at rest);
/// the reference starts moving at tick 1 ([`Reference`]).
fn generate(
    chain: &Chain,
    start: &[f64],
    reference: &Reference,
    settings: &PlanSettings,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let n = chain.dof();
    let ticks = reference.steps + 3;
    let mut positions = vec![0.0; ticks * n];
    let mut velocities = vec![0.0; ticks * n];
    let mut rate = resolved_rate(
        chain,
        settings.redundancy.unwrap_or(Redundancy::MinimumNorm),
        settings.resolved_rate,
    )?;
    let mut q = start.to_vec();
    let mut dq = vec![0.0; n];
    // the pose ahead of each tick is the next tick's own: computed once
    let mut ahead = reference.pose(1);
    for k in 0..ticks {
        positions[k * n..(k + 1) * n].copy_from_slice(&q);
        if k == 0 || k > reference.steps {
            dq.fill(0.0);
        } else {
            let tip: Frame = chain.tip_frame(&q)?;
            let (now, turned) = ahead;
            ahead = reference.pose(k + 1);
            let (next, turned_next) = ahead;
            let feed_forward = (next - now) / reference.period;
            let linear = feed_forward + (now - tip.translation) * settings.position_gain;
            let mut angular = waiter_kinematics::orientation_error(&turned, &tip.rotation)
                * settings.orientation_gain;
            if reference.tilt.is_some() {
                // the rotation from this tick's orientation to the next's,
                // as the position's feed-forward (world frame)
                angular += waiter_kinematics::rotation_log(&(turned_next * turned.transpose()))
                    / reference.period;
            }
            let twist = Vector6::new(
                linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
            );
            rate.step(chain, &q, &twist, start, &mut dq)?;
        }
        velocities[k * n..(k + 1) * n].copy_from_slice(&dq);
        for (qi, dqi) in q.iter_mut().zip(&dq) {
            *qi += dqi * reference.period;
        }
    }
    Ok((positions, velocities))
}
