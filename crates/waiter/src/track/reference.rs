//! What a [`Tracker`](super::Tracker) follows: the plan's path, or a line
//! maneuver (stop, re-target) that replaced it, as the tray's pose and its
//! derivatives at any stream time; on a tilting plan the tray turns with
//! the reference's acceleration ([`TiltReference`]).

use nalgebra::{Matrix3, Vector3};
use waiter_kinematics::rotation_log;
use waiter_mintime::StateTrajectory;

use crate::path::PathState;
use crate::plan::Plan;
use crate::tilt::TiltReference;

/// The reference a tracker follows. (Held inline, not boxed: a stop is
/// planned inside a control tick, which must not allocate.)
#[derive(Clone, Copy, Debug)]
#[allow(clippy::large_enum_variant)]
pub(super) enum Reference {
    /// The plan's tray path.
    Plan,
    /// A jerk-limited motion along a line (a stop or a re-target).
    Line {
        origin: Vector3<f64>,
        direction: Vector3<f64>,
        start_time: f64,
        profile: StateTrajectory,
    },
    /// A tilting plan's stop: its own path, its time slowed smoothly from
    /// the plan's rate to rest over `duration` (s of stream time) from
    /// `start_time`, where the path time was `tau`. The rate is
    /// `1 - S(u)`, `S` the quintic smoothstep, so the tray's acceleration
    /// and its tilt move as smoothly as the plan's (a jerk-limited line
    /// would step the tilt's angular velocity at its jerk's corners).
    Warp {
        start_time: f64,
        tau: f64,
        duration: f64,
    },
}

/// The quintic smoothstep `S(u) = 10u^3 - 15u^4 + 6u^5` on `[0, 1]`, its
/// integral from 0 and its first derivative.
fn smoothstep(u: f64) -> (f64, f64, f64) {
    let u = u.clamp(0.0, 1.0);
    let (u2, u3) = (u * u, u * u * u);
    (
        u3 * (10.0 - 15.0 * u + 6.0 * u2),
        u3 * u * (2.5 - 3.0 * u + u2),
        30.0 * u2 * (1.0 - 2.0 * u + u2),
    )
}

/// The stream time a tilting plan's warped stop from path time `tau` takes
/// to rest: the shortest of a geometric series of durations (from one
/// period, by 1.25) whose motion, sampled at 64 points, keeps its
/// acceleration within `braking` (or the start's own), its jerk within
/// `jerk` and its snap within `snap` (m/s^2, m/s^3, m/s^4). Allocation-free;
/// about a thousand path evaluations.
pub(super) fn warp_duration(plan: &Plan, tau: f64, braking: f64, jerk: f64, snap: f64) -> f64 {
    let k = plan.time_scale;
    let motion = |duration: f64, local: f64| {
        let u = (local / duration).clamp(0.0, 1.0);
        let (step, integral, slope) = smoothstep(u);
        path_motion(
            plan,
            tau + k * duration * (u - integral),
            k * (1.0 - step),
            if u < 1.0 { -k * slope / duration } else { 0.0 },
            u >= 1.0,
        )
        .acceleration
    };
    let start = motion(1.0, 0.0).norm();
    let fits = |duration: f64| {
        let h = duration / 64.0;
        (0..=64).all(|i| {
            let t = i as f64 * h;
            let (a0, a1, a2, a3) = (
                motion(duration, t),
                motion(duration, t + h),
                motion(duration, t + 2.0 * h),
                motion(duration, t + 3.0 * h),
            );
            let j = (a1 - a0) / h;
            let sn = (a2 - a1 * 2.0 + a0) / (h * h);
            let _ = a3;
            a0.norm() <= braking.max(start) * (1.0 + 1e-9)
                && j.norm() <= jerk * 1.05
                && sn.norm() <= snap * 1.1
        })
    };
    let mut duration = plan.period.max(0.05);
    for _ in 0..40 {
        if fits(duration) {
            break;
        }
        duration *= 1.25;
    }
    duration
}

/// The reference point's motion as if the tray stayed level (the path's,
/// or the line's).
#[derive(Clone, Copy, Debug)]
pub(super) struct LevelState {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    pub ended: bool,
}

/// The reference tray pose and its derivatives at one time (base frame).
#[derive(Clone, Copy, Debug)]
pub(super) struct RefState {
    /// The level point's motion (a stop or re-target starts from it).
    pub level: LevelState,
    /// The tray origin's position, velocity, acceleration.
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    /// The tray's orientation, angular velocity and acceleration.
    pub rotation: Matrix3<f64>,
    pub angular_velocity: Vector3<f64>,
    pub angular_acceleration: Vector3<f64>,
}

/// The path time at stream time `t` (s): the path starts at the second
/// command and is stretched to whole ticks by the plan's time scale.
pub(super) fn path_time(plan: &Plan, t: f64) -> f64 {
    ((t - plan.period) * plan.time_scale).clamp(0.0, plan.path.duration())
}

/// The level point's motion of `reference` at stream time `t`.
pub(super) fn level_at(plan: &Plan, reference: &Reference, t: f64) -> LevelState {
    match *reference {
        Reference::Plan => {
            let path = &plan.path;
            let tau = path_time(plan, t);
            let state = path.state_at(tau);
            // the path's motion in stream time; at rest before and after
            let moving = t > plan.period && tau < path.duration();
            let k = plan.time_scale;
            LevelState {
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
        Reference::Warp {
            start_time,
            tau,
            duration,
        } => {
            let k = plan.time_scale;
            let local = (t - start_time).max(0.0);
            let u = local / duration;
            let (step, integral, slope) = smoothstep(u);
            if u >= 1.0 {
                return path_motion(plan, tau + k * duration * 0.5, 0.0, 0.0, true);
            }
            path_motion(
                plan,
                tau + k * duration * (u - integral),
                k * (1.0 - step),
                -k * slope / duration,
                false,
            )
        }
        Reference::Line {
            origin,
            direction,
            start_time,
            profile,
        } => {
            let local = t - start_time;
            let [s, v, a, _] = profile.state_at(local);
            LevelState {
                position: origin + direction * s,
                velocity: direction * v,
                acceleration: direction * a,
                ended: local >= profile.duration(),
            }
        }
    }
}

/// The path's motion in stream time at path time `tau`, its rate `rate`
/// (path time per stream time, including the plan's time scale) and the
/// rate's derivative `slowing` (1/s).
fn path_motion(plan: &Plan, tau: f64, rate: f64, slowing: f64, ended: bool) -> LevelState {
    let state = plan.path.state_at(tau.min(plan.path.duration()));
    LevelState {
        position: state.position,
        velocity: state.velocity * rate,
        acceleration: state.acceleration * (rate * rate) + state.velocity * slowing,
        ended,
    }
}

/// The tray pose for a level state: on a tilting plan turned with its
/// acceleration about the payload's centre of mass.
fn pose(tilt: &TiltReference, state: &LevelState) -> (Vector3<f64>, Matrix3<f64>) {
    tilt.pose(&PathState {
        position: state.position,
        velocity: state.velocity,
        acceleration: state.acceleration,
        jerk: Vector3::zeros(),
    })
}

/// The reference at stream time `t`: a level tray at `level` orientation
/// moves with the level point (exact derivatives); a tilting one turns
/// with the acceleration, its derivatives the forward differences the
/// plan's stream is built from (`log(R[k+1] R[k]^T) / dt`).
pub(super) fn state_at(
    plan: &Plan,
    reference: &Reference,
    level_rotation: &Matrix3<f64>,
    t: f64,
) -> RefState {
    let level = level_at(plan, reference, t);
    match &plan.tilt_reference {
        None => RefState {
            level,
            position: level.position,
            velocity: level.velocity,
            acceleration: level.acceleration,
            rotation: *level_rotation,
            angular_velocity: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        },
        Some(tilt) => {
            let dt = plan.period;
            let (p0, r0) = pose(tilt, &level);
            let (p1, r1) = pose(tilt, &level_at(plan, reference, t + dt));
            let (p2, r2) = pose(tilt, &level_at(plan, reference, t + 2.0 * dt));
            let w0 = rotation_log(&(r1 * r0.transpose())) / dt;
            let w1 = rotation_log(&(r2 * r1.transpose())) / dt;
            RefState {
                level,
                position: p0,
                velocity: (p1 - p0) / dt,
                acceleration: (p2 - p1 * 2.0 + p0) / (dt * dt),
                rotation: r0,
                angular_velocity: w0,
                angular_acceleration: (w1 - w0) / dt,
            }
        }
    }
}
