//! What a [`Tracker`] is asked besides its ticks: a safe stop and a
//! re-target, each a new reference from the reference's state.

use nalgebra::Vector3;
use waiter_mintime::{LineState, StateLimits, StateTrajectory};

use super::reference::{self, Reference};
use super::{check_time, round_ms, Maneuver, Tracker, LINE_TOLERANCE};
use crate::error::{Result, WaiterError};

impl Tracker<'_> {
    /// Stop at stream time `t`: from the reference's state there (moving
    /// and accelerating), the time-optimal jerk-limited stop along its
    /// direction of motion, within the payload's limits along it at the
    /// plan's margin and the plan's jerk cap. Closed-form, allocation-free;
    /// later ticks follow it and then hold its end. A tilting plan instead
    /// slows along its own path (its time warped smoothly to rest, within
    /// the plan's acceleration, jerk and snap caps: a search over about a
    /// thousand path evaluations, allocation-free), so that its tilt stays
    /// as smooth as the plan's.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] for a non-finite time.
    pub fn stop(&mut self, t: f64) -> Result<Maneuver> {
        self.check_maneuver_time(t)?;
        if let (Some(_), Reference::Plan) = (&self.plan.tilt_reference, &self.reference) {
            // a tilting plan slows along its own path, as smoothly as it
            // moves (its tilt follows)
            let tau = reference::path_time(self.plan, t);
            let duration = reference::warp_duration(
                self.plan,
                tau,
                self.plan.limits.braking,
                self.plan.jerk_cap,
                self.plan
                    .tilt
                    .as_ref()
                    .map_or(self.plan.jerk_cap * 10.0, |r| r.snap),
            );
            // (the path ends at rest: a stop never runs past it)
            let remaining = (self.plan.path.duration() - tau) / self.plan.time_scale;
            let duration = duration.min(2.0 * remaining).max(self.plan.period);
            let from = self.plan.path.position(tau);
            self.reference = Reference::Warp {
                start_time: t,
                tau,
                duration,
            };
            self.stopping = true;
            let to = self.reference_at(t + duration).level.position;
            return Ok(Maneuver {
                start_time: t,
                duration,
                distance: (to - from).norm(),
                limits: (self.plan.limits.speed_up, self.plan.limits.braking),
            });
        }
        let now = self.reference_at(t).level;
        let speed = now.velocity.norm();
        let direction = if speed > 0.0 {
            now.velocity / speed
        } else if now.acceleration.norm() > 0.0 {
            now.acceleration.normalize()
        } else {
            Vector3::x()
        };
        let start = LineState {
            position: 0.0,
            velocity: speed,
            acceleration: now.acceleration.dot(&direction),
        };
        let (limits, used) = self.line_limits(&direction, &start);
        let profile = waiter_mintime::stop(start, &limits).map_err(planner)?;
        let maneuver = self.follow(t, now.position, direction, profile, used);
        self.stopping = true;
        Ok(maneuver)
    }

    /// [`Self::retarget`] to `offset` (m) from the plan's start tray
    /// position, the errors naming it as given, as `name` (`target [0, 0.7,
    /// 0] refused: ...`), not as the base-frame point the tracker was asked:
    /// what `waiter track`, `simulate` and Python report.
    ///
    /// # Errors
    /// As [`Self::retarget`].
    pub fn retarget_from_start(
        &mut self,
        t: f64,
        offset: [f64; 3],
        name: &'static str,
    ) -> Result<Maneuver> {
        let target = self.plan.path.points()[0] + Vector3::from(offset);
        let [x, y, z] = offset.map(crate::error::short);
        let asked = format!("[{x}, {y}, {z}]");
        self.retarget(t, target.into()).map_err(|e| match e {
            WaiterError::Refused { reason, .. } => WaiterError::Refused {
                what: format!("{name} {asked}"),
                reason,
            },
            WaiterError::InvalidArgument {
                name: "target",
                value,
                reason,
            } => WaiterError::InvalidArgument {
                name,
                value: format!("{asked}, {value}"),
                reason,
            },
            other => other,
        })
    }

    /// Re-target at stream time `t` to rest at `target` (m, base frame):
    /// from the reference's state there, the time-optimal jerk-limited move
    /// along the current line of motion (extend, shorten or reverse), within
    /// the payload's limits along it at the plan's margin and the plan's
    /// speed and jerk caps. At rest, any target defines the line.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] for a non-finite time or target, or
    /// a target more than [`LINE_TOLERANCE`] off the line of motion.
    pub fn retarget(&mut self, t: f64, target: [f64; 3]) -> Result<Maneuver> {
        self.check_maneuver_time(t)?;
        if target.iter().any(|x| !x.is_finite() || x.abs() > 1e3) {
            return Err(WaiterError::InvalidArgument {
                name: "target",
                value: format!("{target:?}"),
                reason: "must be finite and within 1 km (m)".into(),
            });
        }
        let asked = target;
        let target = Vector3::from(target);
        let now = self.reference_at(t).level;
        let offset = target - now.position;
        let speed = now.velocity.norm();
        let direction = if speed > 0.0 {
            now.velocity / speed
        } else if offset.norm() > 0.0 {
            offset.normalize()
        } else {
            Vector3::x()
        };
        let distance = offset.dot(&direction);
        let off_line = (offset - direction * distance).norm();
        if off_line > LINE_TOLERANCE {
            return Err(WaiterError::InvalidArgument {
                name: "target",
                value: format!("{:.1} mm off the line of motion", off_line * 1e3),
                reason: format!(
                    "a re-target must lie on the current line within {} mm: stop, then plan a new move",
                    LINE_TOLERANCE * 1e3
                ),
            });
        }
        let start = LineState {
            position: 0.0,
            velocity: speed,
            acceleration: now.acceleration.dot(&direction),
        };
        let (limits, used) = self.line_limits(&direction, &start);
        let profile = waiter_mintime::to_rest(start, distance, &limits).map_err(planner)?;
        let candidate = Reference::Line {
            origin: now.position,
            direction,
            start_time: t,
            profile,
        };
        self.replay(&candidate, t, t + profile.duration())
            .map_err(|reason| WaiterError::Refused {
                what: format!(
                    "target [{}, {}, {}]",
                    crate::error::short(asked[0]),
                    crate::error::short(asked[1]),
                    crate::error::short(asked[2])
                ),
                reason,
            })?;
        let maneuver = self.follow(t, now.position, direction, profile, used);
        // (a new motion: a stop the tracker made on its own is over)
        self.stopping = false;
        self.stopped_itself = None;
        self.joint_limited = 0;
        self.at_speed_limit = 0;
        Ok(maneuver)
    }

    /// A stop or re-target starts at the next tick: `t` within a period
    /// before or [`TrackerSettings::max_time_step`] after the last good
    /// measurement (and the braking ticks since); before any measurement,
    /// any time from 0 to the end of the plan.
    fn check_maneuver_time(&self, t: f64) -> Result<()> {
        check_time(t)?;
        let dt = self.plan.period;
        let (from, to) = match self.last_time {
            Some(last) => (
                last - dt,
                last + self.braked as f64 * dt + self.settings.max_time_step,
            ),
            None => (0.0, self.plan.duration()),
        };
        if t < from || t > to {
            return Err(WaiterError::InvalidArgument {
                name: "t",
                value: crate::error::short(t),
                reason: format!(
                    "a stop or re-target starts at the next tick: t must be in [{}, {}] s",
                    round_ms(from),
                    round_ms(to)
                ),
            });
        }
        Ok(())
    }

    /// The limits of a line maneuver along `u` from `start`: the payload's
    /// at the plan's margin (never below the start's own acceleration), the
    /// plan's caps (never below the start's speed).
    fn line_limits(&self, u: &Vector3<f64>, start: &LineState) -> (StateLimits, (f64, f64)) {
        let speed_up = self.limit_along(u, self.plan.margin);
        let braking = self.limit_along(&-u, self.plan.margin);
        let jerk = self.plan.jerk_cap;
        let a = start.acceleration;
        let settles = start.velocity + a * a.abs() / (2.0 * jerk);
        let velocity = self
            .plan
            .velocity_cap
            .max(settles.abs())
            .max(start.velocity.abs());
        (
            StateLimits {
                max_velocity: velocity,
                min_velocity: -velocity,
                max_acceleration: speed_up.max(a),
                min_acceleration: -braking.max(-a),
                jerk,
            },
            (speed_up, braking),
        )
    }

    fn follow(
        &mut self,
        t: f64,
        origin: Vector3<f64>,
        direction: Vector3<f64>,
        profile: StateTrajectory,
        limits: (f64, f64),
    ) -> Maneuver {
        self.reference = Reference::Line {
            origin,
            direction,
            start_time: t,
            profile,
        };
        Maneuver {
            start_time: t,
            duration: profile.duration(),
            distance: profile.end().position.abs(),
            limits,
        }
    }
}

fn planner(e: waiter_mintime::MintimeError) -> WaiterError {
    WaiterError::from(e)
}
