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
    /// The plan's tray path, `delay` (s) behind the stream's time: a bump's
    /// step along the path re-times it (`retime` module) instead of being
    /// caught up.
    Plan { delay: f64 },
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
    /// `1 - S(u)`, `S` the septic smoothstep, so the tray's acceleration
    /// and its tilt move as smoothly as the plan's (a jerk-limited line
    /// would step the tilt's angular velocity at its jerk's corners).
    Warp {
        start_time: f64,
        tau: f64,
        duration: f64,
    },
    /// A tilting plan's re-target from rest: `distance` (m) along
    /// `direction` from `origin` over `duration` (s) from `start_time`, the
    /// position `distance G(u)`, `G` the nonic smoothstep, so that the
    /// tray's acceleration and its first two derivatives start and end at
    /// zero and its tilt turns without a step in its angular acceleration
    /// (a jerk-limited line steps the tilt's angular velocity at its jerk's
    /// corners: a re-target from rest ran 22 mm off at the filter's bound).
    Glide {
        origin: Vector3<f64>,
        direction: Vector3<f64>,
        start_time: f64,
        distance: f64,
        duration: f64,
    },
}

/// The nonic smoothstep `G(u) = 126u^5 - 420u^6 + 540u^7 - 315u^8 + 70u^9`
/// on `[0, 1]` and its first two derivatives; its first four vanish at
/// both ends.
fn glide(u: f64) -> (f64, f64, f64) {
    let u = u.clamp(0.0, 1.0);
    let v = 1.0 - u;
    let (u2, v2) = (u * u, v * v);
    (
        u2 * u2 * u * (126.0 + u * (-420.0 + u * (540.0 + u * (-315.0 + 70.0 * u)))),
        630.0 * u2 * u2 * v2 * v2,
        2520.0 * u2 * u * v2 * v * (1.0 - 2.0 * u),
    )
}

/// The septic smoothstep `S(u) = 35u^4 - 84u^5 + 70u^6 - 20u^7` on
/// `[0, 1]`, its integral from 0 and its first derivative. Its first three
/// derivatives vanish at both ends: the warped tray's snap, which turns
/// the tilt's angular acceleration, starts and ends as the plan's (the
/// quintic's third derivative steps there, a step in every joint's
/// acceleration when the stop starts).
fn smoothstep(u: f64) -> (f64, f64, f64) {
    let u = u.clamp(0.0, 1.0);
    let (u2, u3) = (u * u, u * u * u);
    let v = 1.0 - u;
    (
        u2 * u2 * (35.0 - 84.0 * u + 70.0 * u2 - 20.0 * u3),
        u2 * u3 * (7.0 - 14.0 * u + 10.0 * u2 - 2.5 * u3),
        140.0 * u3 * v * v * v,
    )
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

/// How far (s) `reference` runs the plan behind the stream's time (0 for a
/// maneuver).
pub(super) fn plan_delay(reference: &Reference) -> f64 {
    match *reference {
        Reference::Plan { delay } => delay,
        _ => 0.0,
    }
}

/// The level point's motion of `reference` at stream time `t`.
pub(super) fn level_at(plan: &Plan, reference: &Reference, t: f64) -> LevelState {
    match *reference {
        Reference::Plan { delay } => {
            let t = t - delay;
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
        Reference::Glide {
            origin,
            direction,
            start_time,
            distance,
            duration,
        } => {
            let local = t - start_time;
            let (g, slope, curvature) = glide(local / duration);
            LevelState {
                position: origin + direction * (distance * g),
                velocity: direction * (distance * slope / duration),
                acceleration: direction * (distance * curvature / (duration * duration)),
                ended: local >= duration,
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
        Some(tilt) => TiltWindow::new(plan, tilt, reference, t, level).state(plan.period),
    }
}

/// A tilting reference's poses at three consecutive ticks from a stream
/// time, and the rotations' logs between them: the reference there
/// ([`state_at`]), and the next tick's at the cost of one pose
/// ([`Self::advance`]) where `state_at` evaluates three. Allocation-free.
pub(super) struct TiltWindow {
    t: f64,
    level: LevelState,
    next_level: LevelState,
    poses: [(Vector3<f64>, Matrix3<f64>); 3],
    spins: [Vector3<f64>; 2],
}

impl TiltWindow {
    /// The window at stream time `t`, `level` the level state there.
    pub(super) fn new(
        plan: &Plan,
        tilt: &TiltReference,
        reference: &Reference,
        t: f64,
        level: LevelState,
    ) -> Self {
        let dt = plan.period;
        let next_level = level_at(plan, reference, t + dt);
        let poses = [
            pose(tilt, &level),
            pose(tilt, &next_level),
            pose(tilt, &level_at(plan, reference, t + 2.0 * dt)),
        ];
        let spins = [
            rotation_log(&(poses[1].1 * poses[0].1.transpose())) / dt,
            rotation_log(&(poses[2].1 * poses[1].1.transpose())) / dt,
        ];
        Self {
            t,
            level,
            next_level,
            poses,
            spins,
        }
    }

    /// The window one period later.
    pub(super) fn advance(&mut self, plan: &Plan, tilt: &TiltReference, reference: &Reference) {
        let dt = plan.period;
        self.t += dt;
        self.level = self.next_level;
        self.next_level = level_at(plan, reference, self.t + dt);
        let third = pose(tilt, &level_at(plan, reference, self.t + 2.0 * dt));
        self.poses = [self.poses[1], self.poses[2], third];
        self.spins = [
            self.spins[1],
            rotation_log(&(self.poses[2].1 * self.poses[1].1.transpose())) / dt,
        ];
    }

    /// The reference at the window's time (forward differences over `dt`).
    pub(super) fn state(&self, dt: f64) -> RefState {
        let [(p0, r0), (p1, _), (p2, _)] = self.poses;
        let [w0, w1] = self.spins;
        RefState {
            level: self.level,
            position: p0,
            velocity: (p1 - p0) / dt,
            acceleration: (p2 - p1 * 2.0 + p0) / (dt * dt),
            rotation: r0,
            angular_velocity: w0,
            angular_acceleration: (w1 - w0) / dt,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{glide, smoothstep};

    /// `df` is the derivative of `f` on `(0, 1)` (central differences,
    /// within `tolerance`).
    fn derivative_of(f: impl Fn(f64) -> f64, df: impl Fn(f64) -> f64, tolerance: f64) {
        let h = 1e-5;
        for k in 1..100 {
            let u = k as f64 / 100.0;
            let numeric = (f(u + h) - f(u - h)) / (2.0 * h);
            assert!(
                (numeric - df(u)).abs() < tolerance,
                "{u}: {numeric} vs {}",
                df(u)
            );
        }
    }

    /// The first two derivatives of `f` at both ends of `[0, 1]` (one-sided
    /// differences over `d`), within `first` and `second`.
    fn flat_at_the_ends(f: impl Fn(f64) -> f64, d: f64, first: f64, second: f64) {
        for u in [0.0, 1.0] {
            let d = if u == 0.0 { d } else { -d };
            let (a, b, c) = (f(u), f(u + d), f(u + 2.0 * d));
            assert!(((b - a) / d).abs() < first, "first derivative at {u}");
            assert!(
                ((c - 2.0 * b + a) / (d * d)).abs() < second,
                "second at {u}"
            );
        }
    }

    /// The nonic glide: 0 to 1, its slope and curvature the derivatives of
    /// its value and slope, its slope, curvature and the next two
    /// derivatives vanishing at both ends.
    #[test]
    fn the_glide_is_smooth_to_its_fourth_derivative_at_both_ends() {
        assert_eq!(glide(0.0), (0.0, 0.0, 0.0));
        let (g, slope, curvature) = glide(1.0);
        assert!((g - 1.0).abs() < 1e-12 && slope.abs() < 1e-12 && curvature.abs() < 1e-12);
        derivative_of(|u| glide(u).0, |u| glide(u).1, 1e-7);
        derivative_of(|u| glide(u).1, |u| glide(u).2, 1e-6);
        // the curvature's first two derivatives (the third and fourth)
        flat_at_the_ends(|u| glide(u).2, 1e-3, 1e-2, 30.0);
    }

    /// The septic smoothstep: 0 to 1, its integral 1/2 over `[0, 1]`, its
    /// slope the derivative of its value and its value the derivative of
    /// its integral, and its second and third derivatives vanishing at both
    /// ends (the warped stop starts and ends with the plan's snap), which
    /// the quintic's third does not.
    #[test]
    fn the_smoothstep_is_smooth_to_its_third_derivative_at_both_ends() {
        assert_eq!(smoothstep(0.0), (0.0, 0.0, 0.0));
        let (s, integral, slope) = smoothstep(1.0);
        assert!((s - 1.0).abs() < 1e-15 && (integral - 0.5).abs() < 1e-15 && slope == 0.0);
        derivative_of(|u| smoothstep(u).0, |u| smoothstep(u).2, 1e-8);
        derivative_of(|u| smoothstep(u).1, |u| smoothstep(u).0, 1e-8);
        // the slope's first two derivatives (the second and third)
        flat_at_the_ends(|u| smoothstep(u).2, 1e-4, 1e-4, 0.5);
        // the quintic's third derivative is 60 at 0
        let quintic = |u: f64| 30.0 * u * u * (1.0 - u) * (1.0 - u);
        let d = 1e-4;
        let third = (quintic(2.0 * d) - 2.0 * quintic(d) + quintic(0.0)) / (d * d);
        assert!((third - 60.0).abs() < 0.5, "{third}");
    }
}
