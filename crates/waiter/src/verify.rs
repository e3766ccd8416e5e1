//! Verification of a joint-velocity stream, independent of its generation:
//! replay the commands as the robot integrates them, run forward kinematics,
//! and check the tray path, the robot's limits as the robot computes them,
//! and the payload's rocking on the realised tray motion.

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;
use waiter_kinematics::{orientation_error, Chain, Frame};
use waiter_scurve::SCurve;
use waiter_stability::{simulate, Block, RockingSettings, TrayLimits, Verdict};

use crate::error::CheckFailure;

/// The tray path: straight line from the start pose along `direction`, the
/// tray held at its start orientation, progress from the profile stretched
/// to `steps` ticks.
#[derive(Clone, Copy, Debug)]
pub struct Reference<'a> {
    /// The tray frame at the start.
    pub start: Frame,
    /// Unit move direction in the base frame (horizontal).
    pub direction: [f64; 2],
    /// The profile (progress along the line, m).
    pub profile: &'a SCurve,
    /// Profile time per stream time (`<= 1`).
    pub time_scale: f64,
    /// Control period (s).
    pub period: f64,
    /// Ticks the profile spans.
    pub steps: usize,
}

impl Reference<'_> {
    fn profile_time(&self, tick: usize) -> f64 {
        (tick.min(self.steps) as f64 * self.period * self.time_scale).min(self.profile.duration())
    }

    fn axis(&self) -> Vector3<f64> {
        Vector3::new(self.direction[0], self.direction[1], 0.0)
    }

    /// Desired tray position at `tick` (m, base frame).
    pub fn position(&self, tick: usize) -> Vector3<f64> {
        self.start.translation
            + self.axis() * self.profile.state_at(self.profile_time(tick)).position()
    }

    /// Desired tray acceleration along the move at `tick` (m/s^2).
    pub fn acceleration(&self, tick: usize) -> f64 {
        self.profile
            .state_at(self.profile_time(tick))
            .acceleration()
            * self.time_scale
            * self.time_scale
    }
}

/// Tolerances of [`verify`]; plain data with documented defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VerifySettings {
    /// Largest tray position error (m). Default 0.5 mm.
    pub position_tolerance: f64,
    /// Largest tray orientation error (rad). Default 0.1 degree.
    pub orientation_tolerance: f64,
    /// Relative tolerance on the tray acceleration limits. Default 1%.
    pub acceleration_tolerance: f64,
}

impl Default for VerifySettings {
    fn default() -> Self {
        Self {
            position_tolerance: 5e-4,
            orientation_tolerance: 0.1f64.to_radians(),
            acceleration_tolerance: 0.01,
        }
    }
}

/// Fraction of each joint limit used (max over the stream).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Usage {
    /// `max |q - mid| / half-range`: 1 at a limit.
    pub position: Vec<f64>,
    /// `max |dq| / dq_max`.
    pub velocity: Vec<f64>,
    /// `max |ddq| / ddq_max`, backward differences at the period.
    pub acceleration: Vec<f64>,
    /// `max |dddq| / dddq_max`, backward differences at the period.
    pub jerk: Vec<f64>,
}

/// What [`verify`] measured on a stream that passed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verification {
    /// Largest tray position error (m).
    pub max_position_error_m: f64,
    /// Largest tray orientation error (rad).
    pub max_orientation_error_rad: f64,
    /// Fraction of each joint limit used.
    pub joint_limit_usage: Usage,
    /// Largest realised tray acceleration along the move (m/s^2).
    pub max_tray_acceleration: f64,
    /// Largest realised braking deceleration (m/s^2, positive).
    pub max_tray_deceleration: f64,
    /// The rocking simulation's verdict on the realised motion.
    pub payload: Verdict,
    /// Its largest tilt (rad).
    pub max_tilt_rad: f64,
}

/// `value <= limit`, false for NaN (a NaN command fails every check).
fn within(value: f64, limit: f64) -> bool {
    value <= limit
}

fn fail(
    check: &'static str,
    joint: Option<usize>,
    tick: usize,
    value: f64,
    limit: f64,
) -> CheckFailure {
    CheckFailure {
        check,
        joint: joint.map(|j| j + 1),
        tick,
        value,
        limit,
    }
}

/// Replay `velocities` (`ticks x dof`) from `start` and check everything.
/// Only the commands are trusted: positions come from integrating them.
///
/// # Errors
/// The first [`CheckFailure`], naming the check, the joint (1-based) and the
/// tick.
#[allow(clippy::too_many_arguments)]
pub fn verify(
    chain: &Chain,
    start: &[f64],
    velocities: &[f64],
    reference: &Reference,
    caps: TrayLimits,
    block: &Block,
    rocking: &RockingSettings,
    settings: &VerifySettings,
) -> Result<Verification, CheckFailure> {
    let n = chain.dof();
    let ticks = velocities.len() / n;
    let dt = reference.period;
    let limits: Vec<_> = chain.joints().iter().map(|j| j.limits).collect();
    let level: Matrix3<f64> = reference.start.rotation;
    let axis = Vector3::new(reference.direction[0], reference.direction[1], 0.0);
    let mut usage = Usage {
        position: vec![0.0; n],
        velocity: vec![0.0; n],
        acceleration: vec![0.0; n],
        jerk: vec![0.0; n],
    };
    let mut q = start.to_vec();
    let mut previous_dq = vec![0.0; n];
    let mut previous_ddq = vec![0.0; n];
    let mut along = Vec::with_capacity(ticks + 1);
    let (mut max_position, mut max_orientation) = (0.0f64, 0.0f64);
    for k in 0..=ticks {
        // Position limits, strictly inside, at every state the robot visits.
        for i in 0..n {
            let l = limits[i];
            if !(q[i] > l.lower && q[i] < l.upper) {
                let limit = if q[i] <= l.lower { l.lower } else { l.upper };
                return Err(fail("joint position", Some(i), k, q[i], limit));
            }
            if l.lower.is_finite() && l.upper.is_finite() {
                let mid = 0.5 * (l.lower + l.upper);
                let half = 0.5 * (l.upper - l.lower);
                usage.position[i] = usage.position[i].max((q[i] - mid).abs() / half);
            }
        }
        let tip = chain
            .tip_frame(&q)
            .map_err(|_| fail("forward kinematics", None, k, f64::NAN, 0.0))?;
        let position_error = (tip.translation - reference.position(k)).norm();
        if position_error > settings.position_tolerance {
            return Err(fail(
                "tray position",
                None,
                k,
                position_error,
                settings.position_tolerance,
            ));
        }
        let orientation = orientation_error(&level, &tip.rotation).norm();
        if orientation > settings.orientation_tolerance {
            return Err(fail(
                "tray orientation",
                None,
                k,
                orientation,
                settings.orientation_tolerance,
            ));
        }
        max_position = max_position.max(position_error);
        max_orientation = max_orientation.max(orientation);
        along.push(tip.translation.dot(&axis));
        if k == ticks {
            break;
        }
        let dq = &velocities[k * n..(k + 1) * n];
        for i in 0..n {
            let l = limits[i];
            let v = dq[i];
            if !within(v.abs(), l.velocity) {
                return Err(fail("joint velocity", Some(i), k, v.abs(), l.velocity));
            }
            // The robot's backward differences at the period.
            let a = (v - previous_dq[i]) / dt;
            if !within(a.abs(), l.acceleration) {
                return Err(fail(
                    "joint acceleration",
                    Some(i),
                    k,
                    a.abs(),
                    l.acceleration,
                ));
            }
            let j = (a - previous_ddq[i]) / dt;
            if !within(j.abs(), l.jerk) {
                return Err(fail("joint jerk", Some(i), k, j.abs(), l.jerk));
            }
            usage.velocity[i] = usage.velocity[i].max(v.abs() / l.velocity);
            usage.acceleration[i] = usage.acceleration[i].max(a.abs() / l.acceleration);
            usage.jerk[i] = usage.jerk[i].max(j.abs() / l.jerk);
            if k == 0 || k + 1 == ticks {
                let check = if k == 0 {
                    "first command at rest"
                } else {
                    "last command at rest"
                };
                if v != 0.0 {
                    return Err(fail(check, Some(i), k, v, 0.0));
                }
                if a != 0.0 {
                    return Err(fail(check, Some(i), k, a, 0.0));
                }
            }
            previous_ddq[i] = a;
            previous_dq[i] = v;
            q[i] += v * dt;
        }
    }
    // Realised tray acceleration along the move: second differences of the
    // replayed positions.
    let accel: Vec<f64> = (0..along.len())
        .map(|k| {
            if k == 0 || k + 1 == along.len() {
                0.0
            } else {
                (along[k + 1] - 2.0 * along[k] + along[k - 1]) / (dt * dt)
            }
        })
        .collect();
    let upper = caps.speed_up * (1.0 + settings.acceleration_tolerance);
    let lower = -caps.braking * (1.0 + settings.acceleration_tolerance);
    let (mut max_a, mut max_d) = (0.0f64, 0.0f64);
    for (k, &a) in accel.iter().enumerate() {
        if a > upper {
            return Err(fail("tray speed-up acceleration", None, k, a, upper));
        }
        if a < lower {
            return Err(fail("tray braking deceleration", None, k, -a, -lower));
        }
        max_a = max_a.max(a);
        max_d = max_d.max(-a);
    }
    // Rocking on the realised motion: each tick's acceleration held for a
    // period centred on it.
    let outcome = simulate(
        block,
        |t| accel[((t / dt + 0.5) as usize).min(accel.len() - 1)],
        ticks as f64 * dt,
        rocking,
    )
    .map_err(|_| fail("payload model", None, 0, f64::NAN, 0.0))?;
    if outcome.verdict != Verdict::Stable {
        let tick = (outcome.lift_off_time.unwrap_or(0.0) / dt).round() as usize;
        return Err(fail(
            if outcome.verdict == Verdict::TipOver {
                "payload tips over"
            } else {
                "payload wobbles"
            },
            None,
            tick,
            outcome.max_tilt,
            0.0,
        ));
    }
    Ok(Verification {
        max_position_error_m: max_position,
        max_orientation_error_rad: max_orientation,
        joint_limit_usage: usage,
        max_tray_acceleration: max_a,
        max_tray_deceleration: max_d,
        payload: outcome.verdict,
        max_tilt_rad: outcome.max_tilt,
    })
}
