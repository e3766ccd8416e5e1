//! Closed-loop tracking of a verified plan from the measured joints, with a
//! payload-safe correction, a safe stop and re-targeting at any tick.
//!
//! [`VelocityStream`](crate::stream::VelocityStream) replays the planned
//! commands open-loop: lag, a dropped cycle or a bump moves the tray off its
//! path and nothing brings it back. A [`Tracker`] computes each command from
//! the joints measured at that tick and the time elapsed:
//!
//! ```text
//! v = v_ref(t) + c,   w = w_c,   dq = J+(q) [v; w]   (the plan's damped resolved rate)
//! ```
//!
//! `v_ref` is the reference's exact velocity (the plan's path, or a stop or
//! re-target profile). The correction `c` steers towards
//! `c* = e/|e| min(K_p |e|, sqrt(2 b |e|))` for the tray position error
//! `e`: proportional near the path, and far from it no faster than it can
//! brake at `b`, a quarter of the deceleration the payload allows along `-e`
//! ([`CORRECTION_BRAKING_SHARE`]); on a level plan for the horizontal and
//! the vertical part of `e` each. Its
//! rate moves towards what reaches `c*` by at most
//! [`TrackerSettings::max_correction_jerk`] per second, and is then drawn
//! back from the reference's acceleration until the commanded tray
//! acceleration `a_ref + dc/dt` is inside the balance condition at
//! [`TrackerSettings::payload_bound`] (the closed-form
//! [`BalanceCondition::level_step`](waiter_stability::BalanceCondition::level_step)):
//! on a level plan whole when it is inside, else the part across the path
//! first and the part along it with what is left. (A tilting plan is
//! tracked as before these level-plan refinements: its error as one, its
//! rate split, its tilt corrected about the tray's origin.)
//! Because the admissible accelerations form a convex set, an arm that
//! reaches its commands through a lag (a weighted average of past
//! commands) moves the tray within it too. The orientation correction
//! `w_c` follows the same law at
//! [`TrackerSettings::max_angular_acceleration`], and on a level plan turns
//! the tray about the payload's centre of mass `r` (the origin is commanded
//! `c - w_c x r`, and `e` is the centre of mass's error): turned about the
//! tray's origin, a levelling at `al` accelerates the centre of mass by
//! `al x r`, which loads the payload. (A tilting plan's correction turns
//! about the origin at [`TrackerSettings::tilting_angular_acceleration`].)
//! On a level plan, the part of the rate the payload refuses leans the
//! tray: its orientation target turns by `phi = z x u / g`, `u` that
//! part's horizontal acceleration, so that gravity carries `g phi` of it
//! (a tray braking at its margin has only the room between the margin and
//! the bound to brake harder); at most
//! [`TrackerSettings::lean_share`] times the tilt that carries the
//! reference's acceleration along `u` over the next [`LEAN_LOOKAHEAD`]
//! (plus what the orientation correction turns back in that time), so the
//! lean is gone when the plan's acceleration is. The rate is then admitted
//! at the tray's measured tilt off its reference, which loads the payload
//! as the acceleration `g (e_o x z)` would (`e_o` the orientation error),
//! when that admits more of it.
//! Each joint's command is
//! then held within [`RATE_LIMIT_SHARE`] of its velocity, acceleration and
//! jerk limits as the robot differentiates commands (a bump is a step in
//! the measurement; the commands must not step with it).
//!
//! [`Tracker::stop`] replaces the reference by the time-optimal jerk-limited
//! stop along the current direction of motion (`waiter_mintime::stop`),
//! within the payload's speed-up and braking limits along that direction at
//! the plan's margin; [`Tracker::retarget`] by the time-optimal move from
//! the current state to rest at a new point on the current line
//! (`waiter_mintime::to_rest`, Ruckig's state-to-state optimum). Both are
//! closed-form and allocation-free, like every tick.
//!
//! A bump's step along the path is not caught up: while the path's
//! velocity hardly changes over it, or changes so that the tray has less
//! of the plan's acceleration to follow, the plan is re-timed to where the
//! tray is ([`Tracker::plan_delay`], [`RETIME_STEP`]), and only the step
//! across the path and the tilt are corrected.
//!
//! Every command then passes the safety filter (its `filter` module): the tray
//! motion it makes from the measured joints, as the robot differentiates
//! commands, is judged by every carried object's 3D balance condition at
//! its place (the tray's measured orientation, its rotation, the object's
//! point on the tray) and every joint's limits before it
//! leaves the tick; a command that fails is drawn back towards the
//! reference, or towards holding the tray's velocity when a bump left even
//! the reference inadmissible. Each command is judged at the orientation
//! the arm will execute it at: the measured one turned by the lead of the
//! commands over the measured joints (a lagging arm tilts late).
//! Measurements are checked first: a time that
//! does not advance by about a period, joints outside their limits or far
//! from where the last commands put them are refused, and
//! [`Tracker::brake`] gives the command to send instead. A re-target is
//! replayed on the arm's kinematics from the measured joints before it is
//! accepted (its feedback closing a bump's offset as the correction does,
//! braking-aware). On a tilting plan the orientation reference is the planned
//! tilt, and a stop or re-target tilts with its own acceleration (a
//! re-target from rest glides, as smoothly as the tilt turns).
//!
//! An arm that reaches its commands through a first-order lag of known
//! time constant ([`TrackerSettings::arm_lag`], off by default) is modelled:
//! the filter judges the tray the lagging arm moves (its velocity the last
//! commands reached through the lag), and the commands lead the lag by the
//! reference's acceleration times it, so the tray keeps to the reference
//! and a bump's tilt is countered from the first tick the arm can take. A
//! tilting plan delays its reference by the lag instead (not led: the
//! lead would add the lag times the snap to the commands' jerk).
//!
//! # Limitations
//! - Without [`TrackerSettings::arm_lag`] the filter predicts the tray from
//!   the commands: an arm that lags reaches them late (a weighted average
//!   of past commands, inside the same convex admissible set for a slowly
//!   turning tray), a dropped cycle doubles one tick's acceleration; the
//!   bound's distance from 1 absorbs both on the plans tested. A fast
//!   tilting plan (the plywood block at 1 m/s, 30 m/s^3) through a 0.03 s
//!   lag reaches 0.96 without a bump (0.81 through 0.02 s), the filter
//!   predicting 0.80: its tilt lags its acceleration; with the lag given
//!   (the reference delayed) 0.61 (0.56).
//! - A model longer than the arm's lag over-leads. A dropped cycle is not
//!   modelled (the model's velocity converges back within the lag).
//! - The lead of the commands over the measurements (the arm's lag) is
//!   estimated from the measured motion, a bump's step cut to [`LEAD_STEP`]:
//!   a bump of a few milliradians looks like a lag for a tick.
//! - Near a singularity a bump cannot be corrected: a plan nearer than
//!   [`TrackerSettings::min_singular_value`] is refused ([`MIN_SINGULAR_VALUE`]).
//! - Inside a blended corner the plan's own motion uses most of the bound.
//!   A +0.02 rad joint-2 bump there, which tilts the tray by as much and
//!   steps it 4 mm ahead while the plan brakes at its margin, leaves a
//!   level tray only the 0.1 between the plan's margin (0.7) and the
//!   filter's bound (0.8) to brake harder: kept level
//!   (`lean_share: 0`), the tray ran 4.9 mm past the first leg and settled
//!   in up to 0.83 s (4 of tests/disturbances.rs's 168 corner cases after
//!   0.5 s). Leaned, the slowest of the 168 settles in 0.498 s: the margin
//!   of the 0.5 s promise there is 2 ms.
//! - The lean turns the tray off its planned orientation while a
//!   correction is refused, by up to the tilt that carries the plan's
//!   acceleration (0.04 rad for the plywood block braking at its margin;
//!   [`TrackStatus::orientation_error`] includes it). It turns about the
//!   payload's centre of mass, so the tray's origin, whose path is judged,
//!   moves by about `phi x r` (1 mm per 0.02 rad for the block's 48 mm):
//!   an arm whose lag the tracker is not told of trails the reference on
//!   every speed-up and braking, and the tray leans into that without any
//!   bump (0.021-0.034 rad through 0.03 s): the blended corner runs 1.19
//!   mm off its path (0.70 mm level; told, 0.19 mm either way), the
//!   zigzag `--move 0,0.3 --via 0.15,0.15` 1.55 mm (0.86 mm), a re-target
//!   1.02-1.04 mm (0.73-0.80 mm), and bumps there, even of 0.002 rad,
//!   settle only when the lean ends (after 0.85-0.9 s on the corner).
//!   Give the tracker the lag ([`TrackerSettings::arm_lag`]). Over a new
//!   user's 12,096 bumped level runs (six moves, every joint, 0.002-0.05
//!   rad, lags 0-0.03 s told or not), above 0.85: 665 to 538; settling
//!   after 0.5 s: 939 to 698; 431 rose by 0.02 or more (514 fell).
//! - Re-timing changes the correction's course after a large bump: a
//!   +0.05 rad joint-2 bump at 1.1-1.2 s of the default move (a 20 mm
//!   step, 1 mm along the path) runs 19.5-19.7 mm off and settles in
//!   0.30-0.35 s through `simulate`'s default lag (0.16 s caught up).
//! - Turning the tray about the payload's centre of mass moves the tray's
//!   origin by `w_c x r`: a tall payload's correction uses more of the
//!   bound (the tall glass after a 0.05 rad joint-4 bump at 1.1 s through
//!   a told 0.02 s lag: 0.693, 0.420 about the origin). With the faster
//!   turn (3 rad/s^2, 1 before) some large bumps through a 0.03 s lag the
//!   tracker is not told of settled later until the tray leaned (a -0.05
//!   rad joint-4 bump at 0.7 s of the -0.2,0.2 move: 1.01 s, 0.31 s about
//!   the origin, 0.23 s leaned; +0.05 rad on joint 6 at 0.6 s of the
//!   blended corner: 0.78, 0.08 and 0.18 s; +0.02 rad on joint 6 at 1.7 s
//!   of the 0.3,0.2 move at 0.2 m/s: 0.60, 0.05 and 0.05 s).
//! - Leaning, the blended corner through an untold 0.02 s lag (448 bumped
//!   runs up to 0.05 rad) has 31 runs above 0.85 (40 level), but 8 of
//!   them rose by 0.013-0.068 (-0.02 rad on joint 4 at 1.2 s: 0.936 to
//!   0.992).
//! - A bump ahead along the path while the plan speeds up or brakes is
//!   not re-timed (the reference would then ask for more of the plan's
//!   acceleration than it has; one back is, [`RETIME_EASING_CHANGE`]): on
//!   the default move braking at its margin, 1 of 196 bumps at 1.1-1.7 s
//!   (0.005-0.02 rad, every joint, lag 0.02 s told) settles after 0.5 s
//!   (0.515 s; 4 level).
//! - Right after a bump, the joints' jerk limits can leave no admissible
//!   command for a tick or two. The filter then takes the last command continued
//!   at its rate towards the payload's point (`admitted: false` if that fails).
//! - A stack is judged quasi-statically, as the verifier judges it.
//! - A stop or re-target starts at the next tick: its `t` must be within a
//!   period before, or `max_time_step` after, the last measurement.
//! - Inside a blended corner, a stop keeps the motion's direction and drops
//!   the turning part of the reference acceleration at once.
//! - A new target off the current line of motion is refused (a blend from
//!   the current motion is not built); stop, then plan a new move.
//! - A tilting plan's stop is searched inside the tick that asks for it:
//!   0.27 ms on average over the default tilted move's stops, 0.77 ms at
//!   0.1 s (a 1.3 s warp, criterion `plan/a tilting plan's stop planned at
//!   0.1 s`); a loop whose tick must return sooner has to call
//!   [`Tracker::stop`] outside it. A level plan's stop takes 0.2 us.
//! - A tilting plan re-targets only from rest: while it moves the line's
//!   step in jerk spikes the tilt's angular acceleration, and the re-target
//!   is refused (stop, then re-target).

mod checks;
mod correction;
mod filter;
mod maneuver;
mod objects;
mod reference;
mod retime;
mod settings;
mod status;

use nalgebra::{Matrix3, Vector3, Vector6};
use waiter_kinematics::{orientation_error, Chain, ResolvedRate};
use waiter_stability::TrayMotion;

pub use correction::{CORRECTION_JOINT_SHARE, LEAN_LOOKAHEAD, LEAN_SAMPLES};
pub use filter::{
    FilterMode, Filtered, HOLD_LEVELLING, JOINT_BRAKING_ALIGNED, JOINT_BRAKING_EVERY,
    JOINT_BRAKING_FLOOR, POSITION_BRAKING_SHARE, VELOCITY_APPROACH,
};
pub use maneuver::{
    FITS_KINEMATICS_STRIDE, GLIDE_LONGEST, WARP_GROWTH, WARP_JOINT_SHARE, WARP_SHORTEST,
};
use reference::{RefState, Reference};
pub use retime::{
    RETIME_EASING_CHANGE, RETIME_JOINT_STEP, RETIME_LONGEST, RETIME_SPEED, RETIME_STEP,
    RETIME_VELOCITY_CHANGE,
};
pub use settings::{TrackerSettings, MIN_SINGULAR_VALUE};
pub use status::{
    Maneuver, TrackStatus, JOINTS_AT_SPEED, JOINTS_CANNOT_CORRECT, JOINT_LIMITED_TICKS,
    MEASUREMENT_REFUSED,
};

use crate::error::{Result, WaiterError};
use crate::plan::{resolved_rate, Plan};
use crate::robot::Robot;

pub use checks::{
    END_OVERSHOOT, PIVOT_TOLERANCE, PLAN_FRAME_TOLERANCE, REANCHOR_MEASUREMENTS, REANCHOR_TURN,
};

/// Within this distance of the end (m) after the reference has ended, a
/// tracker reports `done`.
pub const DONE_TOLERANCE: f64 = 1e-3;

/// A new target within this distance (m) of the current line of motion is
/// on it ([`Tracker::retarget`]).
pub const LINE_TOLERANCE: f64 = 1e-3;

/// The share of the deceleration the payload allows that the correction
/// plans to brake with (the rest absorbs the arm's lag, and the braking
/// the plan itself and a bump's tilt take later). At 0.5 a bump that set
/// the tray back while the plan braked was caught up faster than the
/// payload could then brake: the default move bumped by -0.02 rad at 1.2 s
/// ran up to 14 mm past its end, back there only after 0.85-1.09 s (15 of
/// the 252 cases of tests/disturbances.rs; now 6, 0.81-0.86 s).
pub const CORRECTION_BRAKING_SHARE: f64 = 0.25;

/// The share of each joint's velocity, acceleration and jerk limits the
/// tracker's commands are held to.
pub const RATE_LIMIT_SHARE: f64 = 0.95;

/// A probe acceleration (m/s^2) far beyond any payload's limit: the limit
/// along a direction is `PROBE * level_step(0, PROBE u)`.
const PROBE: f64 = 1e3;

/// Follows a [`Plan`]'s tray path from measured joint positions.
///
/// ```
/// use waiter::plan::{plan, PlanRequest, PlanSettings};
/// use waiter::robot::Robot;
/// use waiter::track::{Tracker, TrackerSettings};
/// let robot = Robot::panda()?;
/// let planned = plan(&robot, &PlanRequest::paper_default()?, &PlanSettings::default())?;
/// let mut tracker = Tracker::new(&robot, &planned, TrackerSettings::default())?;
/// let mut q = planned.position(0).to_vec();
/// let mut dq = [0.0; 7];
/// for tick in 0..1000 {
///     let t = tick as f64 * planned.period;
///     if tick == 800 {
///         // stop from full speed, within the block's braking limit
///         let stop = tracker.stop(t)?;
///         assert!(stop.duration > 0.7 && stop.distance < 0.15);
///     }
///     tracker.step(t, &q, &mut dq)?; // q: measured; here an ideal arm
///     q.iter_mut().zip(&dq).for_each(|(q, v)| *q += v * planned.period);
/// }
/// # Ok::<(), waiter::error::WaiterError>(())
/// ```
#[derive(Clone, Debug)]
pub struct Tracker<'a> {
    chain: &'a Chain,
    plan: &'a Plan,
    rate: ResolvedRate,
    /// A second resolved rate, for replaying a re-target.
    probe: ResolvedRate,
    settings: TrackerSettings,
    level: Matrix3<f64>,
    rest: Vec<f64>,
    /// The last command and its rate (rad/s, rad/s^2), for the filter.
    last_command: Vec<f64>,
    last_rate: Vec<f64>,
    /// The last good measurement: its time, joints and tray orientation.
    last_time: Option<f64>,
    last_q: Vec<f64>,
    last_rotation: Matrix3<f64>,
    /// Scratch for the filter (hold, reference and segment commands) and
    /// the re-target replay.
    hold: Vec<f64>,
    anchor: Vec<f64>,
    /// Each carried object's axes (rows of `R in_tray`) and lever
    /// (`R offset`, base frame) at the orientation last placed.
    object_frames: Vec<[[f64; 3]; 3]>,
    object_levers: Vec<Vector3<f64>>,
    /// ... and its motion under the reference alone.
    object_base: Vec<TrayMotion>,
    /// The joints' braking capacity for the correction (m/s^2): along the
    /// direction, for how many ticks it has served, the capacity.
    joint_braking: (Vector3<f64>, usize, f64),
    scratch: Vec<f64>,
    delta: Vec<f64>,
    /// The arm's joint velocities over the coming period, as its lag
    /// reaches the commands ([`TrackerSettings::arm_lag`]).
    arm_velocity: Vec<f64>,
    /// Each joint's command bounds this tick (filter).
    command_bounds: Vec<(f64, f64)>,
    probe_q: Vec<f64>,
    /// The last measurement refused for a jump, its time and how many in a
    /// row agree with it.
    suspect_q: Vec<f64>,
    suspect: Option<(f64, usize)>,
    /// How far the commands lead the measured joints (rad).
    lead: Vec<f64>,
    /// Braking commands answered since the last good measurement, and the
    /// joints' motion under the commands since then (rad).
    braked: usize,
    braked_motion: Vec<f64>,
    /// The joints' last step beyond the commands (rad).
    unexplained: Vec<f64>,
    reference: Reference,
    /// The reference is a stop.
    stopping: bool,
    /// Ticks in a row the filter held the joints on their own, and in which
    /// a joint's command was at its speed limit's share.
    joint_limited: usize,
    at_speed_limit: usize,
    /// Why the tracker stopped the motion on its own, if it did.
    stopped_itself: Option<&'static str>,
    /// The position correction velocity `c` (m/s).
    correction: Vector3<f64>,
    /// Its rate of change (m/s^2).
    rate_of_correction: Vector3<f64>,
    /// The orientation correction `w_c` (rad/s).
    spin: Vector3<f64>,
    /// The point the corrections turn the tray about (tray frame, m): on a
    /// level plan the payload's centre of mass ([`objects::pivot`]).
    pivot: Vector3<f64>,
}

/// A re-target is replayed on the kinematics at this many periods a step.
pub const REPLAY_STRIDE: usize = 5;

/// The most the lead of the commands over the measured joints changes in
/// one measurement (rad): a lag moves it by about `a tau dt` (3e-4 rad at
/// 10 rad/s^2, 0.03 s, 1 ms); a bump's step is not a lag.
pub const LEAD_STEP: f64 = 1e-3;

/// The lead is forgotten over this time (s), so that it cannot drift.
pub const LEAD_MEMORY: f64 = 0.5;

/// A re-target's replay: the tray must stay within this distance (m) of
/// the new motion on the arm's kinematics, or the target is refused as out
/// of reach.
pub const REACH_TOLERANCE: f64 = 5e-3;

impl<'a> Tracker<'a> {
    /// A tracker of `plan` on `robot` (the robot it was planned for); a
    /// tilting plan's orientation reference is its planned tilt.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] for bad settings or a plan of
    /// another robot; kinematics errors.
    pub fn new(robot: &'a Robot, plan: &'a Plan, settings: TrackerSettings) -> Result<Self> {
        settings.validate()?;
        let chain = robot.working_chain();
        let n = chain.dof();
        if n != plan.dof() {
            return Err(WaiterError::InvalidArgument {
                name: "plan",
                value: format!("{} joints", plan.dof()),
                reason: format!("the robot has {n} joints"),
            });
        }
        let start = checks::trackable(chain, plan)?;
        checks::conditioned(chain, plan, &settings)?;
        let rest = plan.position(0).to_vec();
        let level = start.rotation;
        Ok(Self {
            chain,
            plan,
            rate: resolved_rate(chain, plan.redundancy, settings.resolved_rate)?,
            probe: resolved_rate(chain, plan.redundancy, settings.resolved_rate)?,
            settings,
            level,
            last_command: vec![0.0; n],
            last_rate: vec![0.0; n],
            last_time: None,
            last_q: rest.clone(),
            last_rotation: level,
            hold: vec![0.0; n],
            anchor: vec![0.0; n],
            object_frames: vec![[[0.0; 3]; 3]; plan.carried.len()],
            object_levers: vec![Vector3::zeros(); plan.carried.len()],
            joint_braking: (Vector3::zeros(), JOINT_BRAKING_EVERY, f64::INFINITY),
            object_base: vec![TrayMotion::level([0.0; 3], 0.0); plan.carried.len()],
            scratch: vec![0.0; n],
            delta: vec![0.0; n],
            command_bounds: vec![(0.0, 0.0); n],
            arm_velocity: vec![0.0; n],
            probe_q: vec![0.0; n],
            suspect_q: vec![0.0; n],
            suspect: None,
            lead: vec![0.0; n],
            braked: 0,
            braked_motion: vec![0.0; n],
            unexplained: vec![0.0; n],
            rest,
            reference: Reference::Plan { delay: 0.0 },
            stopping: false,
            joint_limited: 0,
            at_speed_limit: 0,
            stopped_itself: None,
            correction: Vector3::zeros(),
            rate_of_correction: Vector3::zeros(),
            spin: Vector3::zeros(),
            pivot: objects::pivot(plan),
        })
    }

    /// The path time at stream time `t` (s): the path starts at the second
    /// command and is stretched to whole ticks by the plan's time scale;
    /// while the plan is followed, less the delay bumps along the path
    /// have re-timed it by ([`Self::plan_delay`]).
    pub fn path_time(&self, t: f64) -> f64 {
        reference::path_time(self.plan, t - reference::plan_delay(&self.reference))
    }

    /// How far (s) the tracker runs the plan behind the stream's time: a
    /// bump's step along the path moves the plan's time to where the tray
    /// is ([`RETIME_STEP`]; negative: ahead). 0 once a stop or re-target has
    /// replaced the plan.
    pub fn plan_delay(&self) -> f64 {
        reference::plan_delay(&self.reference)
    }

    /// The reference tray position at stream time `t` (m, base frame): the
    /// plan's path, or the stop or re-target that replaced it (on a tilting
    /// plan, the tilted tray's origin).
    pub fn reference_position(&self, t: f64) -> Vector3<f64> {
        self.reference_at(t).position
    }

    /// The reference tray orientation at stream time `t` (base frame).
    pub fn reference_rotation(&self, t: f64) -> Matrix3<f64> {
        self.reference_at(t).rotation
    }

    /// The tracker's last command (rad/s): what a bridge sends again when
    /// it has nothing newer.
    pub fn last_command(&self) -> &[f64] {
        &self.last_command
    }

    /// Why the tracker stopped the motion on its own, if it did: the
    /// same as the last [`TrackStatus::stopped_itself`], and set by
    /// [`Self::brake`] too, which answers refused measurements.
    pub fn stopped_itself(&self) -> Option<&'static str> {
        self.stopped_itself
    }

    fn reference_at(&self, t: f64) -> RefState {
        reference::state_at(self.plan, &self.reference, &self.level, t)
    }

    /// The joint velocities to command at stream time `t` (s since the
    /// first command) for the measured joints `q` (rad), into `dq`: the
    /// reference's velocity plus the correction, through the safety
    /// filter. Allocation-free.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] for an implausible measurement (a
    /// time, joints out of range or far from the last, a first one not at
    /// the stream's start and the plan's first joints: nothing is changed;
    /// send [`Self::brake`]'s command) or slices of the wrong length;
    /// kinematics errors.
    pub fn step(&mut self, t: f64, q: &[f64], dq: &mut [f64]) -> Result<TrackStatus> {
        self.check_measurement(t, q)?;
        if dq.len() != q.len() {
            return Err(WaiterError::InvalidArgument {
                name: "dq",
                value: format!("{} numbers", dq.len()),
                reason: format!("the robot has {} joints", q.len()),
            });
        }
        // the kinematics once: the tip, the Jacobian (rate and filter)
        let tip = self.rate.linearize(self.chain, q)?.tip;
        // how far the commands lead the measured joints (the arm's lag):
        // the commands' integral less the measured motion, a bump's step
        // cut to LEAD_STEP, forgotten over LEAD_MEMORY
        if let Some(last) = self.last_time {
            let gap = t - last;
            let keep = (1.0 - gap / LEAD_MEMORY).max(0.0);
            // (with the arm's lag modelled, its modelled velocity is what
            // moved it: the commands lead that by design)
            let moved = if self.modelled_lag() > 0.0 {
                &self.arm_velocity
            } else {
                &self.last_command
            };
            // (and the joints' step beyond the commands and the braking
            // answers since the last measurement: a bump's)
            let since = gap - self.braked as f64 * self.plan.period;
            let mut largest = 0.0f64;
            for (i, ((lead, command), now)) in self.lead.iter_mut().zip(moved).zip(q).enumerate() {
                let before = self.last_q[i];
                let step = (command * gap - (now - before)).clamp(-LEAD_STEP, LEAD_STEP);
                *lead = (*lead + step) * keep;
                self.unexplained[i] = now - before - self.braked_motion[i] - command * since;
                largest = largest.max(self.unexplained[i].abs());
            }
            if largest > RETIME_JOINT_STEP {
                let step = self.rate.twist(&self.unexplained)?;
                self.retime(t, &Vector3::new(step[0], step[1], step[2]));
            }
        }
        // the orientation the commands are executed at: the measured one,
        // turned by the lead
        let turn = self.rate.twist(&self.lead)?;
        let executed = nalgebra::Rotation3::new(Vector3::new(turn[3], turn[4], turn[5]))
            .into_inner()
            * tip.rotation;
        self.last_q.copy_from_slice(q);
        self.last_time = Some(t);
        self.braked = 0;
        self.braked_motion.iter_mut().for_each(|m| *m = 0.0);
        self.last_rotation = executed;
        // (a tilting plan's arm that lags runs the reference late: compared
        // where the reference was, fed forward with where it is)
        let delay = self.reference_delay();
        let reference = self.reference_at(t - delay);
        let ahead = if delay > 0.0 {
            self.reference_at(t)
        } else {
            reference
        };
        let dt = self.plan.period;
        // (the error of the payload's centre of mass, which the corrections
        // turn the tray about: a tilt corrected about the tray's origin
        // accelerates it by `al x r`, which loads the payload)
        let lever = tip.rotation * self.pivot;
        let error = reference.position + reference.rotation * self.pivot - tip.translation - lever;
        let distance = error.norm();

        // the correction's target: proportional near the path, braking-aware
        // far from it
        // the reference's own motion at every object's place: the
        // correction is shaped within their balance around it (on a
        // tilting plan, around the tilted tray's)
        let no_shift = Vector3::zeros();
        self.place_reference(&reference);
        // (the vertical part and the horizontal part each braking-aware at
        // what the payload allows along it: a tray moved down brakes its way
        // back up against the effective gravity, one moved sideways against
        // the tipping limit; at the braking of their sum, the default move's
        // slowest bump settled in 0.40 s, 0.20 s so)
        let level = self.plan.tilt_reference.is_none();
        let mut wanted = Vector3::zeros();
        if distance > 0.0 {
            let towards = error / distance;
            // as hard as the joints can: the tray acceleration along the
            // error that takes the first joint to its share of its
            // acceleration limit (a correction the payload lets grow faster
            // than the arm can brake it overshoots)
            let joints = self.joint_braking(&towards, distance)?;
            // (a tilting plan's error as one: its tray is not level, and
            // parted so the fast tilted move through an untold 0.03 s lag
            // ran 132 mm off its path without a bump, 13 mm as one)
            let parts = if level {
                [
                    Vector3::new(error.x, error.y, 0.0),
                    Vector3::new(0.0, 0.0, error.z),
                ]
            } else {
                [error, Vector3::zeros()]
            };
            for part in parts {
                let size = part.norm();
                if size > 0.0 {
                    let along = part / size;
                    // as hard as the payload allows along it
                    let payload = PROBE * self.room(&no_shift, &(along * -PROBE));
                    let braking = payload.min(joints);
                    let speed = (self.settings.position_gain * size)
                        .min((2.0 * CORRECTION_BRAKING_SHARE * braking * size).sqrt());
                    wanted += along * speed;
                }
            }
        }
        // the correction's acceleration: towards what reaches `wanted`
        // without overshoot at the correction's jerk, changed by at most
        // that jerk, and kept inside the payload's balance with the
        // reference's acceleration (across the path first, then along it)
        let jerk = self.settings.max_correction_jerk;
        let gap = wanted - self.correction;
        let gap_norm = gap.norm();
        let rate_wanted = if gap_norm > 0.0 {
            gap * ((gap_norm / dt).min((2.0 * jerk * gap_norm).sqrt()) / gap_norm)
        } else {
            Vector3::zeros()
        };
        let mut change = rate_wanted - self.rate_of_correction;
        let most = jerk * dt;
        let n = change.norm();
        if n > most {
            change *= most / n;
        }
        let rate = self.rate_of_correction + change;
        let speed = reference.velocity.norm();
        // (on a level plan, the whole rate when the payload admits it:
        // split, a rate across a turning path has a part across its tangent
        // that the payload may refuse while the whole is well inside, and a
        // bump across the path before a blended corner, braked in it at a
        // quarter of the room, settled in 0.60-0.66 s)
        let admitted = if level && self.room(&no_shift, &rate) >= 1.0 {
            rate
        } else {
            let (across, along) = if speed > 0.0 {
                let tangent = reference.velocity / speed;
                let along = tangent * rate.dot(&tangent);
                (rate - along, along)
            } else {
                (rate, Vector3::zeros())
            };
            let w_across = self.room(&no_shift, &across);
            let across = across * w_across;
            // no faster along the path than across it: on a curving path an
            // along-the-tangent correction the payload admits while the
            // across one is held back is across the path a moment later (a
            // joint-1 bump leaving a corner ran 7.7 mm off to 22.7 mm)
            across + along * self.room(&across, &along).min(w_across)
        };
        // the lean: a level tray leaned into the correction the payload
        // refuses, and the correction admitted as the tray's tilt off its
        // reference lets it (the tilt `e` loads the payload as the
        // acceleration `g (e x z)` would; admitted radially, when that comes
        // nearer the correction's rate than the level tray's admission)
        let rotation = orientation_error(&reference.rotation, &tip.rotation);
        let refused = rate - admitted;
        let (admitted, lean) =
            if level && self.settings.lean_share > 0.0 && refused != Vector3::zeros() {
                let lean = self.lean(t - delay, &reference.acceleration, &refused);
                let tilt = rotation.cross(&Vector3::z()) * self.plan.balance.region().gravity();
                let leaned = rate * self.room(&Vector3::new(tilt.x, tilt.y, 0.0), &rate);
                if (leaned - rate).norm() < refused.norm() {
                    (leaned, lean)
                } else {
                    (admitted, lean)
                }
            } else {
                (admitted, Vector3::zeros())
            };
        let previous_correction = self.correction;
        self.correction += admitted * dt;

        let angle = rotation.norm();
        // (the tray turned to its reference leaned: `e + lean`, small angles)
        let rotation = rotation + lean;
        let turn = self.settings.turn_for(self.plan);
        let spin_wanted = approach_rate(&rotation, self.settings.orientation_gain, turn);
        let spin_change = spin_wanted - self.spin;
        let most = turn * dt;
        let n = spin_change.norm();
        self.spin += if n > most {
            spin_change * (most / n)
        } else {
            spin_change
        };

        // (an arm that lags by `arm_lag` is led by the reference's
        // acceleration times it: it then moves at the reference's velocity)
        // (none on a tilting plan: `ahead` leads it while the plan is
        // followed)
        let lag = self.modelled_lag();
        let lead = reference.acceleration * lag;
        let turn_lead = reference.angular_acceleration * lag;
        let (v, w) = (ahead.velocity + lead, ahead.angular_velocity + turn_lead);
        let twist = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
        // (the tray's origin moves so that the centre of mass does not turn
        // with the orientation correction: `c - w_c x r`)
        let (c, s) = (self.correction - self.spin.cross(&lever), self.spin);
        self.resolve(q, &twist, &Vector6::new(c.x, c.y, c.z, s.x, s.y, s.z), dq)?;
        let (filtered, emitted) = self.filter(
            &executed,
            Some((reference.acceleration, reference.angular_acceleration)),
            dq,
        )?;
        // the corrections are what was emitted (no wind-up while the filter
        // holds them back)
        self.spin =
            Vector3::new(emitted[3], emitted[4], emitted[5]) - ahead.angular_velocity - turn_lead;
        self.correction = Vector3::new(emitted[0], emitted[1], emitted[2]) - ahead.velocity - lead
            + self.spin.cross(&lever);
        self.rate_of_correction = (self.correction - previous_correction) / dt;
        // the joints cannot give what the correction asks: after
        // JOINT_LIMITED_TICKS of it, stop (the reference slows, which frees
        // the joints for the correction) rather than chase the path
        if filtered.mode == FilterMode::JointLimited {
            self.joint_limited += 1;
        } else {
            self.joint_limited = 0;
        }
        // (a tilting plan's, when a joint's command is held at its speed:
        // its reference runs within 90% of it)
        let stuck = if self.plan.tilt_reference.is_none() {
            self.joint_limited
        } else {
            self.at_speed_limit
        };
        if stuck >= JOINT_LIMITED_TICKS && !self.stopping {
            self.stop(t)?;
            self.stopped_itself = Some(if self.plan.tilt_reference.is_none() {
                JOINTS_CANNOT_CORRECT
            } else {
                JOINTS_AT_SPEED
            });
        }
        // (the status reports the tray's own point)
        let off = (reference.position - tip.translation).norm();
        Ok(TrackStatus {
            position_error: off,
            orientation_error: angle,
            done: reference.level.ended && off <= DONE_TOLERANCE,
            filter: filtered,
            stopped_itself: self.stopped_itself,
        })
    }
}

/// The rate that closes the error vector `error`: proportional at `gain`
/// near zero, and no faster than braking at `CORRECTION_BRAKING_SHARE` of
/// `accel` stops at it (the orientation correction's shape, and the hold
/// command's turn to level).
fn approach_rate(error: &Vector3<f64>, gain: f64, accel: f64) -> Vector3<f64> {
    let size = error.norm();
    if size > 0.0 {
        error * ((gain * size).min((2.0 * CORRECTION_BRAKING_SHARE * accel * size).sqrt()) / size)
    } else {
        Vector3::zeros()
    }
}

/// `t` (s) to the millisecond, for messages.
fn round_ms(t: f64) -> String {
    // (an absurd time short, not in its 300 digits)
    if t.abs() < 1e6 {
        format!("{:.3}", t)
    } else {
        crate::error::short(t)
    }
}

/// A time step `t` (s) to the microsecond, for messages (a step back by
/// half a period reads -0.0005, not -0.001).
fn round_us(t: f64) -> String {
    if t.abs() >= 1e6 {
        return crate::error::short(t);
    }
    let text = format!("{:.6}", t);
    let text = text.trim_end_matches('0').trim_end_matches('.');
    match text {
        "" | "-" | "-0" => "0".into(),
        _ => text.into(),
    }
}

fn check_time(t: f64) -> Result<()> {
    if t.is_finite() {
        Ok(())
    } else {
        Err(WaiterError::InvalidArgument {
            name: "t",
            value: crate::error::short(t),
            reason: "must be finite (s)".into(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::round_us;

    #[test]
    fn a_time_step_in_a_message_reads_to_the_microsecond() {
        // (a step back by half a period read -0.001 s at the millisecond)
        assert_eq!(round_us(-0.0005), "-0.0005");
        assert_eq!(round_us(0.001), "0.001");
        assert_eq!(round_us(0.1234567), "0.123457");
        assert_eq!(round_us(0.0), "0");
        assert_eq!(round_us(-1e-9), "0");
        assert_eq!(round_us(2.0), "2");
        assert!(round_us(1e300).len() < 20);
    }
}
