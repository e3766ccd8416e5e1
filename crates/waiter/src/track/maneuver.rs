//! What a [`Tracker`] is asked besides its ticks: a safe stop and a
//! re-target, each a new reference from the reference's state.

use nalgebra::Vector3;
use waiter_mintime::{LineState, StateLimits, StateTrajectory};

use super::reference::{self, Reference};
use super::{check_time, round_ms, Maneuver, Tracker, LINE_TOLERANCE};
use crate::error::{Result, WaiterError};

/// The shortest tilting stop tried (s).
pub const WARP_SHORTEST: f64 = 0.05;
/// Each tilting stop tried is this much longer than the last.
pub const WARP_GROWTH: f64 = 1.2;
/// The longest glide tried (s): a tilting plan's re-target from rest that
/// needs longer is refused.
pub const GLIDE_LONGEST: f64 = 10.0;
/// The share of every joint limit a tilting stop keeps to on the arm's
/// kinematics: the filter's own [`RATE_LIMIT_SHARE`](super::RATE_LIMIT_SHARE)
/// (the plan reaches 0.9 where it binds, and a stop cannot do less than
/// the plan at its start; at 0.93 the default tilted plan stopped before
/// 0.05 s found no warp and ran its whole move).
pub const WARP_JOINT_SHARE: f64 = 0.95;

/// A tilting stop's or glide's replay on the kinematics judges the payload every
/// period and steps the kinematics every this many: on the default tilting
/// move, stopped every 0.1 s, the durations found at 1 and 2 are the same
/// and the search takes 0.6 times as long; at 3 and more the stops early in
/// the move come out longer (the feedback's integration over the longer
/// steps).
pub const FITS_KINEMATICS_STRIDE: usize = 2;

impl Tracker<'_> {
    /// Stop at stream time `t`: from the reference's state there (moving
    /// and accelerating), the time-optimal jerk-limited stop along its
    /// direction of motion, within the payload's limits along it at the
    /// plan's margin and the plan's jerk cap. Closed-form, allocation-free;
    /// later ticks follow it and then hold its end. A moving tilting plan
    /// instead slows along its own path, its time warped smoothly to rest
    /// so that its tilt stays as smooth as the plan's: the shortest warp
    /// the arm and the payload take (replayed on the
    /// kinematics, allocation-free, about a millisecond per second of
    /// stop tried), or, when none is shorter than the rest of the plan,
    /// the plan itself to its end (verified; the fast tilted plan runs its
    /// wrist at its acceleration limit, and no warp of it is faster).
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] for a non-finite time.
    pub fn stop(&mut self, t: f64) -> Result<Maneuver> {
        self.check_maneuver_time(t)?;
        let now = reference::level_at(self.plan, &self.reference, t);
        let moving = now.velocity.norm() > 0.0;
        if let (Some(_), Reference::Plan { .. }, true) =
            (&self.plan.tilt_reference, &self.reference, moving)
        {
            // a tilting plan slows along its own path, as smoothly as it
            // moves (its tilt follows)
            let tau = self.path_time(t);
            // (the path ends at rest: a stop never runs past it)
            let remaining = (self.plan.path.duration() - tau) / self.plan.time_scale;
            let duration = self.warp_duration(t, tau, remaining);
            let from = self.plan.path.position(tau);
            self.stopping = true;
            let Some(duration) = duration else {
                // no warp fits before the path's own end: the plan itself,
                // verified, is the stop
                return Ok(Maneuver {
                    start_time: t,
                    duration: remaining,
                    distance: (self.plan.path.position(self.plan.path.duration()) - from).norm(),
                    limits: (self.plan.limits.speed_up, self.plan.limits.braking),
                });
            };
            self.reference = Reference::Warp {
                start_time: t,
                tau,
                duration,
            };
            let to = self.reference_at(t + duration).level.position;
            return Ok(Maneuver {
                start_time: t,
                duration,
                distance: (to - from).norm(),
                limits: (self.plan.limits.speed_up, self.plan.limits.braking),
            });
        }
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

    /// The shortest duration (s of stream time) of a tilting plan's warped
    /// stop from stream time `t` (path time `tau`) that [`Self::fits`]:
    /// a geometric series from [`WARP_SHORTEST`] by [`WARP_GROWTH`], shorter
    /// than the `remaining` stream time of the plan (finishing the plan is
    /// a stop too, verified); `None` when none fits.
    fn warp_duration(&mut self, t: f64, tau: f64, remaining: f64) -> Option<f64> {
        let warp = |duration| Reference::Warp {
            start_time: t,
            tau,
            duration,
        };
        self.shortest(warp, t, remaining, true)
    }

    /// The shortest duration of the series from [`WARP_SHORTEST`] by
    /// [`WARP_GROWTH`], below `longest`, whose reference `make(duration)`
    /// [`Self::fits`] from stream time `t`; `None` when none does.
    fn shortest(
        &mut self,
        make: impl Fn(f64) -> Reference,
        t: f64,
        longest: f64,
        from_plan: bool,
    ) -> Option<f64> {
        let mut duration = WARP_SHORTEST.max(self.plan.period);
        while duration < longest {
            if self.fits(&make(duration), t, duration, from_plan) {
                return Some(duration);
            }
            duration *= WARP_GROWTH;
        }
        None
    }

    /// Whether `candidate` (a tilting plan's warped stop or glide) over
    /// `duration` from stream time `t` keeps every carried object within the
    /// plan's margin and every joint within [`WARP_JOINT_SHARE`] of its
    /// velocity, acceleration and jerk limits and inside its position
    /// limits: the motion replayed on the arm's kinematics from the plan's
    /// joints at `t` (`from_plan`: the reference's own motion, not the
    /// correction of a bumped or lagging arm) or the last measured ones,
    /// the payload judged every period and the kinematics stepped every
    /// [`FITS_KINEMATICS_STRIDE`] periods, with the resolved rate and the position and
    /// orientation feedback of a re-target's replay, its joints' rates and
    /// jerks differenced over the steps. (A warp's tray derivatives are no
    /// measure: its tilt follows its own acceleration, which asks the wrist
    /// for more than the plan where the plan runs at its limits; held to the
    /// plan's snap cap, the fast tilted plan's stop at 0.6 s ran its wrist
    /// into its acceleration limit and lost the block.) Allocation-free.
    fn fits(&mut self, candidate: &Reference, t: f64, duration: f64, from_plan: bool) -> bool {
        self.fits_with(candidate, t, duration, from_plan, FITS_KINEMATICS_STRIDE)
    }

    /// [`Self::fits`], the kinematics stepped every `stride` periods.
    fn fits_with(
        &mut self,
        candidate: &Reference,
        t: f64,
        duration: f64,
        from_plan: bool,
        stride: usize,
    ) -> bool {
        let dt = self.plan.period;
        self.start_probe(t, from_plan);
        let steps = ((duration / dt).ceil() as usize).max(1);
        // (a tilting reference one period a step: each step's three poses
        // are the last step's two and one more)
        let plan = self.plan;
        let mut window = plan.tilt_reference.as_ref().map(|tilt| {
            let level = reference::level_at(plan, candidate, t);
            (
                tilt,
                reference::TiltWindow::new(plan, tilt, candidate, t, level),
            )
        });
        let step = if window.is_some() {
            dt
        } else {
            duration / steps as f64
        };
        let margin = self.plan.margin;
        // (the steps' joint velocities and rates: `delta` and `hold`, the
        // filter's buffers, free between ticks)
        // (to a whole number of the kinematics' strides)
        let last = (steps + 1).div_ceil(stride) * stride;
        for k in 0..=last {
            let state = match window.as_mut() {
                Some((tilt, w)) => {
                    if k > 0 {
                        w.advance(plan, tilt, candidate);
                    }
                    w.state(dt)
                }
                None => reference::state_at(plan, candidate, &self.level, t + k as f64 * step),
            };
            self.place_objects(&state.rotation);
            let payload = (0..self.plan.carried.len()).all(|i| {
                let motion = self.carried_motion(
                    i,
                    &state.acceleration,
                    &state.angular_velocity,
                    &state.angular_acceleration,
                );
                self.plan.carried[i]
                    .balance
                    .evaluate(&motion)
                    .is_ok_and(|s| s.within(margin).is_ok())
            });
            if !payload {
                return false;
            }
            // (the kinematics every FITS_KINEMATICS_STRIDE-th step)
            if k % stride != 0 {
                continue;
            }
            let k = k / stride;
            let step = step * stride as f64;
            if self.probe_step(&state, false).is_err() {
                return false;
            }
            for (i, joint) in self.chain.joints().iter().enumerate() {
                let l = joint.limits;
                let v = self.scratch[i];
                let rate = (v - self.delta[i]) / step;
                let jerk = (rate - self.hold[i]) / step;
                if v.abs() > WARP_JOINT_SHARE * l.velocity
                    || (k > 0 && rate.abs() > WARP_JOINT_SHARE * l.acceleration)
                    || (k > 1 && jerk.abs() > WARP_JOINT_SHARE * l.jerk)
                {
                    return false;
                }
                self.delta[i] = v;
                self.hold[i] = if k > 0 { rate } else { 0.0 };
                let next = self.probe_q[i] + v * step;
                if next <= l.lower || next >= l.upper {
                    return false;
                }
                self.probe_q[i] = next;
            }
        }
        true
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
    /// speed and jerk caps. At rest, any target defines the line; a
    /// tilting plan at rest glides along it instead (the nonic smoothstep,
    /// as smoothly as its tilt turns, in the shortest time that keeps the
    /// payload within the plan's margin and the joints within
    /// [`WARP_JOINT_SHARE`] replayed on the kinematics; refused beyond
    /// [`GLIDE_LONGEST`]).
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
        let refused = |reason: String| WaiterError::Refused {
            what: format!(
                "target [{}, {}, {}]",
                crate::error::short(asked[0]),
                crate::error::short(asked[1]),
                crate::error::short(asked[2])
            ),
            reason,
        };
        let at_rest = speed == 0.0 && now.acceleration.norm() == 0.0;
        let maneuver = if self.plan.tilt_reference.is_some() && at_rest && distance != 0.0 {
            // a tilting plan from rest glides, as smoothly as its tilt
            // turns, in the shortest time the arm and the payload take
            // (out of reach or past a joint limit at any pace: refused
            // with that reason first)
            let slowest = Reference::Glide {
                origin: now.position,
                direction,
                start_time: t,
                distance,
                duration: GLIDE_LONGEST,
            };
            self.replay(&slowest, t, t + GLIDE_LONGEST)
                .map_err(refused)?;
            let glide = |duration| Reference::Glide {
                origin: now.position,
                direction,
                start_time: t,
                distance,
                duration,
            };
            let duration = self
                .shortest(glide, t, GLIDE_LONGEST, false)
                .ok_or_else(|| {
                    refused(format!(
                        "no move to it within {GLIDE_LONGEST} s keeps the payload within the \
                         plan's margin and the joints within {:.0}% of their limits",
                        WARP_JOINT_SHARE * 1e2
                    ))
                })?;
            let candidate = glide(duration);
            self.replay(&candidate, t, t + duration).map_err(refused)?;
            self.reference = candidate;
            Maneuver {
                start_time: t,
                duration,
                distance: distance.abs(),
                limits: (self.plan.limits.speed_up, self.plan.limits.braking),
            }
        } else {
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
                .map_err(refused)?;
            // (a tilting plan's line, its tilt following the line's
            // acceleration, whose jerk steps at the start: its angular
            // acceleration spikes, 11-17 times the payload's limit in the
            // reference itself. Checked on the kinematics as a stop is, it
            // is refused; accepted, re-targeted at 1.4-1.5 s of the default
            // tilted move it ran 0.2-0.7 m off)
            let from_plan = matches!(self.reference, Reference::Plan { .. });
            if self.plan.tilt_reference.is_some()
                && !self.fits(&candidate, t, profile.duration(), from_plan)
            {
                return Err(refused(format!(
                    "a tilting tray cannot follow this re-target while it moves (the payload \
                     beyond the plan's margin or a joint beyond {:.0}% of its limits on the \
                     arm's kinematics): stop, then re-target from rest",
                    WARP_JOINT_SHARE * 1e2
                )));
            }
            self.follow(t, now.position, direction, profile, used)
        };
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
            let reason = match self.last_time {
                Some(last) => format!(
                    "a stop or re-target starts at the next tick: t must be at most a period \
                     before the last measurement ({} s) and at most {} s after the last tick \
                     answered, [{}, {}] s (a tick's own t must also advance by about a period)",
                    round_ms(last),
                    crate::error::short(self.settings.max_time_step),
                    round_ms(from),
                    round_ms(to)
                ),
                None => format!(
                    "a stop or re-target before the first measurement must be within the \
                     plan, [{}, {}] s",
                    round_ms(from),
                    round_ms(to)
                ),
            };
            return Err(WaiterError::InvalidArgument {
                name: "t",
                value: crate::error::short(t),
                reason,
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

#[cfg(test)]
mod tests {
    use super::{Reference, WARP_GROWTH};
    use crate::plan::{plan, PlanRequest, PlanSettings};
    use crate::robot::Robot;
    use crate::track::{reference, Tracker, TrackerSettings};

    /// The tilting stop's search with the kinematics stepped every second
    /// period finds, at every 0.1 s of the default tilting move, the
    /// duration a replay stepping them every period finds: that warp fits
    /// one period a step, the one a step shorter in the series does not.
    #[test]
    fn the_strided_stop_search_finds_what_a_replay_every_period_finds() {
        let robot = Robot::panda().unwrap();
        let request = PlanRequest {
            order: 5,
            tilt: Some(crate::tilt::Tilt {
                joint_share: crate::tilt::TRACKED_JOINT_SHARE,
                ..crate::tilt::Tilt::default()
            }),
            ..PlanRequest::paper_default().unwrap()
        };
        let planned = plan(&robot, &request, &PlanSettings::default()).unwrap();
        let tracker = Tracker::new(&robot, &planned, TrackerSettings::default()).unwrap();
        let mut warps = 0;
        for k in 1..18 {
            let t = 0.1 * k as f64;
            let mut stopped = tracker.clone();
            let stop = stopped.stop(t).unwrap();
            let Reference::Warp { tau, duration, .. } = stopped.reference else {
                continue;
            };
            warps += 1;
            assert_eq!(stop.duration, duration);
            assert_eq!(tau, reference::path_time(&planned, t));
            let warp = |duration| Reference::Warp {
                start_time: t,
                tau,
                duration,
            };
            let mut check = tracker.clone();
            assert!(
                check.fits_with(&warp(duration), t, duration, true, 1),
                "{t}: {duration}"
            );
            let shorter = duration / WARP_GROWTH;
            if shorter >= super::WARP_SHORTEST {
                assert!(
                    !check.fits_with(&warp(shorter), t, shorter, true, 1),
                    "{t}: {shorter} fits too"
                );
            }
        }
        assert!(warps >= 10, "{warps} warps");
    }
}
