//! Screening the tilting search's candidates without streaming them
//! (issue 25). A candidate differs from the last streamed one only in its
//! timing along the same path (its caps), and the arm's resolved rate
//! `dq = P(q) V + n(q)` (the damped pseudo-inverse `P` of the Jacobian and
//! the null-space pull `n`) changes little between two configurations at the
//! same point of the path. So the streamed *base* records `P` and `n` at
//! every tick against the distance travelled along the path, and a
//! candidate's commands are predicted as `P(s) V + n(s)` from its own
//! feed-forward twist `V` (the same poses the stream follows), with `P` and
//! `n` interpolated at its distance `s`; joint velocity, acceleration and
//! jerk then follow from the robot's differences of those commands, as the
//! verifier takes them.
//!
//! A prediction costs a pose and a `7 x 6` product per tick, against a
//! forward kinematics, a Jacobian and a factorisation for the stream and
//! the same again for its verification. It is not a proof: the search
//! keeps the candidate the screen finds shortest, streams and verifies it
//! in full ([`crate::level::plan_from_stage`]), and screens again about the
//! verified one when the two differ.
//!
//! # Limitations
//! - The configuration at a point of the path depends on the tray's tilt
//!   there, which differs from candidate to candidate: the prediction is
//!   exact at the base's own caps and drifts with the distance from them
//!   (about 1% of a joint limit for the default move's neighbouring
//!   candidates).
//! - The stream's feedback terms (its tracking error of about a micrometre)
//!   are left out.

use nalgebra::{Matrix3, Vector3, Vector6};
use waiter_kinematics::{JointLimits, ResolvedRate};

use crate::error::Result;
use crate::verify::Reference;

/// The arm's resolved rate along a streamed base, tick by tick, against the
/// distance travelled along the path.
#[derive(Clone, Debug, Default)]
pub(crate) struct Linearization {
    dof: usize,
    /// The distance along the path (m) at each recorded tick, non-decreasing.
    progress: Vec<f64>,
    /// Per recorded tick, `P` row by row (`dof x 6`), then `n` (`dof`).
    maps: Vec<f64>,
}

impl Linearization {
    /// An empty record for an arm of `dof` joints.
    pub fn new(dof: usize) -> Self {
        Self {
            dof,
            progress: Vec::new(),
            maps: Vec::new(),
        }
    }

    /// Ticks recorded.
    pub fn len(&self) -> usize {
        self.progress.len()
    }

    /// Record a tick: at distance `progress` the rate, linearized at the
    /// tick's configuration, made the command `dq` of the feed-forward
    /// twist `twist` (and the stream's feedback, which stays in `n`).
    pub fn push(
        &mut self,
        progress: f64,
        rate: &ResolvedRate,
        twist: &Vector6<f64>,
        dq: &[f64],
    ) -> Result<()> {
        let n = self.dof;
        let start = self.maps.len();
        self.maps.resize(start + n * 7, 0.0);
        rate.pseudo_inverse_matrix(&mut self.maps[start..start + n * 6])?;
        let (rows, null) = self.maps[start..].split_at_mut(n * 6);
        for ((row, out), v) in rows.chunks_exact(6).zip(null.iter_mut()).zip(dq) {
            let predicted: f64 = row.iter().zip(twist.iter()).map(|(p, t)| p * t).sum();
            *out = v - predicted;
        }
        self.progress.push(progress);
        Ok(())
    }

    /// `dq = P(s) twist + n(s)` with `P` and `n` interpolated linearly at
    /// distance `s`, from the recorded tick `hint` on (the index found is
    /// returned, for the next call: distances only grow along a stream).
    fn predict(&self, s: f64, hint: usize, twist: &Vector6<f64>, dq: &mut [f64]) -> usize {
        let last = self.progress.len() - 1;
        let mut i = hint.min(last);
        while i < last && self.progress[i + 1] <= s {
            i += 1;
        }
        let (a, b, w) = if i == last {
            (last, last, 0.0)
        } else {
            let span = self.progress[i + 1] - self.progress[i];
            let w = if span > 0.0 {
                ((s - self.progress[i]) / span).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (i, i + 1, w)
        };
        let n = self.dof;
        let stride = n * 7;
        let (ma, mb) = (
            &self.maps[a * stride..(a + 1) * stride],
            &self.maps[b * stride..(b + 1) * stride],
        );
        let (pa, na) = ma.split_at(n * 6);
        let (pb, nb) = mb.split_at(n * 6);
        let t = twist.as_slice();
        for ((((out, ra), rb), za), zb) in dq
            .iter_mut()
            .zip(pa.chunks_exact(6))
            .zip(pb.chunks_exact(6))
            .zip(na)
            .zip(nb)
        {
            let mut va = *za;
            let mut vb = *zb;
            for axis in 0..6 {
                va += ra[axis] * t[axis];
                vb += rb[axis] * t[axis];
            }
            *out = va + w * (vb - va);
        }
        i
    }
}

/// The largest joint usage of a stream (velocity, acceleration and jerk as
/// the robot differentiates the commands, each over its limit), with the
/// joint (0-based) and the quantity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct JointUsage {
    /// The largest share of a limit.
    pub usage: f64,
    /// Its joint (0-based).
    pub joint: usize,
    /// 0 velocity, 1 acceleration, 2 jerk.
    pub quantity: usize,
    /// The largest share of each: velocity, acceleration, jerk (over the
    /// joints).
    pub by_quantity: [f64; 3],
}

impl JointUsage {
    fn none() -> Self {
        Self {
            usage: 0.0,
            joint: 0,
            quantity: 0,
            by_quantity: [0.0; 3],
        }
    }

    /// The largest of the velocity and acceleration shares: what the snap
    /// moves (the jerk's share follows the crackle).
    pub fn motion(&self) -> f64 {
        self.by_quantity[0].max(self.by_quantity[1])
    }
}

/// Running joint usage of commands as they come, the robot's backward
/// differences at the period (as [`crate::verify::verify`] takes them).
struct UsageMeter {
    /// Per joint, `1 / limit` of velocity, acceleration, jerk.
    inverse: Vec<[f64; 3]>,
    period: f64,
    previous: Vec<f64>,
    previous_acceleration: Vec<f64>,
    /// Per joint, the largest share of velocity, acceleration, jerk so far.
    most: Vec<[f64; 3]>,
    /// The largest share of any so far.
    worst: f64,
}

impl UsageMeter {
    fn new(limits: &[JointLimits], period: f64) -> Self {
        let n = limits.len();
        Self {
            inverse: limits
                .iter()
                .map(|l| [1.0 / l.velocity, 1.0 / l.acceleration, 1.0 / l.jerk])
                .collect(),
            period,
            previous: vec![0.0; n],
            previous_acceleration: vec![0.0; n],
            most: vec![[0.0; 3]; n],
            worst: 0.0,
        }
    }

    fn add(&mut self, dq: &[f64]) {
        let rate = 1.0 / self.period;
        let mut worst = self.worst;
        let mut finite = true;
        for ((((&v, previous), previous_acceleration), inverse), most) in dq
            .iter()
            .zip(&mut self.previous)
            .zip(&mut self.previous_acceleration)
            .zip(&self.inverse)
            .zip(&mut self.most)
        {
            let a = (v - *previous) * rate;
            let j = (a - *previous_acceleration) * rate;
            let u = [
                (v * inverse[0]).abs(),
                (a * inverse[1]).abs(),
                (j * inverse[2]).abs(),
            ];
            finite &= v.is_finite();
            for q in 0..3 {
                most[q] = most[q].max(u[q]);
                worst = worst.max(u[q]);
            }
            *previous = v;
            *previous_acceleration = a;
        }
        // a command that is not a number is over every limit
        self.worst = if finite { worst } else { f64::INFINITY };
        if !finite {
            for most in &mut self.most {
                *most = [f64::INFINITY; 3];
            }
        }
    }

    fn usage(&self) -> JointUsage {
        let mut out = JointUsage::none();
        for (i, most) in self.most.iter().enumerate() {
            for (q, &u) in most.iter().enumerate() {
                out.by_quantity[q] = out.by_quantity[q].max(u);
                if u > out.usage {
                    out.usage = u;
                    out.joint = i;
                    out.quantity = q;
                }
            }
        }
        out
    }
}

/// The joint usage of a streamed plan's commands (`ticks x dof`, row by
/// row).
#[cfg(test)]
pub(crate) fn stream_usage(velocities: &[f64], limits: &[JointLimits], period: f64) -> JointUsage {
    let mut meter = UsageMeter::new(limits, period);
    for dq in velocities.chunks_exact(limits.len().max(1)) {
        meter.add(dq);
    }
    meter.usage()
}

/// The distance along the path at each of the reference's ticks `1..=steps
/// + 1`, by the chords between the ticks' path points.
pub(crate) struct Progress {
    last: Vector3<f64>,
    distance: f64,
}

impl Progress {
    /// At the path's start.
    pub fn new(reference: &Reference) -> Self {
        Self {
            last: reference.path.position(reference.time(1)),
            distance: 0.0,
        }
    }

    /// The distance at `tick` (called for ticks in increasing order).
    pub fn at(&mut self, reference: &Reference, tick: usize) -> f64 {
        let p = reference.path.position(reference.time(tick));
        self.distance += (p - self.last).norm();
        self.last = p;
        self.distance
    }
}

/// A turn from one tick to the next below this sine (0.01, about half a
/// degree) takes the series of `theta / sin(theta)` (its error, `sin^6`, is
/// below 1e-12) instead of the general rotation logarithm.
const SMALL_TURN: f64 = 0.01;

/// The feed-forward twist from one tick's pose to the next's, as the
/// stream takes it (linear then angular, world frame).
pub(crate) fn feed_forward(
    now: &(Vector3<f64>, Matrix3<f64>),
    next: &(Vector3<f64>, Matrix3<f64>),
    period: f64,
    tilting: bool,
) -> Vector6<f64> {
    let linear = (next.0 - now.0) / period;
    let angular = if tilting {
        let turn = next.1 * now.1.transpose();
        let v = Vector3::new(
            turn[(2, 1)] - turn[(1, 2)],
            turn[(0, 2)] - turn[(2, 0)],
            turn[(1, 0)] - turn[(0, 1)],
        );
        let sin2 = 0.25 * v.norm_squared();
        if sin2 < SMALL_TURN * SMALL_TURN {
            // theta / sin(theta) = 1 + sin^2 / 6 + 3 sin^4 / 40 + O(sin^6)
            v * (0.5 * (1.0 + sin2 / 6.0 + 0.075 * sin2 * sin2) / period)
        } else {
            waiter_kinematics::rotation_log(&turn) / period
        }
    } else {
        Vector3::zeros()
    };
    Vector6::new(
        linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
    )
}

/// The predicted joint usage of a candidate's stream on `base`: its
/// commands `P(s) V + n(s)` at each tick, command 0 and the two after the
/// path at rest as in the stream. Stops once the usage passes `stop_above`
/// (the result is then a lower bound of the whole stream's).
pub(crate) fn screen(
    base: &Linearization,
    reference: &Reference,
    limits: &[JointLimits],
    stop_above: f64,
) -> JointUsage {
    let n = limits.len();
    let mut meter = UsageMeter::new(limits, reference.period);
    let mut dq = vec![0.0; n];
    meter.add(&dq);
    if base.len() == 0 {
        return JointUsage {
            usage: f64::INFINITY,
            ..JointUsage::none()
        };
    }
    let tilting = reference.tilt.is_some();
    // one path state a tick: its pose and its distance along the path
    let pose_at = |tick: usize| {
        let state = reference.path.state_at(reference.time(tick));
        let pose = match &reference.tilt {
            Some(tilt) => tilt.pose(&state),
            None => (state.position, reference.start.rotation),
        };
        (pose, state.position)
    };
    let (mut now, mut point) = pose_at(1);
    let mut s = 0.0;
    let mut hint = 0;
    for k in 1..=reference.steps {
        let (next, next_point) = pose_at(k + 1);
        let twist = feed_forward(&now, &next, reference.period, tilting);
        hint = base.predict(s, hint, &twist, &mut dq);
        meter.add(&dq);
        if meter.worst > stop_above {
            return meter.usage();
        }
        s += (next_point - point).norm();
        (now, point) = (next, next_point);
    }
    dq.fill(0.0);
    meter.add(&dq);
    meter.add(&dq);
    meter.usage()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn the_turn_series_agrees_with_the_rotation_logarithm() {
        let axis = Vector3::new(0.3, -0.7, 0.2).normalize();
        let start = *Rotation3::from_euler_angles(0.2, -0.1, 0.4).matrix();
        for angle in [1e-9, 1e-6, 1e-3, 5e-3, 0.0099, 0.02, 0.5] {
            let turn =
                *Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle).matrix();
            let now = (Vector3::zeros(), start);
            let next = (Vector3::new(1e-3, 0.0, 0.0), turn * start);
            let twist = feed_forward(&now, &next, 1e-3, true);
            let exact = waiter_kinematics::rotation_log(&turn) / 1e-3;
            let angular = Vector3::new(twist[3], twist[4], twist[5]);
            assert!(
                // (the product of the two orientations rounds at 1e-16)
                (angular - exact).norm() <= 1e-12 * exact.norm() + 1e-12,
                "{angle}: {angular} against {exact}"
            );
            assert!((twist[0] - 1.0).abs() < 1e-12);
        }
        // a level tray: no turn
        let level = feed_forward(
            &(Vector3::zeros(), start),
            &(Vector3::x(), start),
            0.5,
            false,
        );
        assert_eq!(level, Vector6::new(2.0, 0.0, 0.0, 0.0, 0.0, 0.0));
    }

    #[test]
    fn the_usage_is_the_robots_differences_over_the_limits() {
        let limit = JointLimits {
            lower: -1.0,
            upper: 1.0,
            velocity: 2.0,
            acceleration: 10.0,
            jerk: 1000.0,
        };
        let limits = [
            limit,
            JointLimits {
                velocity: 1.0,
                ..limit
            },
        ];
        let period = 0.01;
        // joint 0: 0, 0.05, 0.15 -> accelerations 5, 10; jerks 500, 500
        // joint 1: 0, 0.9, 0.9 -> velocity 0.9 of 1, acceleration 90, jerk 9000
        let commands = [0.0, 0.0, 0.05, 0.9, 0.15, 0.9];
        let usage = stream_usage(&commands, &limits, period);
        assert!((usage.by_quantity[0] - 0.9).abs() < 1e-12);
        assert!((usage.by_quantity[1] - 9.0).abs() < 1e-9);
        assert!((usage.by_quantity[2] - 9.0).abs() < 1e-9);
        assert_eq!((usage.joint, usage.quantity), (1, 1));
        assert!((usage.usage - 9.0).abs() < 1e-9);
        assert!((usage.motion() - 9.0).abs() < 1e-9);
        let only_first = stream_usage(&[0.0, 0.05, 0.15], &limits[..1], period);
        assert!(
            (only_first.by_quantity[1] - 1.0).abs() < 1e-12,
            "{only_first:?}"
        );
        assert!(
            (only_first.by_quantity[2] - 0.5).abs() < 1e-9,
            "{only_first:?}"
        );
        // a command that is not a number is over every limit
        let nan = stream_usage(&[0.0, f64::NAN, 0.0], &limits[..1], period);
        assert_eq!(nan.usage, f64::INFINITY);
    }
}
