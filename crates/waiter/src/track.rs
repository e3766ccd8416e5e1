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
//! brake at `b`, half the deceleration the payload allows along `-e`. Its
//! rate moves towards what reaches `c*` by at most
//! [`TrackerSettings::max_correction_jerk`] per second, and is then drawn
//! back from the reference's acceleration until the commanded tray
//! acceleration `a_ref + dc/dt` is inside the balance condition at
//! [`TrackerSettings::payload_bound`] (the closed-form
//! [`BalanceCondition::level_step`](waiter_stability::BalanceCondition::level_step)),
//! the part across the path first, the part along it with what is left.
//! Because the admissible accelerations form a convex set, an arm that
//! reaches its commands through a lag (a weighted average of past
//! commands) moves the tray within it too. The orientation correction
//! `w_c` follows the same law at
//! [`TrackerSettings::max_angular_acceleration`]. Each joint's command is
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
//! # Limitations
//! - The correction's balance is judged for a level, non-rotating tray; the
//!   orientation correction is only rate-limited.
//! - Inside a blended corner, a stop keeps the motion's direction and drops
//!   the turning part of the reference acceleration at once.
//! - A new target off the current line of motion is refused (a blend from
//!   the current motion is not built); stop, then plan a new move.
//! - The tracker does not check joint limits: verify the plan, and keep
//!   corrections small.

use nalgebra::{Matrix3, Vector3, Vector6};
use waiter_kinematics::{orientation_error, Chain, ResolvedRate, ResolvedRateSettings};
use waiter_mintime::{LineState, StateLimits, StateTrajectory};

use crate::error::{Result, WaiterError};
use crate::plan::Plan;
use crate::robot::Robot;

/// Settings of a [`Tracker`]; plain data with documented defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerSettings {
    /// Tray position feedback gain `K_p` (1/s). Default 50: near the path an
    /// error decays by `exp(-50 t)`, to 1/e in 20 ms.
    pub position_gain: f64,
    /// Tray orientation feedback gain `K_o` (1/s). Default 50.
    pub orientation_gain: f64,
    /// The payload usage the commanded tray acceleration (reference plus
    /// correction) may reach, as a fraction of the static tipping and
    /// sliding limits. Default 0.8: the plan's own motion keeps its margin
    /// (0.7 by default), a correction may use the rest up to 0.8 (the lag
    /// and dropped cycles of a real arm add a few percent on top).
    pub payload_bound: f64,
    /// The largest angular acceleration of the orientation correction
    /// (rad/s^2). Default 1: a step of it in one tick asks the wrist for
    /// about 1,000 rad/s^3 of joint jerk, against the Panda's 7,500.
    pub max_angular_acceleration: f64,
    /// The largest jerk of the position correction (m/s^3). Default 50: a
    /// few hundred rad/s^3 of joint jerk on the Panda.
    pub max_correction_jerk: f64,
    /// The resolved rate's damping (the posture gain is 0, as in the plan).
    pub resolved_rate: ResolvedRateSettings,
}

impl Default for TrackerSettings {
    fn default() -> Self {
        Self {
            position_gain: 50.0,
            orientation_gain: 50.0,
            payload_bound: 0.8,
            max_angular_acceleration: 1.0,
            max_correction_jerk: 1000.0,
            resolved_rate: ResolvedRateSettings {
                posture_gain: 0.0,
                ..ResolvedRateSettings::default()
            },
        }
    }
}

impl TrackerSettings {
    /// Check every field.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] naming the setting.
    pub fn validate(&self) -> Result<()> {
        crate::error::positive("position_gain", self.position_gain)?;
        crate::error::positive("orientation_gain", self.orientation_gain)?;
        crate::error::positive("max_angular_acceleration", self.max_angular_acceleration)?;
        crate::error::positive("max_correction_jerk", self.max_correction_jerk)?;
        crate::error::positive("payload_bound", self.payload_bound)?;
        if self.payload_bound > 1.0 {
            return Err(WaiterError::InvalidArgument {
                name: "payload_bound",
                value: crate::error::short(self.payload_bound),
                reason: "must be at most 1 (the static tipping limit)".into(),
            });
        }
        self.resolved_rate.validate()?;
        Ok(())
    }
}

/// What one tick of a [`Tracker`] measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackStatus {
    /// Distance of the measured tray from the reference at this time (m).
    pub position_error: f64,
    /// Angle of the measured tray from the reference orientation (rad).
    pub orientation_error: f64,
    /// The reference has ended (the plan, a stop or a re-target) and the
    /// tray is within [`DONE_TOLERANCE`] of its end.
    pub done: bool,
}

/// What [`Tracker::stop`] or [`Tracker::retarget`] planned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Maneuver {
    /// Stream time it starts at (s).
    pub start_time: f64,
    /// Its duration (s).
    pub duration: f64,
    /// Distance from the reference's position when it started to where it
    /// comes to rest (m).
    pub distance: f64,
    /// The acceleration limits along the line of motion it used:
    /// (speed-up, braking), m/s^2.
    pub limits: (f64, f64),
}

/// The reference a tracker follows. (Held inline, not boxed: a stop is
/// planned inside a control tick, which must not allocate.)
#[derive(Clone, Copy, Debug)]
#[allow(clippy::large_enum_variant)]
enum Reference {
    /// The plan's tray path.
    Plan,
    /// A jerk-limited motion along a line (a stop or a re-target).
    Line {
        origin: Vector3<f64>,
        direction: Vector3<f64>,
        start_time: f64,
        profile: StateTrajectory,
    },
}

/// The reference's position, velocity and acceleration at one time.
#[derive(Clone, Copy, Debug)]
struct RefState {
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    acceleration: Vector3<f64>,
    ended: bool,
}

/// Within this distance of the end (m) after the reference has ended, a
/// tracker reports `done`.
pub const DONE_TOLERANCE: f64 = 1e-3;

/// A new target within this distance (m) of the current line of motion is
/// on it ([`Tracker::retarget`]).
pub const LINE_TOLERANCE: f64 = 1e-3;

/// The share of the deceleration the payload allows that the correction
/// plans to brake with (the rest absorbs the arm's lag).
pub const CORRECTION_BRAKING_SHARE: f64 = 0.5;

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
    settings: TrackerSettings,
    level: Matrix3<f64>,
    rest: Vec<f64>,
    /// The last command and its rate (rad/s, rad/s^2), for the limiter.
    last_command: Vec<f64>,
    last_rate: Vec<f64>,
    reference: Reference,
    /// The position correction velocity `c` (m/s).
    correction: Vector3<f64>,
    /// Its rate of change (m/s^2).
    rate_of_correction: Vector3<f64>,
    /// The orientation correction `w_c` (rad/s).
    spin: Vector3<f64>,
}

impl<'a> Tracker<'a> {
    /// A tracker of `plan` on `robot` (the robot it was planned for).
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] for bad settings, a plan of
    /// another robot or a tilting plan; kinematics errors.
    pub fn new(robot: &'a Robot, plan: &'a Plan, settings: TrackerSettings) -> Result<Self> {
        settings.validate()?;
        let chain = robot.working_chain();
        if chain.dof() != plan.dof() {
            return Err(WaiterError::InvalidArgument {
                name: "plan",
                value: format!("{} joints", plan.dof()),
                reason: format!("the robot has {} joints", chain.dof()),
            });
        }
        if plan.tilt_reference.is_some() {
            // the correction, stop and re-target judge a level tray
            return Err(WaiterError::InvalidArgument {
                name: "plan",
                value: "a tilting plan".into(),
                reason: "the tracker follows level-tray plans; stream a tilting plan as \
                         planned (its commands are verified whole)"
                    .into(),
            });
        }
        let rest = plan.position(0).to_vec();
        let level = chain.tip_frame(&rest)?.rotation;
        Ok(Self {
            chain,
            plan,
            rate: ResolvedRate::new(chain, settings.resolved_rate)?,
            settings,
            level,
            last_command: vec![0.0; chain.dof()],
            last_rate: vec![0.0; chain.dof()],
            rest,
            reference: Reference::Plan,
            correction: Vector3::zeros(),
            rate_of_correction: Vector3::zeros(),
            spin: Vector3::zeros(),
        })
    }

    /// The path time at stream time `t` (s): the path starts at the second
    /// command and is stretched to whole ticks by the plan's time scale.
    pub fn path_time(&self, t: f64) -> f64 {
        ((t - self.plan.period) * self.plan.time_scale).clamp(0.0, self.plan.path.duration())
    }

    /// The reference tray position at stream time `t` (m, base frame): the
    /// plan's path, or the stop or re-target that replaced it.
    pub fn reference_position(&self, t: f64) -> Vector3<f64> {
        self.reference_at(t).position
    }

    fn reference_at(&self, t: f64) -> RefState {
        match self.reference {
            Reference::Plan => {
                let path = &self.plan.path;
                let tau = self.path_time(t);
                let state = path.state_at(tau);
                // the path's motion in stream time; at rest before and after
                let moving = t > self.plan.period && tau < path.duration();
                let k = self.plan.time_scale;
                RefState {
                    position: state.position,
                    velocity: if moving {
                        state.velocity * k
                    } else {
                        Vector3::zeros()
                    },
                    acceleration: if moving {
                        state.acceleration * (k * k)
                    } else {
                        Vector3::zeros()
                    },
                    ended: tau >= path.duration(),
                }
            }
            Reference::Line {
                origin,
                direction,
                start_time,
                profile,
            } => {
                let local = t - start_time;
                let [s, v, a, _] = profile.state_at(local);
                RefState {
                    position: origin + direction * s,
                    velocity: direction * v,
                    acceleration: direction * a,
                    ended: local >= profile.duration(),
                }
            }
        }
    }

    /// The largest level-tray acceleration along the unit `u` (base frame)
    /// the payload tolerates at usage `bound` (m/s^2).
    fn limit_along(&self, u: &Vector3<f64>, bound: f64) -> f64 {
        let p = self.plan.base_to_payload * u * PROBE;
        PROBE
            * self
                .plan
                .balance
                .level_step([0.0; 3], [p.x, p.y, p.z], bound)
    }

    /// The joint velocities to command at stream time `t` (s since the
    /// first command) for the measured joints `q` (rad), into `dq`.
    /// Allocation-free.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] for a non-finite time or slices of
    /// the wrong length; kinematics errors for non-finite joints.
    pub fn step(&mut self, t: f64, q: &[f64], dq: &mut [f64]) -> Result<TrackStatus> {
        check_time(t)?;
        // the kinematics once: the tip for the feedback, the Jacobian for
        // the resolved rate
        let tip = self.rate.linearize(self.chain, q)?.tip;
        let reference = self.reference_at(t);
        let dt = self.plan.period;
        let error = reference.position - tip.translation;
        let distance = error.norm();

        // the correction's target: proportional near the path, braking-aware
        // far from it
        let r = self.plan.base_to_payload;
        let bound = self.settings.payload_bound;
        let a_ref = r * reference.acceleration;
        let wanted = if distance > 0.0 {
            let towards = error / distance;
            let back = r * towards * -PROBE;
            let braking = PROBE * level_step(&self.plan.balance, a_ref, back, bound);
            let speed = (self.settings.position_gain * distance)
                .min((2.0 * CORRECTION_BRAKING_SHARE * braking * distance).sqrt());
            towards * speed
        } else {
            Vector3::zeros()
        };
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
        // the rate moves towards that by at most the jerk per tick, then is
        // drawn back from the reference's acceleration (inside the
        // admissible set) until their sum is admissible: the part across
        // the path first, the part along it with what is left
        let mut change = rate_wanted - self.rate_of_correction;
        let most = jerk * dt;
        let n = change.norm();
        if n > most {
            change *= most / n;
        }
        let rate = self.rate_of_correction + change;
        let speed = reference.velocity.norm();
        let (across, along) = if speed > 0.0 {
            let tangent = reference.velocity / speed;
            let along = tangent * rate.dot(&tangent);
            (rate - along, along)
        } else {
            (rate, Vector3::zeros())
        };
        let across = across * level_step(&self.plan.balance, a_ref, r * across, bound);
        let along = along * level_step(&self.plan.balance, a_ref + r * across, r * along, bound);
        self.rate_of_correction = across + along;
        self.correction += self.rate_of_correction * dt;

        let rotation = orientation_error(&self.level, &tip.rotation);
        let angle = rotation.norm();
        let turn = self.settings.max_angular_acceleration;
        let spin_wanted = if angle > 0.0 {
            rotation
                * ((self.settings.orientation_gain * angle)
                    .min((2.0 * CORRECTION_BRAKING_SHARE * turn * angle).sqrt())
                    / angle)
        } else {
            Vector3::zeros()
        };
        let spin_change = spin_wanted - self.spin;
        let most = turn * dt;
        let n = spin_change.norm();
        self.spin += if n > most {
            spin_change * (most / n)
        } else {
            spin_change
        };

        let linear = reference.velocity + self.correction;
        let twist = Vector6::new(
            linear.x,
            linear.y,
            linear.z,
            self.spin.x,
            self.spin.y,
            self.spin.z,
        );
        self.rate.solve(q, &twist, &self.rest, dq)?;
        self.limit_rate(dq);
        Ok(TrackStatus {
            position_error: distance,
            orientation_error: rotation.norm(),
            done: reference.ended && distance <= DONE_TOLERANCE,
        })
    }

    /// Keep each joint's command within [`RATE_LIMIT_SHARE`] of its
    /// velocity, acceleration and jerk limits as the robot differentiates
    /// commands (backward differences at the period): a measured jump (a
    /// bump, a dropped cycle) would otherwise ask for a step.
    fn limit_rate(&mut self, dq: &mut [f64]) {
        let dt = self.plan.period;
        for (i, joint) in self.chain.joints().iter().enumerate() {
            let l = joint.limits;
            let (v_max, a_max, j_max) = (
                RATE_LIMIT_SHARE * l.velocity,
                RATE_LIMIT_SHARE * l.acceleration,
                RATE_LIMIT_SHARE * l.jerk,
            );
            let previous = self.last_command[i];
            let rate = ((dq[i] - previous) / dt)
                .clamp(
                    self.last_rate[i] - j_max * dt,
                    self.last_rate[i] + j_max * dt,
                )
                .clamp(-a_max, a_max);
            let v = (previous + rate * dt).clamp(-v_max, v_max);
            self.last_rate[i] = (v - previous) / dt;
            self.last_command[i] = v;
            dq[i] = v;
        }
    }

    /// Stop at stream time `t`: from the reference's state there (moving
    /// and accelerating), the time-optimal jerk-limited stop along its
    /// direction of motion, within the payload's limits along it at the
    /// plan's margin and the plan's jerk cap. Closed-form, allocation-free;
    /// later ticks follow it and then hold its end.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] for a non-finite time.
    pub fn stop(&mut self, t: f64) -> Result<Maneuver> {
        check_time(t)?;
        let now = self.reference_at(t);
        let speed = now.velocity.norm();
        let direction = if speed > 0.0 {
            now.velocity / speed
        } else if now.acceleration.norm() > 0.0 {
            now.acceleration.normalize()
        } else {
            Vector3::x()
        };
        let start = LineState {
            position: 0.0,
            velocity: speed,
            acceleration: now.acceleration.dot(&direction),
        };
        let (limits, used) = self.line_limits(&direction, &start);
        let profile = waiter_mintime::stop(start, &limits).map_err(planner)?;
        Ok(self.follow(t, now.position, direction, profile, used))
    }

    /// Re-target at stream time `t` to rest at `target` (m, base frame):
    /// from the reference's state there, the time-optimal jerk-limited move
    /// along the current line of motion (extend, shorten or reverse), within
    /// the payload's limits along it at the plan's margin and the plan's
    /// speed and jerk caps. At rest, any target defines the line.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] for a non-finite time or target, or
    /// a target more than [`LINE_TOLERANCE`] off the line of motion.
    pub fn retarget(&mut self, t: f64, target: [f64; 3]) -> Result<Maneuver> {
        check_time(t)?;
        if target.iter().any(|x| !x.is_finite() || x.abs() > 1e3) {
            return Err(WaiterError::InvalidArgument {
                name: "target",
                value: format!("{target:?}"),
                reason: "must be finite and within 1 km (m)".into(),
            });
        }
        let target = Vector3::from(target);
        let now = self.reference_at(t);
        let offset = target - now.position;
        let speed = now.velocity.norm();
        let direction = if speed > 0.0 {
            now.velocity / speed
        } else if offset.norm() > 0.0 {
            offset.normalize()
        } else {
            Vector3::x()
        };
        let distance = offset.dot(&direction);
        let off_line = (offset - direction * distance).norm();
        if off_line > LINE_TOLERANCE {
            return Err(WaiterError::InvalidArgument {
                name: "target",
                value: format!("{:.1} mm off the line of motion", off_line * 1e3),
                reason: format!(
                    "a re-target must lie on the current line within {} mm: stop, then plan a new move",
                    LINE_TOLERANCE * 1e3
                ),
            });
        }
        let start = LineState {
            position: 0.0,
            velocity: speed,
            acceleration: now.acceleration.dot(&direction),
        };
        let (limits, used) = self.line_limits(&direction, &start);
        let profile = waiter_mintime::to_rest(start, distance, &limits).map_err(planner)?;
        Ok(self.follow(t, now.position, direction, profile, used))
    }

    /// The limits of a line maneuver along `u` from `start`: the payload's
    /// at the plan's margin (never below the start's own acceleration), the
    /// plan's caps (never below the start's speed).
    fn line_limits(&self, u: &Vector3<f64>, start: &LineState) -> (StateLimits, (f64, f64)) {
        let speed_up = self.limit_along(u, self.plan.margin);
        let braking = self.limit_along(&-u, self.plan.margin);
        let jerk = self.plan.jerk_cap;
        let a = start.acceleration;
        let settles = start.velocity + a * a.abs() / (2.0 * jerk);
        let velocity = self
            .plan
            .velocity_cap
            .max(settles.abs())
            .max(start.velocity.abs());
        (
            StateLimits {
                max_velocity: velocity,
                min_velocity: -velocity,
                max_acceleration: speed_up.max(a),
                min_acceleration: -braking.max(-a),
                jerk,
            },
            (speed_up, braking),
        )
    }

    fn follow(
        &mut self,
        t: f64,
        origin: Vector3<f64>,
        direction: Vector3<f64>,
        profile: StateTrajectory,
        limits: (f64, f64),
    ) -> Maneuver {
        self.reference = Reference::Line {
            origin,
            direction,
            start_time: t,
            profile,
        };
        Maneuver {
            start_time: t,
            duration: profile.duration(),
            distance: profile.end().position.abs(),
            limits,
        }
    }
}

/// `BalanceCondition::level_step` on nalgebra vectors (payload frame).
fn level_step(
    balance: &waiter_stability::BalanceCondition,
    base: Vector3<f64>,
    step: Vector3<f64>,
    bound: f64,
) -> f64 {
    balance.level_step([base.x, base.y, base.z], [step.x, step.y, step.z], bound)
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

fn planner(e: waiter_mintime::MintimeError) -> WaiterError {
    WaiterError::from(e)
}
