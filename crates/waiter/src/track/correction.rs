//! The tracker's command from the reference's motion and the corrections,
//! with the corrections' share of every joint's speed bounded.

use nalgebra::Vector6;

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

impl Tracker<'_> {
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
