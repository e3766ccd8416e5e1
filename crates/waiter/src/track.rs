//! Closed-loop tracking of a verified plan from the measured joints.
//!
//! [`VelocityStream`](crate::stream::VelocityStream) replays the planned
//! commands open-loop: lag, a dropped cycle or a bump moves the tray off its
//! path and nothing brings it back. A [`Tracker`] computes each command from
//! the joints measured at that tick and the time elapsed: the planned tray
//! twist at that time (the path's exact velocity, not a difference) plus
//! feedback on the tray's position and orientation error,
//!
//! ```text
//! v = v_ref(t) + K_p (p_ref(t) - p(q)),   w = K_o e_R(R_ref, R(q)),
//! dq = J+(q) [v; w]          (the plan's damped resolved rate),
//! ```
//!
//! and holds the end pose after the path ends. Allocation-free per tick.

use nalgebra::{Matrix3, Vector3, Vector6};
use waiter_kinematics::{orientation_error, Chain, ResolvedRate, ResolvedRateSettings};

use crate::error::{Result, WaiterError};
use crate::plan::Plan;
use crate::robot::Robot;

/// Feedback gains of a [`Tracker`]; plain data with documented defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerSettings {
    /// Tray position feedback gain (1/s). Default 50: an error decays by
    /// `exp(-50 t)`, to 1/e in 20 ms (a tenth of the plan's 500, which
    /// assumes an arm that reaches each command within the tick).
    pub position_gain: f64,
    /// Tray orientation feedback gain (1/s). Default 50.
    pub orientation_gain: f64,
    /// The resolved rate's damping (the posture gain is 0, as in the plan).
    pub resolved_rate: ResolvedRateSettings,
}

impl Default for TrackerSettings {
    fn default() -> Self {
        Self {
            position_gain: 50.0,
            orientation_gain: 50.0,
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
    /// [`WaiterError::InvalidArgument`] naming the gain.
    pub fn validate(&self) -> Result<()> {
        crate::error::positive("position_gain", self.position_gain)?;
        crate::error::positive("orientation_gain", self.orientation_gain)?;
        self.resolved_rate.validate()?;
        Ok(())
    }
}

/// What one tick of a [`Tracker`] measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackStatus {
    /// Distance of the measured tray from the reference (m).
    pub position_error: f64,
    /// Angle of the measured tray from the reference orientation (rad).
    pub orientation_error: f64,
    /// The path has ended and the tray is within 1 mm of its end.
    pub done: bool,
}

/// Follows a [`Plan`]'s tray path from measured joint positions.
#[derive(Debug)]
pub struct Tracker<'a> {
    chain: &'a Chain,
    plan: &'a Plan,
    rate: ResolvedRate,
    settings: TrackerSettings,
    level: Matrix3<f64>,
    rest: Vec<f64>,
}

/// Within this distance of the end (m) after the path has ended, a tracker
/// reports `done`.
pub const DONE_TOLERANCE: f64 = 1e-3;

impl<'a> Tracker<'a> {
    /// A tracker of `plan` on `robot` (the robot it was planned for).
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] for bad settings or a plan of
    /// another robot; kinematics errors.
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
        let rest = plan.position(0).to_vec();
        let level = chain.tip_frame(&rest)?.rotation;
        Ok(Self {
            chain,
            plan,
            rate: ResolvedRate::new(chain, settings.resolved_rate)?,
            settings,
            level,
            rest,
        })
    }

    /// The path time at stream time `t` (s): the path starts at the second
    /// command and is stretched to whole ticks by the plan's time scale.
    pub fn path_time(&self, t: f64) -> f64 {
        ((t - self.plan.period) * self.plan.time_scale).clamp(0.0, self.plan.path.duration())
    }

    /// The joint velocities to command at stream time `t` (s since the
    /// first command) for the measured joints `q` (rad), into `dq`.
    /// Allocation-free.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] for a non-finite time or slices of
    /// the wrong length; kinematics errors for non-finite joints.
    pub fn step(&mut self, t: f64, q: &[f64], dq: &mut [f64]) -> Result<TrackStatus> {
        if !t.is_finite() {
            return Err(WaiterError::InvalidArgument {
                name: "t",
                value: t.to_string(),
                reason: "must be finite (s)".into(),
            });
        }
        let tip = self.chain.tip_frame(q)?;
        let path = &self.plan.path;
        let tau = self.path_time(t);
        let state = path.state_at(tau);
        // the path's velocity in stream time; zero before and after it
        let moving = t > self.plan.period && tau < path.duration();
        let feed_forward: Vector3<f64> = if moving {
            state.velocity * self.plan.time_scale
        } else {
            Vector3::zeros()
        };
        let error = state.position - tip.translation;
        let rotation = orientation_error(&self.level, &tip.rotation);
        let linear = feed_forward + error * self.settings.position_gain;
        let angular = rotation * self.settings.orientation_gain;
        let twist = Vector6::new(
            linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
        );
        self.rate.step(self.chain, q, &twist, &self.rest, dq)?;
        Ok(TrackStatus {
            position_error: error.norm(),
            orientation_error: rotation.norm(),
            done: tau >= path.duration() && error.norm() <= DONE_TOLERANCE,
        })
    }
}
