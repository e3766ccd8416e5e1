//! Every object a tracker's tray carries, judged at its place: the tray's
//! motion carried to each object's frame (its origin moves as the tray's
//! point there, `a + al x r + w x (w x r)` with `r = R offset`, its axes
//! `R in_tray`), each through its own balance condition, as the verifier
//! judges a plan ([`crate::verify`]). One payload at the tray's origin is
//! the tray's own motion, to the last bit (`r = 0`).
//!
//! Allocation-free: every function loops over the plan's objects, placed
//! once per orientation into buffers the tracker owns.

use nalgebra::{Matrix3, Vector3, Vector6};
use waiter_stability::TrayMotion;

use super::reference::RefState;
use super::Tracker;
use crate::plan::Plan;

/// The point a tracker's corrections turn the tray about (tray frame, m):
/// on a level plan the common centre of mass of the objects carried (each
/// one's mass at its own centre of mass, at its place), or the tray's
/// origin when an object's parts are unknown (its rotation terms are then
/// not judged either); on a tilting plan the tray's origin (its reference
/// turns all the time, and an arm lagging it, untold, shows the tracker an
/// orientation error at every tick: turned about the centre of mass, 26 of
/// 672 bumped runs of the default tilted move through an untold lag
/// exceeded 0.85 and 504 settled after 0.5 s, against 21 and 337 about the
/// origin).
pub(super) fn pivot(plan: &Plan) -> Vector3<f64> {
    if plan.tilt_reference.is_some() {
        return Vector3::zeros();
    }
    match crate::carried::common_centre_of_mass(&plan.carried) {
        Ok(centre) if centre.iter().all(|c| c.is_finite()) => centre,
        _ => Vector3::zeros(),
    }
}

/// The rows of a rotation, as [`TrayMotion::from_world`] takes them.
fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

impl Tracker<'_> {
    /// Place every object for the tray orientation `rotation` (base frame):
    /// its axes `rotation in_tray` and its lever `rotation offset`, read by
    /// [`Self::carried_motion`] until the next call.
    pub(super) fn place_objects(&mut self, rotation: &Matrix3<f64>) {
        for (i, c) in self.plan.carried.iter().enumerate() {
            self.object_frames[i] = rows(&(rotation * c.in_tray));
            self.object_levers[i] = rotation * c.offset;
        }
    }

    /// [`Self::place_objects`] at the reference's orientation, and every
    /// object's motion under the reference's alone, which [`Self::room`]
    /// adds to.
    pub(super) fn place_reference(&mut self, reference: &RefState) {
        self.place_objects(&reference.rotation);
        for i in 0..self.plan.carried.len() {
            self.object_base[i] = self.carried_motion(
                i,
                &reference.acceleration,
                &reference.angular_velocity,
                &reference.angular_acceleration,
            );
        }
    }

    /// `R^T v` for object `i`'s placed axes `R`.
    fn to_object(&self, i: usize, v: &Vector3<f64>) -> [f64; 3] {
        let f = &self.object_frames[i];
        let mut out = [0.0; 3];
        for (j, o) in out.iter_mut().enumerate() {
            *o = f[0][j] * v.x + f[1][j] * v.y + f[2][j] * v.z;
        }
        out
    }

    /// Object `i`'s payload-frame motion (as placed by
    /// [`Self::place_objects`]) when the tray accelerates at `a` (linear,
    /// at the tray's origin, base frame) and `al`, turning at `w`; the
    /// rotation terms are dropped for an object whose mass distribution is
    /// unknown (as the verifier drops them).
    pub(super) fn carried_motion(
        &self,
        i: usize,
        a: &Vector3<f64>,
        w: &Vector3<f64>,
        al: &Vector3<f64>,
    ) -> TrayMotion {
        let c = &self.plan.carried[i];
        let r = &self.object_levers[i];
        let at = a + al.cross(r) + w.cross(&w.cross(r));
        let (w, al) = if c.balance.mass_distribution().is_some() {
            (*w, *al)
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        TrayMotion::from_world(
            &self.object_frames[i],
            at.into(),
            w.into(),
            al.into(),
            c.balance.region().gravity(),
        )
    }

    /// Object `i`'s motion under a command whose tray twist is `twist`,
    /// from the previous command's twist `before` and velocity product
    /// `bias` (the robot differentiates commands at the period), the
    /// objects placed by [`Self::place_objects`].
    pub(super) fn command_motion(
        &self,
        i: usize,
        twist: &Vector6<f64>,
        before: &Vector6<f64>,
        bias: &Vector6<f64>,
    ) -> TrayMotion {
        let a = (twist - before) / self.plan.period + bias;
        self.carried_motion(
            i,
            &Vector3::new(a[0], a[1], a[2]),
            &Vector3::new(twist[3], twist[4], twist[5]),
            &Vector3::new(a[3], a[4], a[5]),
        )
    }

    /// Every object within the payload bound under the command of tray
    /// twist `twist`.
    pub(super) fn admits(
        &self,
        twist: &Vector6<f64>,
        before: &Vector6<f64>,
        bias: &Vector6<f64>,
    ) -> bool {
        let bound = self.settings.payload_bound;
        (0..self.plan.carried.len()).all(|i| {
            self.plan.carried[i]
                .balance
                .evaluate(&self.command_motion(i, twist, before, bias))
                .is_ok_and(|s| s.within(bound).is_ok())
        })
    }

    /// The command's verdict over the objects: the largest tipping usage,
    /// the largest sliding usage (when some object's friction is known)
    /// and whether every object is within the payload bound. An object
    /// whose condition cannot be evaluated counts as infinitely loaded.
    pub(super) fn judge(
        &self,
        twist: &Vector6<f64>,
        before: &Vector6<f64>,
        bias: &Vector6<f64>,
    ) -> (f64, Option<f64>, bool) {
        let bound = self.settings.payload_bound;
        let mut tipping = 0.0f64;
        let mut sliding: Option<f64> = None;
        let mut within = true;
        for (i, c) in self.plan.carried.iter().enumerate() {
            match c
                .balance
                .evaluate(&self.command_motion(i, twist, before, bias))
            {
                Ok(state) => {
                    // (NaN propagates: `max` would drop it)
                    tipping = if state.tipping_usage.is_nan() || state.tipping_usage > tipping {
                        state.tipping_usage
                    } else {
                        tipping
                    };
                    if let Some(s) = state.sliding_usage {
                        sliding =
                            Some(sliding.map_or(s, |m| if s.is_nan() || s > m { s } else { m }));
                    }
                    within &= state.within(bound).is_ok();
                }
                Err(_) => {
                    tipping = f64::INFINITY;
                    within = false;
                }
            }
        }
        (tipping, sliding, within)
    }

    /// How far along from the command of twist `from` to that of `to` every
    /// object stays within the payload bound (closed-form per object at
    /// `from`'s angular velocity, the smallest over the objects); `None`
    /// when `from` itself puts an object outside.
    pub(super) fn admitted_along(
        &self,
        from: &Vector6<f64>,
        to: &Vector6<f64>,
        before: &Vector6<f64>,
        bias: &Vector6<f64>,
    ) -> Option<f64> {
        let bound = self.settings.payload_bound;
        let mut s = 1.0f64;
        for (i, c) in self.plan.carried.iter().enumerate() {
            let start = self.command_motion(i, from, before, bias);
            let end = self.command_motion(i, to, before, bias);
            let mut da = [0.0; 3];
            let mut dal = [0.0; 3];
            for k in 0..3 {
                da[k] = end.acceleration[k] - start.acceleration[k];
                dal[k] = end.angular_acceleration[k] - start.angular_acceleration[k];
            }
            s = s.min(c.balance.step_within(&start, da, dal, bound)?);
        }
        Some(s)
    }

    /// How much of the tray acceleration `step` (base frame, m/s^2; the
    /// same at every point of the tray) every object admits on top of the
    /// reference's motion plus `shift` (base frame), as placed by
    /// [`Self::place_reference`]: the smallest share over the objects, in
    /// `[0, 1]`.
    pub(super) fn room(&self, shift: &Vector3<f64>, step: &Vector3<f64>) -> f64 {
        let bound = self.settings.payload_bound;
        let mut s = 1.0f64;
        for (i, c) in self.plan.carried.iter().enumerate() {
            let mut base = self.object_base[i];
            if *shift != Vector3::zeros() {
                let d = self.to_object(i, shift);
                for (a, d) in base.acceleration.iter_mut().zip(d) {
                    *a += d;
                }
            }
            s = s.min(
                c.balance
                    .step(&base, self.to_object(i, step), [0.0; 3], bound),
            );
        }
        s
    }

    /// The largest level-tray acceleration along `u` (base frame, unit)
    /// every object admits at `bound` of its static limits (m/s^2).
    pub(super) fn limit_along(&self, u: &Vector3<f64>, bound: f64) -> f64 {
        let mut limit = f64::INFINITY;
        for (i, c) in self.plan.carried.iter().enumerate() {
            // (the first object's rotation as the plan states it)
            let to_payload = if i == 0 {
                self.plan.base_to_payload
            } else {
                (self.plan.start_rotation * c.in_tray).transpose()
            };
            let p = to_payload * u * super::PROBE;
            limit =
                limit.min(super::PROBE * c.balance.level_step([0.0; 3], [p.x, p.y, p.z], bound));
        }
        limit
    }
}
