//! The settings of a [`Tracker`](super::Tracker).

use waiter_kinematics::ResolvedRateSettings;

use crate::error::{Result, WaiterError};

/// Settings of a [`Tracker`](super::Tracker); plain data with documented defaults.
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
    /// The largest angular acceleration of the orientation correction on a
    /// level plan (rad/s^2), which turns the tray about the payload's
    /// centre of mass (the tray's origin then moves, the centre of mass does
    /// not). Default 3: a step of it in one tick asks the wrist for about
    /// 3,000 rad/s^3 of joint jerk, against the Panda's 7,500. (At 1,
    /// turned about the tray's origin, a 0.02 rad tilt in a blended corner
    /// took up to 1.0 s to correct; at 5, through a 0.01 s lag, the block
    /// reached 0.92.)
    pub max_angular_acceleration: f64,
    /// The same on a tilting plan (rad/s^2), about the tray's origin.
    /// Default 1: its orientation reference turns all the time, and an arm
    /// that lags it (the lag not given, [`Self::arm_lag`]) shows the
    /// tracker an orientation error at every tick; corrected at 3 rad/s^2,
    /// the default tilted move through an untold 0.03 s lag reached 0.85
    /// without a bump, against 0.65.
    pub tilting_angular_acceleration: f64,
    /// The largest angular acceleration (rad/s^2) of the hold command's
    /// turn to level (the filter's fallback when a bump left even the
    /// reference inadmissible), about the payload's centre of mass on a
    /// level plan; a tilting plan's hold turns at [`super::HOLD_LEVELLING`]
    /// times it, about the tray's origin (4 rad/s^2, as before). Default 2 (at 3 the default move through a 0.03 s lag
    /// reached 0.874 after a bump, against 0.859).
    pub hold_angular_acceleration: f64,
    /// How far the tray leans into a position correction the payload
    /// refuses on a level plan, as a share of the tilt that carries the
    /// reference's own acceleration along it (a tilting plan's tray is not
    /// leaned). A level tray braking at its margin has only the room
    /// between the margin and [`Self::payload_bound`] for a correction that
    /// brakes harder; tilted back by `phi`, gravity carries `g phi` of the
    /// braking. The tray's normal turns towards the refused part of the
    /// correction's acceleration, by at most the tilt whose gravity carries
    /// it, and by at most `lean_share` times the tilt that carries the
    /// reference's acceleration along it over the next
    /// [`super::LEAN_LOOKAHEAD`] (plus what the orientation correction
    /// turns back in that time), so that the lean is gone when the plan's
    /// acceleration is. Default 1; 0 keeps the tray level (the blended
    /// corner bumped by +0.02 rad on joint 2 at 0.8 s ran 4.9 mm past its
    /// first leg and settled after 0.83 s; leaned, in 0.498 s).
    pub lean_share: f64,
    /// The largest jerk of the position correction (m/s^3). Default 1000:
    /// its acceleration may change by 1 m/s^2 in a tick, so a bump is
    /// countered from the first; the safety filter then holds the
    /// commands within [`super::RATE_LIMIT_SHARE`] of every joint's jerk
    /// limit, and the tray within the payload bound.
    pub max_correction_jerk: f64,
    /// The resolved rate's damping (the posture gain is 0, as in the plan).
    pub resolved_rate: ResolvedRateSettings,
    /// The longest time between two measurements (s) before a measurement
    /// is refused as implausible. Default 0.1 (100 periods at 1 kHz); a
    /// measurement less than half a period after the last is refused too.
    pub max_time_step: f64,
    /// How far a measured joint may be outside its position limits (rad or
    /// m) before the measurement is refused. Default 0.01.
    pub joint_tolerance: f64,
    /// How far a measured joint may be from where the last measurement and
    /// the commands since put it (rad or m) before the measurement is
    /// refused. Default 0.1: five times the largest bump the tracker is
    /// tested against. A jump the next measurements confirm (each within
    /// this of the one before, [`super::REANCHOR_MEASUREMENTS`] in a row) that
    /// leaves the tray within [`super::REANCHOR_TURN`] of its orientation is taken
    /// as the arm's: the tracker, braking since the first, brings the tray
    /// to rest from there.
    pub max_joint_jump: f64,
    /// The arm's velocity response (s): each joint reaches its command
    /// through a first-order lag of this time constant after one period,
    /// `v <- v + (c - v) dt / arm_lag`. Default 0: an arm without lag, the
    /// commands judged as the robot differentiates them. With the lag of
    /// the arm driven, the filter judges the tray the lagging arm moves,
    /// and the commands lead the lag (a change of the arm's velocity by
    /// `d` is commanded as `d arm_lag / dt`; the joints' limits hold the
    /// commands themselves). A lag longer than the arm's makes the commands
    /// lead too far: the tray's acceleration changes by up to
    /// `arm_lag / lag` of what the filter judged (a 0.02 s model of an arm
    /// without lag tipped the default plan's block to 1.11 after a 0.02 rad
    /// bump): measure it, and when in doubt model less. On a tilting plan
    /// the lag is not led (that lead adds the lag times the snap to the
    /// commands' jerk): while the plan is followed the feedback compares
    /// the tray with the reference `arm_lag` earlier, where the lagging
    /// arm is, fed forward with the reference now. From 0 to 1 s; at or
    /// below one period the arm reaches a command within the period, so
    /// the tracker models no lag.
    pub arm_lag: f64,
    /// The smallest singular value of the arm's Jacobian (m/rad; 0 at a
    /// singularity) a tracked plan, and the end of a re-target, may come
    /// to ([`Tracker::new`](super::Tracker::new) refuses the plan, a
    /// re-target is refused). Default [`MIN_SINGULAR_VALUE`].
    pub min_singular_value: f64,
}

/// The default [`TrackerSettings::min_singular_value`]: 0.04. Near the
/// stretched elbow a bump cannot be corrected: the pseudo-inverse turns a
/// small tray error into large joint speeds. On fitted outward moves
/// bumped (0.01-0.02 rad, every joint, both signs) 0.1-0.3 s before their
/// end, the worst tipping usage was 1.12 for a plan at 0.098 (0.35 m),
/// 1.07 at 0.047 (0.39 m), 1.68 at 0.035 (0.395 m) and 25 at 0.016 (0.4 m,
/// the arm passed the stretched elbow); the default move keeps 0.149. The
/// 0.39 m move, bumped mid-way, still ran 14 mm past its end, through the
/// elbow, and lost the block: the value is required
/// [`END_OVERSHOOT`](super::END_OVERSHOOT) past the end too (0.37 m is
/// tracked, 0.38 m refused).
pub const MIN_SINGULAR_VALUE: f64 = 0.04;

impl Default for TrackerSettings {
    fn default() -> Self {
        Self {
            position_gain: 50.0,
            orientation_gain: 50.0,
            payload_bound: 0.8,
            max_angular_acceleration: 3.0,
            tilting_angular_acceleration: 1.0,
            hold_angular_acceleration: 2.0,
            lean_share: 1.0,
            max_correction_jerk: 1000.0,
            resolved_rate: ResolvedRateSettings {
                posture_gain: 0.0,
                ..ResolvedRateSettings::default()
            },
            max_time_step: 0.1,
            joint_tolerance: 0.01,
            max_joint_jump: 0.1,
            arm_lag: 0.0,
            min_singular_value: MIN_SINGULAR_VALUE,
        }
    }
}

impl TrackerSettings {
    /// The orientation correction's largest angular acceleration (rad/s^2)
    /// on `plan`: [`Self::tilting_angular_acceleration`] on a tilting plan,
    /// else [`Self::max_angular_acceleration`].
    pub fn turn_for(&self, plan: &crate::plan::Plan) -> f64 {
        if plan.tilt_reference.is_some() {
            self.tilting_angular_acceleration
        } else {
            self.max_angular_acceleration
        }
    }

    /// Check every field.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] naming the setting.
    pub fn validate(&self) -> Result<()> {
        crate::error::positive("position_gain", self.position_gain)?;
        crate::error::positive("orientation_gain", self.orientation_gain)?;
        crate::error::positive("max_angular_acceleration", self.max_angular_acceleration)?;
        crate::error::positive("hold_angular_acceleration", self.hold_angular_acceleration)?;
        crate::error::positive(
            "tilting_angular_acceleration",
            self.tilting_angular_acceleration,
        )?;
        crate::error::positive("max_correction_jerk", self.max_correction_jerk)?;
        crate::error::positive("payload_bound", self.payload_bound)?;
        crate::error::positive("max_time_step", self.max_time_step)?;
        crate::error::positive("max_joint_jump", self.max_joint_jump)?;
        if !(self.joint_tolerance.is_finite() && self.joint_tolerance >= 0.0) {
            return Err(WaiterError::InvalidArgument {
                name: "joint_tolerance",
                value: crate::error::short(self.joint_tolerance),
                reason: "must be finite and >= 0".into(),
            });
        }
        if !(self.arm_lag.is_finite() && (0.0..=1.0).contains(&self.arm_lag)) {
            return Err(WaiterError::InvalidArgument {
                name: "arm_lag",
                value: crate::error::short(self.arm_lag),
                reason: "must be in [0, 1] s".into(),
            });
        }
        if !(self.min_singular_value.is_finite() && self.min_singular_value >= 0.0) {
            return Err(WaiterError::InvalidArgument {
                name: "min_singular_value",
                value: crate::error::short(self.min_singular_value),
                reason: "must be finite and >= 0".into(),
            });
        }
        if !(self.lean_share.is_finite() && (0.0..=1.0).contains(&self.lean_share)) {
            return Err(WaiterError::InvalidArgument {
                name: "lean_share",
                value: crate::error::short(self.lean_share),
                reason:
                    "must be in [0, 1] (1: the tilt that carries the reference's own acceleration)"
                        .into(),
            });
        }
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
