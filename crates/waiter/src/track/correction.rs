//! The tracker's command from the reference's motion and the corrections,
//! with the corrections' share of every joint's speed bounded, and the
//! tray's lean into a correction the payload refuses on a level tray.

use nalgebra::{Vector3, Vector6};

use super::Tracker;
use crate::error::Result;

/// The share of each joint's velocity limit the corrections (position and
/// orientation, beyond the reference's own motion) may ask of it.
///
/// Near a singularity the pseudo-inverse turns a small tray error into
/// large joint velocities: at the end of a 0.4 m outward move, the arm
/// stretched to 0.017 as its Jacobian's smallest singular value (0.15 and
/// more on the default move), a 0.01 rad joint-2 bump asked joints 2, 4
/// and 6 for 2 rad/s of correction; through a 0.02 s lag the arm passed
/// the stretched elbow and lost the payload. Bounded, a correction along
/// a direction the arm hardly moves in is slow instead.
pub const CORRECTION_JOINT_SHARE: f64 = 0.25;

/// How far ahead (s) the lean looks at the reference's acceleration: a
/// lean the plan will not carry this long is turned back in time. At 0.24
/// s the blended corner's late bumps settled within 0.50 s. Leaned by a
/// fixed 0.04 rad whenever a correction was refused, a tray leaned into
/// the corner's speed-up was still leaned when the plan braked, and a bump
/// at 0.2 s settled after 1.41-1.50 s (within 0.26 s level).
pub const LEAN_LOOKAHEAD: f64 = 0.24;

/// The reference's acceleration is looked at this many times over
/// [`LEAN_LOOKAHEAD`] (and now).
pub const LEAN_SAMPLES: usize = 6;

impl Tracker<'_> {
    /// The lean (a rotation vector, base frame, rad) of a level tray into
    /// the horizontal part of `refused`, the correction's acceleration the
    /// payload refuses (m/s^2), at reference time `t` with the reference's
    /// acceleration `now`: the tray's normal turns towards it by the tilt
    /// whose gravity carries it, at most
    /// [`TrackerSettings::lean_share`](super::TrackerSettings) times the
    /// tilt that carries the reference's acceleration along it at each of
    /// [`LEAN_SAMPLES`] instants over [`LEAN_LOOKAHEAD`], plus the angle
    /// the orientation correction turns back in that time (`al tau^2 / 8`
    /// at its braking-aware rate). Small angles: the tilt `phi` carries
    /// `g phi`. Allocation-free.
    pub(super) fn lean(&self, t: f64, now: &Vector3<f64>, refused: &Vector3<f64>) -> Vector3<f64> {
        let horizontal = Vector3::new(refused.x, refused.y, 0.0);
        let size = horizontal.norm();
        let share = self.settings.lean_share;
        if !(size > 0.0 && share > 0.0) {
            return Vector3::zeros();
        }
        let towards = horizontal / size;
        let g = self.plan.balance.region().gravity();
        let turn = self.settings.turn_for(self.plan);
        let mut most = size / g;
        for k in 0..=LEAN_SAMPLES {
            let tau = LEAN_LOOKAHEAD * k as f64 / LEAN_SAMPLES as f64;
            let a = if k == 0 {
                *now
            } else {
                super::reference::state_at(self.plan, &self.reference, &self.level, t + tau)
                    .acceleration
            };
            most = most.min(share * a.dot(&towards).max(0.0) / g + turn * tau * tau / 8.0);
            if most <= 0.0 {
                return Vector3::zeros();
            }
        }
        // (the normal `z + phi x z` turned towards `towards`)
        Vector3::z().cross(&towards) * most
    }

    /// The tracker's command into `dq`: the resolved rate of the
    /// reference's twist plus the corrections' `correction`, the
    /// corrections' joint velocities (`J+ correction`, the pseudo-inverse
    /// being linear) scaled down together so that none exceeds
    /// [`CORRECTION_JOINT_SHARE`] of its joint's velocity limit.
    /// Allocation-free.
    pub(super) fn resolve(
        &mut self,
        q: &[f64],
        reference: &Vector6<f64>,
        correction: &Vector6<f64>,
        dq: &mut [f64],
    ) -> Result<()> {
        self.rate
            .solve(q, &(reference + correction), &self.rest, dq)?;
        self.rate.pseudo_inverse(correction, &mut self.scratch)?;
        let scale = self
            .chain
            .joints()
            .iter()
            .zip(&self.scratch)
            .map(|(joint, c)| {
                let most = CORRECTION_JOINT_SHARE * joint.limits.velocity;
                if c.abs() > most {
                    most / c.abs()
                } else {
                    1.0
                }
            })
            .fold(1.0, f64::min);
        if scale < 1.0 {
            for (d, c) in dq.iter_mut().zip(&self.scratch) {
                *d -= (1.0 - scale) * c;
            }
        }
        Ok(())
    }
}
