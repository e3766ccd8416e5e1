//! A verified plan against a simulated velocity-controlled arm, open loop
//! (the stream replayed) or closed loop (a [`Tracker`]), with the
//! disturbances a real Panda adds: each command reaches the joints through
//! a first-order lag after one tick of latency, some cycles are dropped
//! (the arm keeps the previous command), and a sudden joint offset (a bump)
//! can hit at any time. A stop or a re-target can be asked at any time too.
//!
//! What it reports for a loop: the tray's distance from its path (the curve
//! the reference traces) and from the reference at that time, when it came
//! back within 1 mm after the bump, the joint-limit usage of the commands
//! as the robot differentiates them, and the payload's balance (tipping,
//! sliding) under the simulated tray motion, judged on either side of the
//! bump (the bump itself is not the controller's doing).
//!
//! # Limitations
//! - The arm model is kinematic: a lag per joint, no dynamics, no torque
//!   limits, no measurement noise.

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::error::{Result, WaiterError};
use crate::plan::Plan;
use crate::robot::Robot;
use crate::track::{Maneuver, Tracker, TrackerSettings};
use crate::verify::for_each_balance_state;

/// A sudden joint offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Push {
    /// When (s since the first command).
    pub at: f64,
    /// Which joint (0-based).
    pub joint: usize,
    /// By how much (rad).
    pub angle: f64,
}

/// A request to the tracker during the run (closed loop only).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// Stop safely at this time (s).
    Stop {
        /// When (s since the first command).
        at: f64,
    },
    /// Re-target at this time to rest at `to` (m, relative to the tray's
    /// start, base frame).
    Retarget {
        /// When (s since the first command).
        at: f64,
        /// The new end point relative to the start (m).
        to: [f64; 3],
    },
}

/// What the simulated arm does to the commands; plain data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimulationSettings {
    /// First-order lag of each joint's velocity (s, >= 0; 0 = none).
    /// Default 0.02.
    pub lag: f64,
    /// Every `drop_every`-th cycle is dropped (0 = none). Default 100.
    pub drop_every: usize,
    /// A bump, if any. Default none.
    pub push: Option<Push>,
    /// A stop or re-target, if any (closed loop only). Default none.
    pub event: Option<Event>,
    /// How long to go on after the plan's stream ends (s). Default 1.5.
    pub settle: f64,
    /// The tracker's settings (closed loop).
    pub tracker: TrackerSettings,
}

impl Default for SimulationSettings {
    fn default() -> Self {
        Self {
            lag: 0.02,
            drop_every: 100,
            push: None,
            event: None,
            settle: 1.5,
            tracker: TrackerSettings::default(),
        }
    }
}

impl SimulationSettings {
    /// Check every field against `plan` (times within the run, the joint
    /// index within the arm).
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] naming the setting.
    pub fn validate(&self, plan: &Plan) -> Result<()> {
        let bad = |name: &'static str, value: String, reason: &str| {
            Err(WaiterError::InvalidArgument {
                name,
                value,
                reason: reason.into(),
            })
        };
        if !(self.lag.is_finite() && (0.0..=10.0).contains(&self.lag)) {
            return bad("lag", format!("{:?}", self.lag), "must be in [0, 10] s");
        }
        if !(self.settle.is_finite() && (0.0..=60.0).contains(&self.settle)) {
            return bad(
                "settle",
                format!("{:?}", self.settle),
                "must be in [0, 60] s",
            );
        }
        if self.drop_every == 1 {
            return bad(
                "drop_every",
                "1".into(),
                "drops every cycle (the arm would never move): 0 for none, or 2 and more",
            );
        }
        let end = plan.duration() + self.settle;
        if let Some(p) = self.push {
            if !(p.at.is_finite() && p.at >= 0.0 && p.at <= end) {
                return bad(
                    "push_at",
                    format!("{:?}", p.at),
                    "must be within the run (s)",
                );
            }
            if p.joint >= plan.dof() {
                return bad(
                    "push_joint",
                    format!("{} (0-based)", p.joint),
                    &format!("the arm has {} joints", plan.dof()),
                );
            }
            if !(p.angle.is_finite() && p.angle.abs() <= 0.5) {
                return bad("push", format!("{:?}", p.angle), "must be within ±0.5 rad");
            }
        }
        if let Some(e) = self.event {
            let (name, at) = match e {
                Event::Stop { at } => ("stop_at", at),
                Event::Retarget { at, .. } => ("retarget_at", at),
            };
            if !(at.is_finite() && at >= 0.0 && at <= end) {
                return bad(name, format!("{at:?}"), "must be within the run (s)");
            }
        }
        self.tracker.validate()
    }
}

/// How the payload fared under the simulated motion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PayloadReport {
    /// The largest tipping usage (1 = the static tipping limit).
    pub max_tipping_usage: f64,
    /// The largest sliding usage, when the friction is known.
    pub max_sliding_usage: Option<f64>,
    /// The smallest normal load (m/s^2; > 0 while it presses on the tray).
    pub min_normal_load: f64,
    /// Both usages at most 1 and the normal load positive: it stays put.
    pub stable: bool,
    /// When the tray first fell away from the payload (s), if it did; the
    /// usages are then those of the ticks while it pressed.
    pub lifts_off_at_s: Option<f64>,
}

/// How one object of a tray fared under the simulated motion.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObjectLoopReport {
    /// Its name in the tray file (the payload's for a plan of one).
    pub name: String,
    /// Its usages at its place.
    #[serde(flatten)]
    pub payload: PayloadReport,
}

/// What one loop did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoopReport {
    /// "open" or "closed".
    pub mode: &'static str,
    /// Ticks simulated.
    pub ticks: usize,
    /// The largest distance of the tray from its path (m).
    pub max_path_error_m: f64,
    /// The distance from the path at the end (m).
    pub final_path_error_m: f64,
    /// The distance from the path when the bump hit (m).
    pub path_error_at_push_m: Option<f64>,
    /// How long after the bump the tray was first back within 1 mm of its
    /// path (s), if it was (a bump that leaves it within 1 mm: 0). Where
    /// it went after that is `max_path_error_after_recovery_m`.
    pub back_within_1mm_after_s: Option<f64>,
    /// How long after the bump the tray was back within 1 mm of its path
    /// for good, to the end of the run (s), if it was: a loop that comes
    /// back and then leaves again settles later, or never.
    pub settled_within_1mm_after_s: Option<f64>,
    /// The largest distance from the path from 0.2 s after the bump on (m).
    pub max_path_error_after_recovery_m: Option<f64>,
    /// The largest distance from the reference at the same time (m).
    pub max_reference_error_m: f64,
    /// The distance from the reference's end at the end (m).
    pub final_reference_error_m: f64,
    /// The distance at the end from the target asked (m): the plan's end,
    /// a re-target's point, or where an asked stop comes to rest. Above
    /// `final_reference_error_m` when the tracker stopped on its own.
    pub final_target_error_m: f64,
    /// Why the tracker stopped the motion on its own, if it did (closed
    /// loop; [`crate::track::TrackStatus::stopped_itself`]).
    pub stopped_itself: Option<&'static str>,
    /// Joint-limit usage of the commands, largest over the joints:
    /// velocity, acceleration and jerk as the robot differentiates them.
    pub joint_velocity_usage: f64,
    /// See `joint_velocity_usage`.
    pub joint_acceleration_usage: f64,
    /// See `joint_velocity_usage`.
    pub joint_jerk_usage: f64,
    /// The payload under the simulated tray motion (a tray: the worst over
    /// its objects).
    pub payload: PayloadReport,
    /// Each object of the plan's tray at its place (one for a plan of one
    /// payload).
    pub objects: Vec<ObjectLoopReport>,
    /// The tracker reported done at the end (closed loop).
    pub done: bool,
    /// The stop or re-target, when one was asked (closed loop).
    pub maneuver: Option<ManeuverReport>,
    /// The simulated tray's pose at every tick (base frame), for replays
    /// in other engines.
    #[serde(skip)]
    pub tray: Vec<(Vector3<f64>, Matrix3<f64>)>,
    /// The bump as a rigid motion of the tray (`x -> R x + p`, base frame)
    /// at its time (s): `(t, (p, R))`, for replays in other engines.
    #[serde(skip)]
    pub bump: Option<(f64, RigidMotion)>,
    /// The largest share of the payload bound the tracker's filter
    /// predicted for its commands, and the ticks it was not admitted
    /// (closed loop).
    pub filter: Option<FilterReport>,
}

/// A rigid motion `x -> R x + p` as `(p, R)` (base frame).
pub type RigidMotion = (Vector3<f64>, Matrix3<f64>);

/// What the tracker's safety filter predicted over a closed loop.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FilterReport {
    /// The largest predicted tipping usage of an emitted command.
    pub max_tipping_usage: f64,
    /// Ticks whose command the filter drew back (scale < 1 or another
    /// mode than tracking).
    pub filtered_ticks: usize,
    /// Ticks whose command it could not admit.
    pub not_admitted_ticks: usize,
    /// Ticks whose measurement the tracker refused (answered with its
    /// braking command).
    pub refused_ticks: usize,
}

/// A stop or re-target as simulated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ManeuverReport {
    /// "stop" or "retarget".
    pub kind: &'static str,
    /// When it was asked (s).
    pub start_time: f64,
    /// Its planned duration (s).
    pub duration: f64,
    /// Its planned distance from where it started to rest (m).
    pub distance: f64,
    /// The speed-up and braking limits along its line (m/s^2).
    pub limits: (f64, f64),
    /// Where the tray ended, relative to the maneuver's planned end (m).
    pub end_error_m: f64,
}

/// Within this distance of its path (m) a bumped tray is back on it.
pub const BACK_ON_PATH: f64 = 1e-3;

/// The payload usage (of its static tipping and sliding limits) the closed
/// loop keeps to through the disturbances it is tested against
/// (`tests/disturbances.rs`): above it a run is outside what the tracker
/// was shown to keep, and `waiter simulate` says so.
pub const KEPT_USAGE: f64 = 0.85;

/// Simulate `plan` on `robot`, open loop (`closed = false`: the stream is
/// replayed, then zero) or closed loop (a [`Tracker`]).
///
/// # Errors
/// [`WaiterError::InvalidArgument`] for bad settings; tracker and
/// kinematics errors; a re-target the tracker refuses.
pub fn simulate(
    robot: &Robot,
    plan: &Plan,
    settings: &SimulationSettings,
    closed: bool,
) -> Result<LoopReport> {
    settings.validate(plan)?;
    let chain = robot.working_chain();
    let n = chain.dof();
    let dt = plan.period;
    let mut tracker = Tracker::new(robot, plan, settings.tracker)?;
    let start = chain.tip_frame(plan.position(0))?;
    let mut q = plan.position(0).to_vec();
    let mut actual = vec![0.0; n];
    let (mut applied, mut pending, mut command) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    // until the plan's stream and a stop or re-target have ended, then the
    // settling time (extended when the maneuver is planned)
    let settle_ticks = (settings.settle / dt).round() as usize;
    let mut ticks = plan.ticks() + settle_ticks;
    let tick_of = |t: f64| (t / dt).round() as usize;
    let push_tick = settings.push.map(|p| tick_of(p.at));
    let event_tick = settings.event.filter(|_| closed).map(|e| match e {
        Event::Stop { at } | Event::Retarget { at, .. } => tick_of(at),
    });
    let mut tray = Vec::with_capacity(ticks);
    let mut rotations = Vec::with_capacity(ticks);
    let mut reference = Vec::with_capacity(ticks);
    let mut commands = Vec::with_capacity(ticks * n);
    let mut done = false;
    let mut stopped_itself = None;
    let mut bump = None;
    let mut filter = FilterReport {
        max_tipping_usage: 0.0,
        filtered_ticks: 0,
        not_admitted_ticks: 0,
        refused_ticks: 0,
    };
    let mut maneuver: Option<(&'static str, Maneuver)> = None;
    let mut k = 0;
    while k < ticks {
        let t = k as f64 * dt;
        if Some(k) == push_tick {
            if let Some(p) = settings.push {
                let before = chain.tip_frame(&q)?;
                q[p.joint] += p.angle;
                let after = chain.tip_frame(&q)?;
                let turn = after.rotation * before.rotation.transpose();
                bump = Some((t, (after.translation - turn * before.translation, turn)));
            }
        }
        if Some(k) == event_tick {
            match settings.event {
                Some(Event::Stop { .. }) => maneuver = Some(("stop", tracker.stop(t)?)),
                Some(Event::Retarget { to, .. }) => {
                    let m = tracker.retarget_from_start(t, to, "target")?;
                    maneuver = Some(("retarget", m));
                }
                None => {}
            }
            if let Some((_, m)) = &maneuver {
                ticks = ticks
                    .max(((m.start_time + m.duration) / dt).ceil() as usize + 2 + settle_ticks);
            }
        }
        let tip = chain.tip_frame(&q)?;
        tray.push(tip.translation);
        rotations.push(tip.rotation);
        reference.push(if closed {
            tracker.reference_position(t)
        } else {
            plan.path.position(tracker.path_time(t))
        });
        if closed {
            // a measurement the tracker refuses (a bump beyond what it
            // believes): the braking command, as a bridge sends it
            let f = match tracker.step(t, &q, &mut command) {
                Ok(status) => {
                    done = status.done;
                    stopped_itself = status.stopped_itself;
                    status.filter
                }
                Err(WaiterError::InvalidArgument { .. }) => {
                    filter.refused_ticks += 1;
                    done = false;
                    let f = tracker.brake(&mut command)?;
                    stopped_itself = tracker.stopped_itself();
                    f
                }
                Err(e) => return Err(e),
            };
            filter.max_tipping_usage = filter.max_tipping_usage.max(f.tipping_usage);
            if f.scale < 1.0 || f.mode != crate::track::FilterMode::Tracking {
                filter.filtered_ticks += 1;
            }
            if !f.admitted {
                filter.not_admitted_ticks += 1;
            }
        } else if k < plan.ticks() {
            command.copy_from_slice(plan.velocity(k));
        } else {
            command.iter_mut().for_each(|c| *c = 0.0);
        }
        commands.extend_from_slice(&command);
        // one tick of latency; a dropped cycle keeps the last command
        if settings.drop_every == 0 || k % settings.drop_every != 0 {
            applied.copy_from_slice(&pending);
        }
        pending.copy_from_slice(&command);
        for i in 0..n {
            if settings.lag > 0.0 {
                actual[i] += (applied[i] - actual[i]) * (dt / settings.lag).min(1.0);
            } else {
                actual[i] = applied[i];
            }
            q[i] += actual[i] * dt;
        }
        k += 1;
    }

    // distance to the path: the nearest segment of the reference's trace,
    // searched in a window around the same tick
    let path_error: Vec<f64> = (0..ticks)
        .map(|k| distance_to_trace(&reference, k, &tray[k]))
        .collect();
    let reference_error: Vec<f64> = (0..ticks)
        .map(|k| (tray[k] - reference[k]).norm())
        .collect();
    let largest = |e: &[f64]| e.iter().fold(0.0f64, |m, v| m.max(*v));
    let (at_push, back, settled, after) = match push_tick {
        Some(p) if p < ticks => {
            let back = path_error[p..]
                .iter()
                .position(|&e| e <= BACK_ON_PATH)
                .map(|k| k as f64 * dt);
            // (after the last tick off by more, if it is not the last)
            let settled = match path_error[p..].iter().rposition(|&e| e > BACK_ON_PATH) {
                None => Some(0.0),
                Some(k) if p + k + 1 < ticks => Some((k + 1) as f64 * dt),
                Some(_) => None,
            };
            let from = (p + tick_of(0.2)).min(ticks);
            (
                Some(path_error[p]),
                back,
                settled,
                Some(largest(&path_error[from..])),
            )
        }
        _ => (None, None, None, None),
    };

    // the commands as the robot differentiates them
    let limits: Vec<_> = chain.joints().iter().map(|j| j.limits).collect();
    let (mut uv, mut ua, mut uj) = (0.0f64, 0.0f64, 0.0f64);
    let (mut previous_v, mut previous_a) = (vec![0.0; n], vec![0.0; n]);
    for k in 0..ticks {
        for i in 0..n {
            let v = commands[k * n + i];
            let a = (v - previous_v[i]) / dt;
            let j = (a - previous_a[i]) / dt;
            uv = uv.max(v.abs() / limits[i].velocity);
            ua = ua.max(a.abs() / limits[i].acceleration);
            uj = uj.max(j.abs() / limits[i].jerk);
            previous_v[i] = v;
            previous_a[i] = a;
        }
    }

    // every object at its place, on either side of the bump
    let split = push_tick.unwrap_or(ticks).min(ticks);
    let mut objects = Vec::with_capacity(plan.carried.len());
    for (index, carried) in plan.carried.iter().enumerate() {
        // (the first object's frame as the plan states it)
        let in_tray = if index == 0 {
            start.rotation.transpose() * plan.base_to_payload.transpose()
        } else {
            carried.in_tray
        };
        let at_place: Vec<Vector3<f64>> = if carried.offset == Vector3::zeros() {
            tray.clone()
        } else {
            tray.iter()
                .zip(&rotations)
                .map(|(p, r)| p + r * carried.offset)
                .collect()
        };
        let mut own = PayloadReport {
            max_tipping_usage: 0.0,
            max_sliding_usage: carried.balance.friction().map(|_| 0.0),
            min_normal_load: f64::INFINITY,
            stable: true,
            lifts_off_at_s: None,
        };
        for (from, to) in [(0, split), (split, ticks)] {
            if to <= from + 2 {
                continue;
            }
            let judged = for_each_balance_state(
                &at_place[from..to],
                &rotations[from..to],
                dt,
                &carried.balance,
                &in_tray,
                carried.balance.region().gravity(),
                |k, state| {
                    // the poses either side of the bump are judged within
                    // their side: the side's edge pose has no neighbour
                    // there (its state would be a tray at rest, tilted as
                    // it was)
                    let edge = (k == 0 && from > 0) || (from + k + 1 == to && to < ticks);
                    if edge {
                        return Ok(());
                    }
                    own.min_normal_load = own.min_normal_load.min(state.contact_force[2]);
                    if state.contact_force[2] > 0.0 {
                        own.max_tipping_usage = own.max_tipping_usage.max(state.tipping_usage);
                        if let (Some(m), Some(s)) =
                            (own.max_sliding_usage.as_mut(), state.sliding_usage)
                        {
                            *m = m.max(s);
                        }
                    } else if own.lifts_off_at_s.is_none() {
                        own.lifts_off_at_s = Some((from + k) as f64 * dt);
                    }
                    Ok(())
                },
            );
            if judged.is_err() {
                // the condition could not be evaluated: not judged stable
                own.min_normal_load = own.min_normal_load.min(0.0);
            }
        }
        own.stable = own.max_tipping_usage <= 1.0
            && own.max_sliding_usage.is_none_or(|s| s <= 1.0)
            && own.min_normal_load > 0.0;
        objects.push(ObjectLoopReport {
            name: carried.name.clone(),
            payload: own,
        });
    }
    // the tray: the worst over its objects
    let mut payload = objects[0].payload;
    for o in &objects[1..] {
        let p = &o.payload;
        payload.max_tipping_usage = payload.max_tipping_usage.max(p.max_tipping_usage);
        payload.max_sliding_usage = match (payload.max_sliding_usage, p.max_sliding_usage) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
        payload.min_normal_load = payload.min_normal_load.min(p.min_normal_load);
        payload.lifts_off_at_s = match (payload.lifts_off_at_s, p.lifts_off_at_s) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        payload.stable &= p.stable;
    }

    let last = ticks - 1;
    // the target asked: an asked maneuver's end, else the plan's
    let target = match &maneuver {
        Some((_, m)) => tracker.reference_position(m.start_time + m.duration),
        None => plan.path.position(plan.path.duration()),
    };
    let maneuver = maneuver.map(|(kind, m)| {
        let end = tracker.reference_position(m.start_time + m.duration);
        ManeuverReport {
            kind,
            start_time: m.start_time,
            duration: m.duration,
            distance: m.distance,
            limits: m.limits,
            end_error_m: (tray[last] - end).norm(),
        }
    });
    Ok(LoopReport {
        mode: if closed { "closed" } else { "open" },
        ticks,
        max_path_error_m: largest(&path_error),
        final_path_error_m: path_error[last],
        path_error_at_push_m: at_push,
        back_within_1mm_after_s: back,
        settled_within_1mm_after_s: settled,
        max_path_error_after_recovery_m: after,
        max_reference_error_m: largest(&reference_error),
        final_reference_error_m: reference_error[last],
        final_target_error_m: (tray[last] - target).norm(),
        stopped_itself,
        joint_velocity_usage: uv,
        joint_acceleration_usage: ua,
        joint_jerk_usage: uj,
        payload,
        objects,
        done,
        maneuver,
        tray: tray
            .iter()
            .copied()
            .zip(rotations.iter().copied())
            .collect(),
        bump,
        filter: closed.then_some(filter),
    })
}

/// How many ticks either side of its own the path distance searches the
/// reference's trace.
pub const TRACE_WINDOW: usize = 1000;

/// The distance from `p` to the polyline through the reference positions
/// within [`TRACE_WINDOW`] ticks of `k`.
fn distance_to_trace(trace: &[Vector3<f64>], k: usize, p: &Vector3<f64>) -> f64 {
    let from = k.saturating_sub(TRACE_WINDOW);
    let to = (k + TRACE_WINDOW).min(trace.len() - 1);
    let mut best = (p - trace[from]).norm();
    for i in from..to {
        let (a, b) = (trace[i], trace[i + 1]);
        let d = b - a;
        let len2 = d.norm_squared();
        let s = if len2 > 0.0 {
            ((p - a).dot(&d) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        best = best.min((p - (a + d * s)).norm());
    }
    best
}
