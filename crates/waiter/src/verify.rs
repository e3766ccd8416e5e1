//! Verification of a joint-velocity stream, independent of its generation:
//! replay the commands as the robot integrates them, run forward kinematics,
//! and check the tray path, the robot's limits as the robot computes them,
//! and the payload's rocking on the realised tray motion.

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;
use waiter_kinematics::{orientation_error, rotation_log, Chain, Frame};
use waiter_stability::{
    simulate, BalanceCondition, BalanceState, Block, Imbalance, RockingSettings, TrayMotion,
    Verdict,
};

use crate::error::CheckFailure;
use crate::path::TrayPath;
use crate::tilt::TiltReference;

/// The tray's reference: the planned path from the start pose, the tray
/// held at its start orientation, path time stretched to `steps` ticks.
#[derive(Clone, Copy, Debug)]
pub struct Reference<'a> {
    /// The tray frame at the start.
    pub start: Frame,
    /// The path (absolute positions, base frame).
    pub path: &'a TrayPath,
    /// Path time per stream time (`<= 1`).
    pub time_scale: f64,
    /// Control period (s).
    pub period: f64,
    /// Ticks the path spans (from tick 1 to tick `steps + 1`).
    pub steps: usize,
    /// `Some` when the tray tilts with the acceleration ([`crate::tilt`]):
    /// the path is then the centre of mass's, and the tray turns about it.
    pub tilt: Option<TiltReference>,
}

impl Reference<'_> {
    /// Path time at `tick`. The path starts at tick 1: command 0 must be
    /// at rest, so the robot can first move during tick 1, and a reference
    /// that already moved by then could only be caught up with an
    /// acceleration spike (an order-2 profile starts at full acceleration).
    /// The stream has `steps + 3` commands: the rest command, `steps` that
    /// follow the path, and two at rest.
    pub fn time(&self, tick: usize) -> f64 {
        (tick.saturating_sub(1).min(self.steps) as f64 * self.period * self.time_scale)
            .min(self.path.duration())
    }

    /// Desired tray position at `tick` (m, base frame).
    pub fn position(&self, tick: usize) -> Vector3<f64> {
        match &self.tilt {
            None => self.path.position(self.time(tick)),
            Some(tilt) => tilt.pose(&self.path.state_at(self.time(tick))).0,
        }
    }

    /// Desired tray pose at `tick`: position (m, base frame) and
    /// orientation.
    pub fn pose(&self, tick: usize) -> (Vector3<f64>, Matrix3<f64>) {
        match &self.tilt {
            None => (self.path.position(self.time(tick)), self.start.rotation),
            Some(tilt) => tilt.pose(&self.path.state_at(self.time(tick))),
        }
    }

    /// Where the payload's reference point is for the replayed tray pose,
    /// comparable with the path: the tray origin on a level tray; on a
    /// tilting one, the centre of mass less its offset at the start (which
    /// the path's positions are for).
    pub fn path_point(&self, translation: &Vector3<f64>, rotation: &Matrix3<f64>) -> Vector3<f64> {
        match &self.tilt {
            None => *translation,
            Some(tilt) => translation + (rotation - tilt.start_rotation) * tilt.centre_of_mass,
        }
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
    /// The share of every joint velocity, acceleration and jerk limit the
    /// commands are held to, `(0, 1]`. Default 1 (the limits themselves);
    /// a plan for the closed loop takes
    /// [`crate::tilt::TRACKED_JOINT_SHARE`], so that the tracker has room to
    /// correct (the usage is still reported against the limits).
    pub joint_share: f64,
}

impl VerifySettings {
    /// Check every field: finite and positive tolerances.
    ///
    /// # Errors
    /// [`crate::error::WaiterError::InvalidArgument`] naming the field.
    pub fn validate(&self) -> crate::error::Result<()> {
        for (name, value) in [
            ("position_tolerance", self.position_tolerance),
            ("orientation_tolerance", self.orientation_tolerance),
            ("acceleration_tolerance", self.acceleration_tolerance),
        ] {
            crate::error::positive(name, value)?;
        }
        if !(self.joint_share > crate::tilt::MIN_JOINT_SHARE && self.joint_share <= 1.0) {
            return Err(crate::error::WaiterError::InvalidArgument {
                name: "joint_share",
                value: crate::error::short(self.joint_share),
                reason: format!(
                    "must be in ({}, 1]: the share of every joint limit the commands are held to",
                    crate::tilt::MIN_JOINT_SHARE
                ),
            });
        }
        Ok(())
    }
}

impl Default for VerifySettings {
    fn default() -> Self {
        Self {
            position_tolerance: 5e-4,
            orientation_tolerance: 0.1f64.to_radians(),
            acceleration_tolerance: 0.01,
            joint_share: 1.0,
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

/// A payload (one object of a tray) as [`verify`] judges it.
#[derive(Clone, Copy, Debug)]
pub struct PayloadCheck<'a> {
    /// The object's name, given to a failure (`None` for a plan of one
    /// payload).
    pub name: Option<&'a str>,
    /// The payload's balance condition (3D, every tick).
    pub balance: &'a BalanceCondition,
    /// The payload frame's orientation in the tray frame (a rotation about
    /// the tray normal).
    pub in_tray: Matrix3<f64>,
    /// The payload frame's origin in the tray frame (m): it moves as the
    /// tray's point there does (`a + al x r + w x (w x r)`).
    pub offset: Vector3<f64>,
    /// On a tilting tray, the point (tray frame, m) whose acceleration its
    /// rocking blocks are fed: its centre of mass. `None`: the reference's
    /// path point (the centre of mass the tray turns about, for a plan of
    /// one payload).
    pub centre: Option<Vector3<f64>>,
    /// The largest tipping and sliding usage accepted (1 = the static
    /// limits): the safety margin, with the acceleration tolerance, never
    /// above 1.
    pub bound: f64,
    /// Gravity (m/s^2, along world `-z`).
    pub gravity: f64,
    /// The rigid blocks rocked on the realised motion, each with the
    /// horizontal unit axis (base frame) whose acceleration component it is
    /// fed.
    pub blocks: &'a [(Block, [f64; 2])],
    /// The rocking simulation's settings.
    pub rocking: &'a RockingSettings,
}

/// The balance condition over the replayed stream.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BalanceSummary {
    /// Largest tipping usage (1 = the zero-moment point on the support
    /// region's edge at the static limit).
    pub max_tipping_usage: f64,
    /// Its tick.
    pub max_tipping_tick: usize,
    /// Largest sliding usage (`|f_xy| / (mu f_z)`); `None` without a
    /// friction coefficient.
    pub max_sliding_usage: Option<f64>,
    /// Smallest normal load per unit mass `f_z` (m/s^2).
    pub min_normal_load: f64,
    /// The usage accepted.
    pub bound: f64,
}

/// What [`verify`] measured for one payload (one object of a tray).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PayloadVerification {
    /// The 3D balance condition at every tick.
    pub balance: BalanceSummary,
    /// The largest tilt of its rocking blocks (rad).
    pub max_tilt_rad: f64,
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
    /// Largest realised tray acceleration along the moving segment (m/s^2).
    pub max_tray_acceleration: f64,
    /// Largest realised braking deceleration along it (m/s^2, positive).
    pub max_tray_deceleration: f64,
    /// The smallest distance of the replayed tray from each via point (m).
    pub via_deviation_m: Vec<f64>,
    /// The 3D balance condition at every tick (for a tray, the object with
    /// the largest tipping usage).
    pub balance: BalanceSummary,
    /// The rocking simulation's verdict on the realised motion.
    pub payload: Verdict,
    /// Its largest tilt (rad; for a tray, over the objects).
    pub max_tilt_rad: f64,
    /// Each payload's, in the order given (one for a plan of one payload).
    #[serde(skip)]
    pub payloads: Vec<PayloadVerification>,
    /// The replayed tray's largest tilt from level (rad).
    pub max_tray_tilt_rad: f64,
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
        segment: None,
        object: None,
        share: None,
    }
}

/// The balance condition's state at every replayed tray pose, in order,
/// handed to `visit` with its tick: the tray's acceleration from second
/// differences of its positions, its angular velocity and acceleration
/// from the rotation increments `log(R[k+1] R[k]^T)`, gravity from its
/// orientation; at the first and last pose the stream is at rest.
/// `in_tray` is the payload frame's orientation in the tray frame.
///
/// # Errors
/// The first error of `visit`; a "payload model" failure when the
/// condition cannot be evaluated.
pub fn for_each_balance_state(
    positions: &[Vector3<f64>],
    rotations: &[Matrix3<f64>],
    dt: f64,
    balance: &BalanceCondition,
    in_tray: &Matrix3<f64>,
    gravity: f64,
    mut visit: impl FnMut(usize, &BalanceState) -> Result<(), CheckFailure>,
) -> Result<(), CheckFailure> {
    // Without parts the rotation terms are unknown: the tray is held at
    // its start orientation within the orientation tolerance, and only
    // gravity's direction and the acceleration are judged.
    let rotation_terms = balance.mass_distribution().is_some();
    let last = positions.len().saturating_sub(1);
    // The rotation increment log(R[k+1] R[k]^T) of each step, shared by the
    // ticks on either side of it.
    let increment = |k: usize| rotation_log(&(rotations[k + 1] * rotations[k].transpose()));
    let mut behind = Vector3::zeros();
    for k in 0..positions.len() {
        let (mut a, mut w, mut al) = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        let ahead = if rotation_terms && k < last {
            increment(k)
        } else {
            Vector3::zeros()
        };
        if k > 0 && k < last {
            a = (positions[k + 1] - 2.0 * positions[k] + positions[k - 1]) / (dt * dt);
            w = (ahead + behind) / (2.0 * dt);
            al = (ahead - behind) / (dt * dt);
        }
        behind = ahead;
        let r = rotations[k] * in_tray;
        let rows = [
            [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
            [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
            [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
        ];
        let motion = TrayMotion::from_world(&rows, a.into(), w.into(), al.into(), gravity);
        let state = balance
            .evaluate(&motion)
            .map_err(|_| fail("payload model", None, k, f64::NAN, 0.0))?;
        visit(k, &state)?;
    }
    Ok(())
}

/// The balance condition at every replayed tray pose
/// ([`for_each_balance_state`]), held to the payload check's bound.
///
/// # Errors
/// The first tick where the payload lifts off, tips over or slides.
pub fn check_balance(
    positions: &[Vector3<f64>],
    rotations: &[Matrix3<f64>],
    dt: f64,
    payload: &PayloadCheck,
) -> Result<BalanceSummary, CheckFailure> {
    let mut summary = BalanceSummary {
        max_tipping_usage: 0.0,
        max_tipping_tick: 0,
        max_sliding_usage: payload.balance.friction().map(|_| 0.0),
        min_normal_load: f64::INFINITY,
        bound: payload.bound,
    };
    for_each_balance_state(
        positions,
        rotations,
        dt,
        payload.balance,
        &payload.in_tray,
        payload.gravity,
        |k, state| {
            if let Err(imbalance) = state.within(payload.bound) {
                return Err(match imbalance {
                    Imbalance::LiftsOff => {
                        fail("payload lifts off", None, k, state.contact_force[2], 0.0)
                    }
                    Imbalance::TipsOver => fail(
                        "payload tips over",
                        None,
                        k,
                        state.tipping_usage,
                        payload.bound,
                    ),
                    Imbalance::Slides => fail(
                        "payload slides",
                        None,
                        k,
                        state.sliding_usage.unwrap_or(f64::NAN),
                        payload.bound,
                    ),
                });
            }
            if state.tipping_usage > summary.max_tipping_usage {
                summary.max_tipping_usage = state.tipping_usage;
                summary.max_tipping_tick = k;
            }
            if let (Some(max), Some(s)) = (summary.max_sliding_usage.as_mut(), state.sliding_usage)
            {
                *max = max.max(s);
            }
            summary.min_normal_load = summary.min_normal_load.min(state.contact_force[2]);
            Ok(())
        },
    )?;
    Ok(summary)
}

/// Replay `velocities` (`ticks x dof`) from `start` and check everything.
/// Only the commands are trusted: positions come from integrating them.
///
/// # Errors
/// The first [`CheckFailure`], naming the check, the joint (1-based) and the
/// tick.
pub fn verify(
    chain: &Chain,
    start: &[f64],
    velocities: &[f64],
    reference: &Reference,
    payloads: &[PayloadCheck],
    settings: &VerifySettings,
) -> Result<Verification, CheckFailure> {
    let n = chain.dof();
    let ticks = velocities.len() / n;
    let dt = reference.period;
    let limits: Vec<_> = chain.joints().iter().map(|j| j.limits).collect();
    let path = reference.path;
    let mut usage = Usage {
        position: vec![0.0; n],
        velocity: vec![0.0; n],
        acceleration: vec![0.0; n],
        jerk: vec![0.0; n],
    };
    let mut q = start.to_vec();
    let mut previous_dq = vec![0.0; n];
    let mut previous_ddq = vec![0.0; n];
    let mut tray_positions = Vec::with_capacity(ticks + 1);
    let mut tray_rotations = Vec::with_capacity(ticks + 1);
    let mut path_points = Vec::with_capacity(ticks + 1);
    let (mut max_position, mut max_orientation) = (0.0f64, 0.0f64);
    let mut max_tray_tilt = 0.0f64;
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
        let (target_position, target_rotation) = reference.pose(k);
        let position_error = (tip.translation - target_position).norm();
        if position_error > settings.position_tolerance {
            return Err(fail(
                "tray position",
                None,
                k,
                position_error,
                settings.position_tolerance,
            ));
        }
        let orientation = orientation_error(&target_rotation, &tip.rotation).norm();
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
        let normal = tip.rotation.column(2);
        let tray_tilt = normal.x.hypot(normal.y).atan2(normal.z);
        if let Some(tilt) = &reference.tilt {
            let cap = tilt.max_tilt + settings.orientation_tolerance;
            if !within(tray_tilt, cap) {
                return Err(fail("tray tilt", None, k, tray_tilt, cap));
            }
        }
        max_tray_tilt = max_tray_tilt.max(tray_tilt);
        path_points.push(reference.path_point(&tip.translation, &tip.rotation));
        tray_positions.push(tip.translation);
        tray_rotations.push(tip.rotation);
        if k == ticks {
            break;
        }
        let dq = &velocities[k * n..(k + 1) * n];
        // a joint check held to a share of the limit says so
        let fail = |check: &'static str, joint, tick, value, limit| {
            let mut failure = fail(check, joint, tick, value, limit);
            if check.starts_with("joint ") && settings.joint_share < 1.0 {
                failure.share = Some(settings.joint_share);
            }
            failure
        };
        for i in 0..n {
            let l = limits[i];
            let share = settings.joint_share;
            let v = dq[i];
            if !within(v.abs(), share * l.velocity) {
                return Err(fail(
                    "joint velocity",
                    Some(i),
                    k,
                    v.abs(),
                    share * l.velocity,
                ));
            }
            // The robot's backward differences at the period.
            let a = (v - previous_dq[i]) / dt;
            if !within(a.abs(), share * l.acceleration) {
                return Err(fail(
                    "joint acceleration",
                    Some(i),
                    k,
                    a.abs(),
                    share * l.acceleration,
                ));
            }
            let j = (a - previous_ddq[i]) / dt;
            if !within(j.abs(), share * l.jerk) {
                return Err(fail("joint jerk", Some(i), k, j.abs(), share * l.jerk));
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
    // each payload at its place on the tray: its frame's origin moves with
    // the tray's point there
    let named = |payload: &PayloadCheck, mut failure: CheckFailure| {
        failure.object = payload.name.map(str::to_string);
        failure
    };
    let placed = |payload: &PayloadCheck, points: &[Vector3<f64>]| -> Vec<Vector3<f64>> {
        points
            .iter()
            .zip(&tray_rotations)
            .map(|(p, r)| p + r * payload.offset)
            .collect()
    };
    let mut balances = Vec::with_capacity(payloads.len());
    for payload in payloads {
        let summary = if payload.offset == Vector3::zeros() {
            check_balance(&tray_positions, &tray_rotations, dt, payload)
        } else {
            check_balance(
                &placed(payload, &tray_positions),
                &tray_rotations,
                dt,
                payload,
            )
        }
        .map_err(|f| named(payload, f))?;
        balances.push(summary);
    }
    // Realised tray accelerations: second differences of the replayed
    // positions (at rest at both ends).
    // (the centre of mass's, on a tilting tray)
    let last = path_points.len() - 1;
    let accel = second_differences(&path_points, dt);
    // What the rocking blocks are fed: on a level tray the acceleration;
    // on a tilting one the level-tray acceleration that loads the payload
    // as the tilted tray does, `g f_xy / f_z` of the load `f = a + g z` in
    // the tray frame, turned back by the start orientation.
    let rocking_load = |accel: &[Vector3<f64>]| -> Vec<Vector3<f64>> {
        match &reference.tilt {
            None => accel.to_vec(),
            Some(tilt) => accel
                .iter()
                .zip(&tray_rotations)
                .map(|(a, r)| {
                    let f = r.transpose() * Vector3::new(a.x, a.y, a.z + tilt.gravity);
                    tilt.start_rotation
                        * Vector3::new(tilt.gravity * f.x / f.z, tilt.gravity * f.y / f.z, 0.0)
                })
                .collect(),
        }
    };
    // Along the moving segment, against its caps, wherever it moves alone
    // (in a blend the balance condition above judges the sum).
    let segments = path.segments();
    let (mut max_a, mut max_d) = (0.0f64, 0.0f64);
    for (k, a) in accel.iter().enumerate() {
        let t = reference.time(k);
        let i = path.segment_at(t);
        let alone = segments
            .iter()
            .enumerate()
            .all(|(j, s)| j == i || t <= s.start_time || t >= s.end_time());
        let along = a.dot(&segments[i].direction);
        max_a = max_a.max(along);
        max_d = max_d.max(-along);
        if !alone {
            continue;
        }
        let caps = segments[i].limits;
        let upper = caps.speed_up * (1.0 + settings.acceleration_tolerance);
        let lower = -caps.braking * (1.0 + settings.acceleration_tolerance);
        if along > upper {
            return Err(fail("tray speed-up acceleration", None, k, along, upper));
        }
        if along < lower {
            return Err(fail("tray braking deceleration", None, k, -along, -lower));
        }
    }
    // Rocking on the realised motion, each block fed the acceleration's
    // component along its axis (each payload's at its place): each tick's
    // acceleration held for a period centred on it.
    let mut worst: Option<waiter_stability::RockingOutcome> = None;
    let mut results = Vec::with_capacity(payloads.len());
    for (payload, balance) in payloads.iter().zip(balances) {
        let load = match (&reference.tilt, payload.centre) {
            // a tilting tray: the acceleration at the object's centre of mass
            (Some(_), Some(centre)) => {
                let points: Vec<Vector3<f64>> = tray_positions
                    .iter()
                    .zip(&tray_rotations)
                    .map(|(p, r)| p + r * centre)
                    .collect();
                rocking_load(&second_differences(&points, dt))
            }
            _ if payload.offset == Vector3::zeros() => rocking_load(&accel),
            _ => rocking_load(&second_differences(&placed(payload, &path_points), dt)),
        };
        let mut max_tilt = 0.0f64;
        for (block, axis) in payload.blocks {
            let axis = Vector3::new(axis[0], axis[1], 0.0);
            let outcome = simulate(
                block,
                |t| load[((t / dt + 0.5) as usize).min(last)].dot(&axis),
                ticks as f64 * dt,
                payload.rocking,
            )
            .map_err(|_| named(payload, fail("payload model", None, 0, f64::NAN, 0.0)))?;
            if outcome.verdict != Verdict::Stable {
                let tick = (outcome.lift_off_time.unwrap_or(0.0) / dt).round() as usize;
                return Err(named(
                    payload,
                    fail(
                        if outcome.verdict == Verdict::TipOver {
                            "payload tips over in the rocking simulation"
                        } else {
                            "payload wobbles in the rocking simulation"
                        },
                        None,
                        tick,
                        outcome.max_tilt,
                        0.0,
                    ),
                ));
            }
            max_tilt = max_tilt.max(outcome.max_tilt);
            if worst.as_ref().is_none_or(|w| outcome.max_tilt > w.max_tilt) {
                worst = Some(outcome);
            }
        }
        results.push(PayloadVerification {
            balance,
            max_tilt_rad: max_tilt,
        });
    }
    // the tray's summary: the largest tipping usage (and its tick), the
    // largest sliding usage of the objects with a friction coefficient, the
    // smallest normal load, over the objects
    let mut balance = results
        .iter()
        .map(|r| r.balance)
        .max_by(|a, b| (a.max_tipping_usage / a.bound).total_cmp(&(b.max_tipping_usage / b.bound)))
        .ok_or_else(|| fail("payload model", None, 0, f64::NAN, 0.0))?;
    for r in &results {
        if let Some(s) = r.balance.max_sliding_usage {
            balance.max_sliding_usage = Some(balance.max_sliding_usage.map_or(s, |m| m.max(s)));
        }
        balance.min_normal_load = balance.min_normal_load.min(r.balance.min_normal_load);
    }
    // The distance to each via point: within the blend radius (plus the
    // position tolerance the tray may be off its path).
    let points = path.points();
    let mut via_deviation_m = Vec::with_capacity(points.len().saturating_sub(2));
    for (v, via) in points[1..points.len() - 1].iter().enumerate() {
        let (tick, closest) = path_points
            .iter()
            .map(|p| (p - via).norm())
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |best, (k, d)| {
                    if d < best.1 {
                        (k, d)
                    } else {
                        best
                    }
                },
            );
        let allowed = path.blend() + settings.position_tolerance;
        if !within(closest, allowed) {
            let mut failure = fail("via point deviation", None, tick, closest, allowed);
            failure.segment = Some(v + 1);
            return Err(failure);
        }
        via_deviation_m.push(closest);
    }
    let (verdict, max_tilt) = worst.map_or((Verdict::Stable, 0.0), |w| (w.verdict, w.max_tilt));
    Ok(Verification {
        max_position_error_m: max_position,
        max_orientation_error_rad: max_orientation,
        joint_limit_usage: usage,
        max_tray_acceleration: max_a,
        max_tray_deceleration: max_d,
        via_deviation_m,
        balance,
        payload: verdict,
        max_tilt_rad: max_tilt,
        max_tray_tilt_rad: max_tray_tilt,
        payloads: results,
    })
}

/// The second differences of `points` at `dt`, zero at both ends (the
/// stream is at rest there).
fn second_differences(points: &[Vector3<f64>], dt: f64) -> Vec<Vector3<f64>> {
    let last = points.len().saturating_sub(1);
    (0..points.len())
        .map(|k| {
            if k == 0 || k == last {
                Vector3::zeros()
            } else {
                (points[k + 1] - 2.0 * points[k] + points[k - 1]) / (dt * dt)
            }
        })
        .collect()
}
