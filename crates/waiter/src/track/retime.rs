//! Re-timing the plan at a bump: the part of a measurement's step along the
//! path is taken as the plan's time, not as an error to catch up.
//!
//! A bump moves the tray along its path as well as across it. Caught up, the
//! step along it asks the payload for acceleration it may not have a moment
//! later: the default move bumped back by -0.02 rad on joint 4, 5 or 6 at
//! 1.2 s caught up 3 mm while it cruised, then could not brake that speed
//! back while the plan braked at its margin (0.7; the filter's bound 0.85)
//! and ran 11.5 mm past the path's end, back there 0.8-1.1 s after the bump.
//! Where the path's velocity hardly changes over the step, or changes so
//! that the tray has less of the plan's acceleration to follow (a bump back
//! while the plan brakes or speeds up), the plan's time is moved instead
//! (ahead or back), so the reference is where the tray is; the path and its
//! verified profile are the same, only later or earlier.

use nalgebra::Vector3;

use super::reference::{level_at, plan_delay, Reference};
use super::Tracker;

/// A measurement's step of the tray (m) beyond what the commands moved it
/// (a bump; a lag moves it by about `a tau dt`, 5e-5 m at 2.5 m/s^2,
/// 0.02 s, 1 ms), above which its part along the path re-times the plan.
pub const RETIME_STEP: f64 = 2e-4;

/// No joint's step beyond the commands larger than this (rad): the tray's
/// step is below [`RETIME_STEP`] on any arm of less than 2 m reach, and is
/// not computed (the tick saves a Jacobian product).
pub const RETIME_JOINT_STEP: f64 = 1e-4;

/// The plan is re-timed only while the tray moves at least this fast along
/// the path (m/s): slower, a step along it is a long time.
pub const RETIME_SPEED: f64 = 0.02;

/// The most the reference's velocity may change by a re-timing (m/s): the
/// tray keeps its velocity through a bump, and a reference moving otherwise
/// would have to be caught up.
pub const RETIME_VELOCITY_CHANGE: f64 = 1e-3;

/// The most the reference's velocity may change by a re-timing that eases
/// the plan's acceleration (m/s): a bump back along the path while the
/// plan brakes (or speeds up) re-times it to where it moved faster (or
/// slower), and the tray then brakes (or speeds up) less than the plan to
/// follow it. Caught up instead, 11 of 196 bumps at 1.1-1.7 s of the
/// default move (0.005-0.02 rad, every joint, lag 0.02 s told), while it
/// braked at its margin, settled after 0.5 s (5 so re-timed); in a
/// blended corner, a -0.02 rad joint-2 bump took 0.55-0.57 s (0.18-0.20
/// s so re-timed).
pub const RETIME_EASING_CHANGE: f64 = 0.02;

/// The most one bump re-times the plan by (s).
pub const RETIME_LONGEST: f64 = 0.1;

/// Newton steps of the re-timing's search.
const RETIME_ITERATIONS: usize = 4;

impl Tracker<'_> {
    /// Re-time the followed plan at stream time `t` by the tray's `step`
    /// (m, base frame) beyond what the commands moved it: the plan's time
    /// where the path has moved by the step's part along it, if the path's
    /// velocity there is within [`RETIME_VELOCITY_CHANGE`] of now's, or
    /// within [`RETIME_EASING_CHANGE`] and changed against the plan's
    /// acceleration. A tilting plan is not re-timed (its tilt follows its time).
    /// Allocation-free.
    pub(super) fn retime(&mut self, t: f64, step: &Vector3<f64>) {
        let Reference::Plan { delay } = self.reference else {
            return;
        };
        if self.plan.tilt_reference.is_some() || step.norm() < RETIME_STEP {
            return;
        }
        let now = level_at(self.plan, &self.reference, t);
        let speed = now.velocity.norm();
        if now.ended || speed < RETIME_SPEED {
            return;
        }
        let tangent = now.velocity / speed;
        let along = step.dot(&tangent);
        // the stream time `s` of the unshifted plan where the path has
        // moved by `along` along the tangent (Newton from the straight
        // line's guess), within the plan's motion
        let plan = Reference::Plan { delay: 0.0 };
        let dt = self.plan.period;
        let first = dt;
        let last = dt + self.plan.path.duration() / self.plan.time_scale;
        let from = t - delay;
        let clamp = |s: f64| {
            s.clamp(from - RETIME_LONGEST, from + RETIME_LONGEST)
                .clamp(first, last)
        };
        let mut s = clamp(from + along / speed);
        for _ in 0..RETIME_ITERATIONS {
            let at = level_at(self.plan, &plan, s);
            let slope = at.velocity.dot(&tangent);
            if slope < RETIME_SPEED {
                break;
            }
            let off = (at.position - now.position).dot(&tangent) - along;
            s = clamp(s - off / slope);
        }
        let there = level_at(self.plan, &plan, s);
        // (the tray keeps its velocity: a reference that moves faster where
        // the plan brakes, or slower where it speeds up, asks for less of
        // the plan's acceleration to be followed)
        let change = there.velocity - now.velocity;
        let eases = change.dot(&now.acceleration) <= 0.0 && change.norm() <= RETIME_EASING_CHANGE;
        if change.norm() <= RETIME_VELOCITY_CHANGE || eases {
            self.reference = Reference::Plan { delay: t - s };
        }
        debug_assert!(plan_delay(&self.reference).is_finite());
    }
}
