//! The per-tick safety filter: every command a [`Tracker`] emits is judged
//! as the robot will execute it before it leaves the tick.
//!
//! From the measured joints `q` and the previous command `dq_p`, a command
//! `dq` moves the tray with the twist `J(q) dq` and accelerates it by
//!
//! ```text
//! A(dq) = J(q) (dq - dq_p) / dt + dJ/dt(q, dq_p) dq_p      (linear; angular)
//! ```
//!
//! (the robot differentiates commands at the period; the velocity product
//! `dJ/dt dq_p` is the turning of the arm's own motion). `A` is judged by
//! the payload's 3D balance condition at the tray's measured orientation
//! with the rotation terms (`w`, `al`), as the verifier judges a plan, at
//! [`TrackerSettings::payload_bound`](super::TrackerSettings), and every
//! joint's velocity, acceleration and jerk by backward differences, and
//! its position by the distance it needs to brake, at
//! [`RATE_LIMIT_SHARE`](super::RATE_LIMIT_SHARE) of the limits.
//!
//! Three commands span what the filter may emit: the tracker's own
//! (path, correction), the *reference* command (`A` = the reference's
//! acceleration, from the measured state) and the *hold* command (`A` =
//! the acceleration the tray's measured tilt compensates, the load along
//! its normal; on a level tray `A = 0`, the tray keeps its velocity). Commands on the segment from the
//! reference to the tracker's are affine in `A` (the balance condition is
//! closed-form along it, [`BalanceCondition::step`]) and in every joint
//! quantity (an interval each). The filter emits the point of that segment
//! nearest the tracker's command that passes; when the reference itself
//! fails from the measured state (a bump turned the tray), the segment
//! from the hold command to the tracker's. When the joints refuse that
//! point (a bump makes the reference ask every joint for a step in its
//! rate), the point nearest it of the segment from the *continuation*, the
//! last command continued at its rate (no jerk), towards it.
//!
//! [`BalanceCondition::step`]: waiter_stability::BalanceCondition::step

use nalgebra::{Matrix3, Vector3, Vector6};
use serde::Serialize;

use super::{Tracker, RATE_LIMIT_SHARE};
use crate::error::{Result, WaiterError};

/// Which segment the filter took its command from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FilterMode {
    /// The tracker's command, or a point between it and the reference
    /// command (`scale` says where: 1 = the tracker's).
    Tracking,
    /// The reference command failed from the measured state: a point
    /// between the hold command (`scale` 0) and the tracker's (1).
    FromHold,
    /// Even holding the tray's velocity fails the payload: the hold
    /// command (the payload's bound is already exceeded by the tray's
    /// pose or rotation alone).
    Holding,
    /// The joint limits refused the payload's point of the segment: the
    /// segment's point nearest it within the joints, or the point nearest
    /// it from the continuation (the last command continued at its rate),
    /// whichever the payload admits (the lower tipping usage when neither
    /// does); each joint held within its limits on its own when no point
    /// keeps them all.
    JointLimited,
}

/// What the filter found for the command that left the tick.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Filtered {
    /// Where on its segment the command is (see [`FilterMode`]).
    pub scale: f64,
    /// The segment.
    pub mode: FilterMode,
    /// The predicted tipping usage of the command (1 = the static limit).
    pub tipping_usage: f64,
    /// The predicted sliding usage, when the friction is known.
    pub sliding_usage: Option<f64>,
    /// The largest joint velocity, acceleration or jerk usage of the
    /// command as the robot differentiates it (1 = a limit).
    pub joint_usage: f64,
    /// The command is within the payload's bound and the joints' share of
    /// their limits.
    pub admitted: bool,
}

/// Below this share of a joint's acceleration limit the filter brakes
/// towards a position limit: the velocity towards it is at most
/// `sqrt(2 a d)` at distance `d`.
pub const POSITION_BRAKING_SHARE: f64 = 0.5;

/// A tray deceleration (m/s^2) every arm the tracker drives gives along any
/// direction (the Panda's joints give about ten times it): a correction
/// whose proportional speed needs no more braking than this does not ask
/// the joints for theirs.
pub const JOINT_BRAKING_FLOOR: f64 = 1.0;

/// The joints' braking capacity along the correction's direction serves
/// this many ticks ...
pub const JOINT_BRAKING_EVERY: usize = 8;
/// ... while the direction stays within `acos` of this (about 8 degrees).
pub const JOINT_BRAKING_ALIGNED: f64 = 0.99;

/// Beyond this share of its speed limit a joint's command approaches the
/// limit no faster than its jerk limit can bring the rate to zero at it.
pub const VELOCITY_APPROACH: f64 = 0.5;

/// On a tilting plan the hold command turns the tray level at up to this
/// many times
/// [`TrackerSettings::hold_angular_acceleration`](super::TrackerSettings):
/// a tilted tray's hold accelerates along its tilt, so the tilt must go
/// quickly. At 1 rad/s^2 a tray turning away from level at 0.25 rad/s after
/// a tilting plan's end went on to 0.11 rad while the hold accelerated it
/// along that tilt, 263 mm off; and a tray bumped while a stop slowed it,
/// through an untold lag, still tilted to speed up, ended 60 mm from the
/// stop's end (135 mm levelled harder only when turning away from level).
/// The joints' bounds still hold its jerk. (Turned about the tray's
/// origin, 4 rad/s^2 on a level plan took the blended corner's bumps from
/// 0.825 to 0.858.)
pub const HOLD_LEVELLING: f64 = 2.0;

/// How the filter shrinks a closed-form step that its own angular velocity
/// puts a hair outside: by a millionth first (the edge moves by that
/// much), then ever more, to 0 in the end.
const SHRINK: [f64; 12] = [
    1.0 - 1e-9,
    1.0 - 1e-6,
    1.0 - 1e-4,
    0.99,
    0.9,
    0.5,
    0.5,
    0.5,
    0.5,
    0.5,
    0.5,
    0.0,
];

/// The velocity, acceleration and jerk a joint's commands are held to:
/// [`RATE_LIMIT_SHARE`] of its limits.
fn held_to(l: &waiter_kinematics::JointLimits) -> (f64, f64, f64) {
    (
        RATE_LIMIT_SHARE * l.velocity,
        RATE_LIMIT_SHARE * l.acceleration,
        RATE_LIMIT_SHARE * l.jerk,
    )
}

/// A lower and an upper bound on the segment parameter `s`.
#[derive(Clone, Copy, Debug)]
struct Interval {
    lo: f64,
    hi: f64,
}

impl Interval {
    /// Intersect with `{s : low <= alpha + beta s <= high}`.
    fn keep(&mut self, alpha: f64, beta: f64, low: f64, high: f64) {
        // (bounds that contradict each other keep nothing: a joint whose
        // jerk cannot turn its rate before its speed limit)
        if low > high || low.is_nan() || high.is_nan() {
            self.lo = f64::INFINITY;
            return;
        }
        if beta.abs() <= 1e-300 {
            if !(alpha >= low && alpha <= high) {
                self.lo = f64::INFINITY;
            }
            return;
        }
        let per = 1.0 / beta;
        let (a, b) = ((low - alpha) * per, (high - alpha) * per);
        self.lo = self.lo.max(a.min(b));
        self.hi = self.hi.min(a.max(b));
    }
}

#[allow(clippy::needless_range_loop)] // several buffers indexed together
impl Tracker<'_> {
    /// Filter the tracker's command `dq` (in place) at the measured tray
    /// orientation `rotation`, with the reference's tray acceleration
    /// `target` (linear, angular; `None`: braking, with the joints' motion
    /// continued as the reference). The Jacobian is the last
    /// linearisation's. Returns the
    /// verdict and the emitted command's tray twist. Allocation-free.
    pub(super) fn filter(
        &mut self,
        rotation: &Matrix3<f64>,
        target: Option<(Vector3<f64>, Vector3<f64>)>,
        dq: &mut [f64],
    ) -> Result<(Filtered, Vector6<f64>)> {
        let dt = self.plan.period;
        let n = dq.len();
        // the arm's velocity over the coming period: the last command
        // reached through the arm's lag
        let gain = self.lag_gain();
        if gain < 1.0 {
            for i in 0..n {
                let v = &mut self.arm_velocity[i];
                *v += gain * (self.last_command[i] - *v);
            }
        } else {
            self.arm_velocity.copy_from_slice(&self.last_command);
        }
        // (a command `c` changes the arm's velocity by `gain (c - v)`)
        let lead = dt / gain;
        let (before, bias) = self.rate.twist_and_velocity_product(&self.arm_velocity)?;
        self.place_objects(rotation);
        self.set_command_bounds();
        // the reference command: the reference's acceleration
        match target {
            Some((a, al)) => {
                let want = Vector6::new(a.x, a.y, a.z, al.x, al.y, al.z) - bias;
                self.rate.pseudo_inverse(&want, &mut self.scratch)?;
                for i in 0..n {
                    self.anchor[i] = self.arm_velocity[i] + lead * self.scratch[i];
                }
            }
            // (braking: the joints' motion continued, so that the braked
            // command is taken between it and rest, never past it)
            None => self.anchor.copy_from_slice(&self.arm_velocity),
        }
        let t_anchor = self.executed(&self.anchor, &before, gain)?;
        let t_command = self.executed(dq, &before, gain)?;
        // how far along from -> the command every object admits; `None`
        // when `from` itself puts one outside (closed-form at the start's
        // angular velocity)
        let along = |this: &Self, from: &Vector6<f64>| {
            this.admitted_along(from, &t_command, &before, &bias)
        };
        // the segment: from -> the command
        let (mode, t_from, s) = if let Some(s) = along(self, &t_anchor) {
            self.scratch.copy_from_slice(&self.anchor);
            (FilterMode::Tracking, t_anchor, s)
        } else if target.is_none() {
            // braking, where even the continued motion loses the payload:
            // brake (the hold command on a tray tilted that far accelerates
            // the arm, on into its joint limits)
            self.scratch.copy_from_slice(&self.anchor);
            (FilterMode::Tracking, t_anchor, 1.0)
        } else {
            // (from the hold command towards the tracker's own: its
            // corrections are what bring the tray back to where the
            // reference is admissible)
            self.hold_command(rotation, &bias)?;
            self.scratch.copy_from_slice(&self.hold);
            let t_hold = self.executed(&self.hold, &before, gain)?;
            match along(self, &t_hold) {
                Some(s) => (FilterMode::FromHold, t_hold, s),
                None => (FilterMode::Holding, t_hold, 0.0),
            }
        };
        for i in 0..n {
            self.delta[i] = if mode == FilterMode::Holding {
                0.0
            } else {
                dq[i] - self.scratch[i]
            };
        }
        // the angular velocity changes along the segment by one tick's
        // angular acceleration: below 1, checked at the point's own
        let mut s = s;
        for shrink in SHRINK {
            let twist = t_from + (t_command - t_from) * s;
            if s == 0.0 || s == 1.0 || self.admits(&twist, &before, &bias) {
                break;
            }
            s *= shrink;
        }
        // the joints: an interval of the segment each
        let allowed = self.joint_interval(&self.scratch, &self.delta);
        let mut mode = mode;
        if allowed.lo <= allowed.hi && s >= allowed.lo && s <= allowed.hi {
            for i in 0..n {
                dq[i] = self.scratch[i] + s * self.delta[i];
            }
        } else {
            mode = FilterMode::JointLimited;
            // (no hold command while braking)
            let hold = target.map(|_| rotation);
            self.joint_limited(s, allowed, hold, &t_from, &t_command, &before, &bias, dq)?;
        }
        // the verdict on what leaves (the twist is affine along the
        // segment: J dq for a joint-limited point only)
        let executed = if mode == FilterMode::JointLimited {
            self.executed(dq, &before, gain)?
        } else {
            t_from + (t_command - t_from) * s
        };
        let (tipping_usage, sliding_usage, payload_ok) = self.judge(&executed, &before, &bias);
        // (the command's own twist, which the lag reaches later)
        let emitted = if gain < 1.0 {
            self.rate.twist(dq)?
        } else {
            executed
        };
        let mut joint_usage = 0.0f64;
        let mut at_speed_limit = false;
        for (i, joint) in self.chain.joints().iter().enumerate() {
            let l = joint.limits;
            at_speed_limit |= dq[i].abs() >= RATE_LIMIT_SHARE * l.velocity * (1.0 - 1e-6);
            let rate = (dq[i] - self.last_command[i]) / dt;
            let jerk = (rate - self.last_rate[i]) / dt;
            joint_usage = joint_usage
                .max(dq[i].abs() / l.velocity)
                .max(rate.abs() / l.acceleration)
                .max(jerk.abs() / l.jerk);
            self.last_rate[i] = rate;
            self.last_command[i] = dq[i];
        }
        self.at_speed_limit = if at_speed_limit {
            self.at_speed_limit + 1
        } else {
            0
        };
        let filtered = Filtered {
            scale: s,
            mode,
            tipping_usage,
            sliding_usage,
            joint_usage,
            admitted: payload_ok && joint_usage <= RATE_LIMIT_SHARE * (1.0 + 1e-9),
        };
        Ok((filtered, emitted))
    }

    /// The tray deceleration (m/s^2) along the unit `towards` (base frame)
    /// that takes the first joint to [`RATE_LIMIT_SHARE`] of its
    /// acceleration limit (`J+ u`), for a correction `distance` (m) off:
    /// infinite while the proportional speed needs less braking than
    /// [`JOINT_BRAKING_FLOOR`] (the joints are not asked, which keeps a tick
    /// on the path within its time), else reused for
    /// [`JOINT_BRAKING_EVERY`] ticks along nearly the same direction (the
    /// capacity changes with the configuration, slowly).
    pub(super) fn joint_braking(&mut self, towards: &Vector3<f64>, distance: f64) -> Result<f64> {
        let gain = self.settings.position_gain;
        if distance * gain * gain <= 2.0 * super::CORRECTION_BRAKING_SHARE * JOINT_BRAKING_FLOOR {
            return Ok(f64::INFINITY);
        }
        let (along, age, capacity) = self.joint_braking;
        if age < JOINT_BRAKING_EVERY && along.dot(towards) >= JOINT_BRAKING_ALIGNED {
            self.joint_braking.1 += 1;
            return Ok(capacity);
        }
        self.rate.pseudo_inverse(
            &Vector6::new(towards.x, towards.y, towards.z, 0.0, 0.0, 0.0),
            &mut self.scratch,
        )?;
        let most = self
            .chain
            .joints()
            .iter()
            .zip(&self.scratch)
            .map(|(j, per)| RATE_LIMIT_SHARE * j.limits.acceleration / per.abs())
            .fold(f64::INFINITY, f64::min);
        self.joint_braking = (*towards, 1, most);
        Ok(most)
    }

    /// The arm's lag the filter models and the commands lead (s):
    /// [`TrackerSettings::arm_lag`] on a level plan when longer than a
    /// period, else none (a tilting plan delays its reference instead,
    /// [`Self::reference_delay`]).
    ///
    /// [`TrackerSettings::arm_lag`]: super::TrackerSettings::arm_lag
    pub(super) fn modelled_lag(&self) -> f64 {
        if self.settings.arm_lag > self.plan.period && self.plan.tilt_reference.is_none() {
            self.settings.arm_lag
        } else {
            0.0
        }
    }

    /// How far behind the reference a tilting plan's feedback compares the
    /// tray (s): [`TrackerSettings::arm_lag`] when longer than a period,
    /// else none (a level plan's commands lead the lag instead, by the
    /// reference's acceleration times it, and its filter models the lag;
    /// on a tilting plan that lead adds the lag times the snap to the
    /// commands' jerk, and the two lost its tilt). A first-order lag
    /// `tau` runs a smooth motion about `tau` late: fed forward the
    /// reference's velocity now, the arm is where the reference was `tau`
    /// ago, tilted as it was there; compared with now, the feedback chased
    /// the lag (at 0.03 s, 4.4 mm off the path and tipping 0.80, the open
    /// loop 2.5 mm and 0.42). While the plan is followed: a stop or a
    /// re-target starts from the reference now and is compared with it as
    /// it goes (delayed too, a tilting stop through a 0.02-0.03 s lag ran
    /// 17-73 mm off its path).
    ///
    /// [`TrackerSettings::arm_lag`]: super::TrackerSettings::arm_lag
    pub(super) fn reference_delay(&self) -> f64 {
        let following = matches!(
            self.reference,
            super::reference::Reference::Plan { .. } | super::reference::Reference::Glide { .. }
        );
        if self.settings.arm_lag > self.plan.period
            && self.plan.tilt_reference.is_some()
            && following
        {
            self.settings.arm_lag
        } else {
            0.0
        }
    }

    /// How much of the way from its velocity to its command the arm goes in
    /// a period: `dt / arm_lag`, at most 1 (the arm without lag).
    fn lag_gain(&self) -> f64 {
        let lag = self.modelled_lag();
        if lag > self.plan.period {
            self.plan.period / lag
        } else {
            1.0
        }
    }

    /// The tray twist the arm moves at over the period after command `dq`:
    /// `J dq` without lag, else `before + gain (J dq - before)` from the
    /// arm's twist `before`.
    fn executed(&self, dq: &[f64], before: &Vector6<f64>, gain: f64) -> Result<Vector6<f64>> {
        let commanded = self.rate.twist(dq)?;
        Ok(if gain < 1.0 {
            before + (commanded - before) * gain
        } else {
            commanded
        })
    }

    /// Each joint's command bounds for this tick into `self.command_bounds`:
    /// [`RATE_LIMIT_SHARE`] of its velocity, acceleration and jerk limits
    /// (backward differences from the last commands), and no faster towards
    /// a position limit than it can brake. All four bound the same number,
    /// the joint's command; they change only with the last command and the
    /// measurement, so once a tick serves every segment the filter tries.
    fn set_command_bounds(&mut self) {
        let dt = self.plan.period;
        for (i, joint) in self.chain.joints().iter().enumerate() {
            let l = joint.limits;
            let (v_max, a_max, j_max) = held_to(&l);
            let p = self.last_command[i];
            let ra = self.last_rate[i];
            // towards a position limit no faster than it can brake
            let brake = POSITION_BRAKING_SHARE * a_max;
            let q = self.last_q[i];
            let up = if l.upper.is_finite() {
                (2.0 * brake * (l.upper - q).max(0.0)).sqrt()
            } else {
                f64::INFINITY
            };
            let down = if l.lower.is_finite() {
                -(2.0 * brake * (q - l.lower).max(0.0)).sqrt()
            } else {
                f64::NEG_INFINITY
            };
            // rate (dq - p)/dt within a_max; jerk (rate - ra)/dt within j_max
            let mut low = (-v_max)
                .max(down)
                .max(p - a_max * dt)
                .max(p + (ra - j_max * dt) * dt);
            let mut high = v_max
                .min(up)
                .min(p + a_max * dt)
                .min(p + (ra + j_max * dt) * dt);
            // towards the speed limit no faster than the jerk can bring the
            // rate to zero there (a command held at it by the bound alone
            // turned its rate at once: twice the jerk limit)
            // (a step `x` of the command is a rate `x / dt` that the jerk
            // brings to zero over `x^2 / (2 j dt^2) + x / 2` more: within
            // the limit, `x <= (sqrt(9/4 + 2 D) - 3/2) j dt^2` for `D` the
            // room to the limit in units of `j dt^2`)
            if p.abs() > VELOCITY_APPROACH * v_max {
                let unit = j_max * dt * dt;
                let step = |room: f64| ((2.25 + 2.0 * room.max(0.0) / unit).sqrt() - 1.5) * unit;
                high = high.min(p + step(v_max - p));
                low = low.max(p - step(v_max + p));
            }
            self.command_bounds[i] = (low, high);
        }
    }

    /// The interval of `s` on the segment `x + s d` (commands) that keeps
    /// every joint within this tick's command bounds
    /// ([`Self::set_command_bounds`]).
    fn joint_interval(&self, x: &[f64], d: &[f64]) -> Interval {
        let mut allowed = Interval { lo: 0.0, hi: 1.0 };
        for ((x, d), (low, high)) in x.iter().zip(d).zip(&self.command_bounds) {
            allowed.keep(*x, *d, *low, *high);
        }
        allowed
    }

    /// The command (into `dq`) when the payload's point `s` of the segment
    /// `scratch + s delta` is outside the joints' interval `allowed`. Two
    /// candidates: the segment's point nearest `s` within `allowed` (when
    /// there is one), and the point nearest the payload's of the segment
    /// from the *continuation* (the last command continued at its rate:
    /// no jerk, so the joints admit it even when a bump has turned the
    /// tray and the reference asks for a step in every joint's rate)
    /// towards it. The first the payload admits, the continuation's
    /// otherwise, or the one of lower tipping usage; each joint on its own
    /// as the last resort. Allocation-free (`self.anchor` and `self.hold`
    /// are free by now).
    #[allow(clippy::too_many_arguments)]
    fn joint_limited(
        &mut self,
        s: f64,
        allowed: Interval,
        rotation: Option<&Matrix3<f64>>,
        t_from: &Vector6<f64>,
        t_command: &Vector6<f64>,
        before: &Vector6<f64>,
        bias: &Vector6<f64>,
        dq: &mut [f64],
    ) -> Result<()> {
        let dt = self.plan.period;
        let n = dq.len();
        let judge = |this: &Self, twist: &Vector6<f64>| {
            let (usage, _, admitted) = this.judge(twist, before, bias);
            (usage, admitted)
        };
        // the first candidate (into `dq`): the segment clamped into the
        // joints' interval, or each joint on its own
        let first = if allowed.lo <= allowed.hi {
            let c = s.clamp(allowed.lo, allowed.hi);
            for i in 0..n {
                dq[i] = self.scratch[i] + c * self.delta[i];
            }
            let (usage, admitted) = judge(self, &(t_from + (t_command - t_from) * c));
            if admitted {
                return Ok(());
            }
            usage
        } else {
            for i in 0..n {
                dq[i] = self.scratch[i] + s * self.delta[i];
            }
            self.clamp_joints(dq);
            judge(self, &self.executed(dq, before, self.lag_gain())?).0
        };
        // the second: from the continuation towards the payload's point
        for i in 0..n {
            self.anchor[i] = self.scratch[i] + s * self.delta[i];
            self.hold[i] = self.last_command[i] + dt * self.last_rate[i];
            self.delta[i] = self.anchor[i] - self.hold[i];
        }
        let along = self.joint_interval(&self.hold, &self.delta);
        if along.lo > along.hi {
            return Ok(());
        }
        let u = along.hi;
        for i in 0..n {
            self.scratch[i] = self.hold[i] + u * self.delta[i];
        }
        let executed = self.executed(&self.scratch, before, self.lag_gain())?;
        let (usage, admitted) = judge(self, &executed);
        if admitted || usage < first {
            dq.copy_from_slice(&self.scratch);
        }
        let Some(rotation) = rotation.filter(|_| !admitted) else {
            return Ok(());
        };
        let best = usage.min(first);
        // the third: from the continuation towards the hold command (the
        // payload's own best: the acceleration the measured tilt
        // compensates), as far as the joints admit; taken when it loads
        // the payload less (a bump that tilts the tray on a lagging arm:
        // the first two keep the tracker's command, which the tilt has
        // made the payload's worst)
        self.hold_command(rotation, bias)?;
        for i in 0..n {
            self.scratch[i] = self.last_command[i] + dt * self.last_rate[i];
            self.delta[i] = self.hold[i] - self.scratch[i];
        }
        let along = self.joint_interval(&self.scratch, &self.delta);
        if along.lo > along.hi {
            return Ok(());
        }
        for i in 0..n {
            self.anchor[i] = self.scratch[i] + along.hi * self.delta[i];
        }
        let executed = self.executed(&self.anchor, before, self.lag_gain())?;
        let (usage, admitted) = judge(self, &executed);
        if admitted || usage < best {
            dq.copy_from_slice(&self.anchor);
        }
        Ok(())
    }

    /// The hold command into `self.hold`: the tray acceleration its
    /// measured tilt compensates (the load along the tray normal; none on a
    /// level tray), from the last command, the tray turned level about the
    /// payload's centre of mass at
    /// [`TrackerSettings::hold_angular_acceleration`] (a hold that kept a
    /// tilting tray turning tilted it on, and compensated ever more: a
    /// tilting plan bumped 0.15 s before its end ran 0.49 m off).
    ///
    /// [`TrackerSettings::hold_angular_acceleration`]: super::TrackerSettings::hold_angular_acceleration
    fn hold_command(&mut self, rotation: &Matrix3<f64>, bias: &Vector6<f64>) -> Result<()> {
        let dt = self.plan.period;
        let n = self.hold.len();
        let normal = rotation.column(2);
        let g = self.plan.balance.region().gravity();
        let centre = if normal.z > 0.1 {
            Vector3::new(g * normal.x / normal.z, g * normal.y / normal.z, 0.0)
        } else {
            Vector3::zeros()
        };
        // (turning the tray level: at the orientation correction's gain,
        // braking-aware, within its angular acceleration)
        let turning = self.rate.twist(&self.arm_velocity)?;
        let w = Vector3::new(turning[3], turning[4], turning[5]);
        let axis = normal.cross(&Vector3::z());
        let (sin, cos) = (axis.norm(), normal.z);
        let tilt = if sin > 0.0 {
            axis * (sin.atan2(cos) / sin)
        } else {
            Vector3::zeros()
        };
        // (a tilting plan's tray: levelled harder)
        let most = if self.plan.tilt_reference.is_some() {
            self.settings.hold_angular_acceleration * HOLD_LEVELLING
        } else {
            self.settings.hold_angular_acceleration
        };
        let level = super::approach_rate(&tilt, self.settings.orientation_gain, most);
        let change = level - w;
        let al = if change.norm() <= most * dt {
            change / dt
        } else {
            change * (most / change.norm())
        };
        // (turned about the payload's centre of mass: the tray's origin
        // accelerates by `-al x r` so that the centre of mass does not)
        let origin = Vector3::new(centre.x, centre.y, 0.0) - al.cross(&(rotation * self.pivot));
        let want = Vector6::new(origin.x, origin.y, origin.z, al.x, al.y, al.z) - bias;
        self.rate.pseudo_inverse(&want, &mut self.scratch)?;
        let lead = dt / self.lag_gain();
        for i in 0..n {
            self.hold[i] = self.arm_velocity[i] + lead * self.scratch[i];
        }
        Ok(())
    }

    /// Hold each joint's command within this tick's bounds on its own (the
    /// filter's last resort; the tray's motion is then judged as it
    /// comes); a joint whose bounds contradict each other within
    /// [`RATE_LIMIT_SHARE`] of its jerk and acceleration limits first, then
    /// its velocity's.
    fn clamp_joints(&self, dq: &mut [f64]) {
        let dt = self.plan.period;
        for (i, joint) in self.chain.joints().iter().enumerate() {
            let (low, high) = self.command_bounds[i];
            if low <= high {
                dq[i] = dq[i].clamp(low, high);
                continue;
            }
            let l = joint.limits;
            let (v_max, a_max, j_max) = held_to(&l);
            let previous = self.last_command[i];
            let rate = ((dq[i] - previous) / dt)
                .clamp(
                    self.last_rate[i] - j_max * dt,
                    self.last_rate[i] + j_max * dt,
                )
                .clamp(-a_max, a_max);
            dq[i] = (previous + rate * dt).clamp(-v_max, v_max);
        }
    }

    /// The braking command, for a tick whose measurement cannot be used (a
    /// bad line, a time that jumps, joints out of range): from the last
    /// good measurement, every joint's velocity scaled down together so
    /// that the tray brakes at the payload's braking limit along its
    /// motion (the plan's margin), through the filter from the joints'
    /// motion continued (never faster: on a tray a bump tilted far, the
    /// command its tilt compensates drove the joints at 95% of their speed
    /// past their limits). The reference becomes a stop, so later ticks come to rest
    /// rather than catch up. At rest before any good measurement: zeros.
    /// Allocation-free.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] for a `dq` of the wrong length;
    /// kinematics errors (none for a tracker that has stepped).
    pub fn brake(&mut self, dq: &mut [f64]) -> Result<Filtered> {
        if dq.len() != self.last_command.len() {
            return Err(WaiterError::InvalidArgument {
                name: "dq",
                value: format!("{} numbers", dq.len()),
                reason: format!("the robot has {} joints", self.last_command.len()),
            });
        }
        let Some(last_time) = self.last_time else {
            dq.iter_mut().for_each(|v| *v = 0.0);
            return Ok(Filtered {
                scale: 0.0,
                mode: FilterMode::Holding,
                tipping_usage: 0.0,
                sliding_usage: None,
                joint_usage: 0.0,
                admitted: true,
            });
        };
        let dt = self.plan.period;
        // (the command the arm executed over the last period: where the
        // next measurement is expected)
        for (m, c) in self.braked_motion.iter_mut().zip(&self.last_command) {
            *m += c * dt;
        }
        // (the arm's velocity: the last command reached through the lag)
        let gain = self.lag_gain();
        if gain < 1.0 {
            for i in 0..dq.len() {
                dq[i] = self.arm_velocity[i] + gain * (self.last_command[i] - self.arm_velocity[i]);
            }
        } else {
            dq.copy_from_slice(&self.last_command);
        }
        let before = self.rate.twist(dq)?;
        let v = Vector3::new(before[0], before[1], before[2]);
        let speed = v.norm();
        let factor = if speed > 0.0 {
            let braking = self.limit_along(&(-v / speed), self.plan.margin);
            (1.0 - braking * dt / speed).max(0.0)
        } else {
            0.0
        };
        // (through the lag: the command that changes the arm's velocity by
        // as much in one period)
        let factor = if gain < 1.0 {
            1.0 + (factor - 1.0) / gain
        } else {
            factor
        };
        dq.iter_mut().for_each(|d| *d *= factor);
        let rotation = self.last_rotation;
        let (filtered, _) = self.filter(&rotation, None, dq)?;
        self.braked += 1;
        if !self.stopping {
            self.stop(last_time + self.braked as f64 * dt)?;
            self.stopped_itself = Some(super::MEASUREMENT_REFUSED);
        }
        Ok(filtered)
    }
}
