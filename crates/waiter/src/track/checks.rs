//! What a [`Tracker`] checks before it acts: a measurement that cannot be
//! the arm's, and a re-target replayed on the arm's kinematics before it is
//! accepted.

use crate::tilt::TRACKED_JOINT_SHARE;
use nalgebra::Vector6;
use waiter_kinematics::orientation_error;

use super::reference::{self, RefState, Reference};
use super::{check_time, round_ms, round_us, Tracker, REACH_TOLERANCE, REPLAY_STRIDE};
use crate::error::{Result, WaiterError};

impl Tracker<'_> {
    /// Refuse a time that does not advance by about a period from the last
    /// good measurement, or is more than [`TrackerSettings::max_time_step`]
    /// after the last tick answered (the braking commands since count as
    /// ticks: a bridge may send lines again after a run of bad ones).
    ///
    /// [`TrackerSettings::max_time_step`]: super::TrackerSettings::max_time_step
    pub(super) fn check_tick(&self, t: f64) -> Result<()> {
        check_time(t)?;
        let Some(last) = self.last_time else {
            return Ok(());
        };
        let dt = self.plan.period;
        let gap = t - last;
        let answered = last + self.braked as f64 * dt;
        if !(gap >= 0.5 * dt && t - answered <= self.settings.max_time_step) {
            return Err(WaiterError::InvalidArgument {
                name: "t",
                value: crate::error::short(t),
                reason: format!(
                    "{} s after the last good measurement ({} s): must advance by about one \
                     period ({} s), at most {} s after the last tick answered",
                    round_us(gap),
                    round_ms(last),
                    crate::error::short(dt),
                    crate::error::short(self.settings.max_time_step)
                ),
            });
        }
        Ok(())
    }

    /// Refuse a measurement that cannot be the arm's: a time that does not
    /// advance by about a period, joints outside their limits (beyond
    /// [`TrackerSettings::joint_tolerance`]) or far from where the last
    /// measurement and commands put them.
    pub(super) fn check_measurement(&mut self, t: f64, q: &[f64]) -> Result<()> {
        check_time(t)?;
        let n = self.chain.dof();
        if q.len() != n {
            return Err(WaiterError::InvalidArgument {
                name: "q",
                value: format!("{} numbers", q.len()),
                reason: format!("the robot has {n} joints"),
            });
        }
        self.check_tick(t)?;
        let gap = self.last_time.map(|last| t - last);
        let tolerance = self.settings.joint_tolerance;
        for (i, (joint, &x)) in self.chain.joints().iter().zip(q).enumerate() {
            let l = joint.limits;
            if !(x.is_finite() && x >= l.lower - tolerance && x <= l.upper + tolerance) {
                return Err(WaiterError::InvalidArgument {
                    name: "q",
                    value: format!("q{} = {}", i + 1, crate::error::short(x)),
                    reason: format!(
                        "outside joint {}'s limits [{}, {}] by more than {}",
                        i + 1,
                        crate::error::short(l.lower),
                        crate::error::short(l.upper),
                        crate::error::short(tolerance)
                    ),
                });
            }
        }
        let Some(gap) = gap else {
            // the first: at the stream's start, at the plan's first joints
            let dt = self.plan.period;
            if !(t >= -0.5 * dt && t <= self.settings.max_time_step) {
                return Err(WaiterError::InvalidArgument {
                    name: "t",
                    value: crate::error::short(t),
                    reason: format!(
                        "the first measurement is the stream's start: t from 0 to {} s",
                        crate::error::short(self.settings.max_time_step)
                    ),
                });
            }
            let start = self.plan.position(0);
            if let Some(i) =
                (0..n).find(|&i| (q[i] - start[i]).abs() > self.settings.max_joint_jump)
            {
                return Err(WaiterError::InvalidArgument {
                    name: "q",
                    value: format!("q{} = {}", i + 1, crate::error::short(q[i])),
                    reason: format!(
                        "the first measurement is at the plan's start: {} from its joint {} \
                         ({}; at most {})",
                        crate::error::short((q[i] - start[i]).abs()),
                        i + 1,
                        crate::error::short(start[i]),
                        crate::error::short(self.settings.max_joint_jump)
                    ),
                });
            }
            self.suspect = None;
            return Ok(());
        };
        // (through the braking answers since the last good measurement)
        let since = gap - self.braked as f64 * self.plan.period;
        let jump = (0..n).find_map(|i| {
            let expected = self.last_q[i] + self.braked_motion[i] + self.last_command[i] * since;
            let off = (q[i] - expected).abs();
            (off > self.settings.max_joint_jump).then_some((i, off))
        });
        if let Some((i, off)) = jump {
            // a jump the next measurements confirm is where the arm is
            if !self.confirms_jump(t, q) {
                return Err(WaiterError::InvalidArgument {
                    name: "q",
                    value: format!("q{} = {}", i + 1, crate::error::short(q[i])),
                    reason: format!(
                        "{} from where the last measurement and commands put it \
                         (at most {})",
                        crate::error::short(off),
                        crate::error::short(self.settings.max_joint_jump)
                    ),
                });
            }
        }
        self.suspect = None;
        Ok(())
    }

    /// Does `q` at `t`, refused for a jump, agree with the refused
    /// measurement before it (each joint within `max_joint_jump` of it moved
    /// by the last command), so that [`REANCHOR_MEASUREMENTS`] in a row
    /// agree? Remembers `q` otherwise.
    fn confirms_jump(&mut self, t: f64, q: &[f64]) -> bool {
        let count = match self.suspect {
            Some((at, count)) => {
                let gap = t - at;
                let agrees = self
                    .suspect_q
                    .iter()
                    .zip(&self.last_command)
                    .zip(q)
                    .all(|((s, c), x)| (x - (s + c * gap)).abs() <= self.settings.max_joint_jump);
                if agrees {
                    count + 1
                } else {
                    1
                }
            }
            None => 1,
        };
        if count >= REANCHOR_MEASUREMENTS {
            // only where the tray is still near its orientation: recovering
            // from a tray tilted by the bump is not (yet) payload-safe, and
            // braking blind is
            let turned = self.chain.tip_frame(q).map_or(f64::INFINITY, |tip| {
                // the tray normal's turn: a turn about it loads nothing
                let reference = self.reference_at(t).rotation.column(2).into_owned();
                let normal = tip.rotation.column(2).into_owned();
                normal
                    .cross(&reference)
                    .norm()
                    .atan2(normal.dot(&reference))
            });
            if turned <= REANCHOR_TURN {
                return true;
            }
        }
        self.suspect_q.copy_from_slice(q);
        self.suspect = Some((t, count));
        false
    }

    /// Put the probe's joints where a replay from stream time `t` starts:
    /// the last measured joints, or the plan's at that tick (`from_plan`,
    /// the reference's own motion judged rather than the correction of a
    /// bumped or lagging arm; or nothing measured yet).
    pub(super) fn start_probe(&mut self, t: f64, from_plan: bool) {
        if from_plan || self.last_time.is_none() {
            let dt = self.plan.period;
            let t = t - self.plan_delay();
            let tick = ((t / dt).round().max(0.0) as usize).min(self.plan.ticks() - 1);
            self.probe_q.copy_from_slice(self.plan.position(tick));
        } else {
            self.probe_q.copy_from_slice(&self.last_q);
        }
    }

    /// One replay step towards `state` from the probe's joints: the
    /// resolved rate of the reference's twist with the position and
    /// orientation feedback, into `scratch`; returns the probe's tip frame
    /// (before the step). Allocation-free.
    ///
    /// `shaped`: the feedback as the tracker's correction closes an error,
    /// proportional near the motion and no faster than braking at a quarter
    /// of the payload's smaller limit and of the orientation correction's
    /// angular acceleration (`approach_rate`), so that the replay of a
    /// bumped arm does not ask the joints for the proportional feedback's
    /// start (0.5 m/s at once from 10 mm, 12-15 rad/s^2 on joint 2: a
    /// reachable target refused after every 0.02 rad bump).
    pub(super) fn probe_step(
        &mut self,
        state: &RefState,
        shaped: bool,
    ) -> Result<waiter_kinematics::Frame> {
        let tip = self.probe.linearize(self.chain, &self.probe_q)?.tip;
        let off = state.position - tip.translation;
        let turn = orientation_error(&state.rotation, &tip.rotation);
        let (position, orientation) = (self.settings.position_gain, self.settings.orientation_gain);
        let (linear, angular) = if shaped {
            let braking = self.plan.limits.braking.min(self.plan.limits.speed_up);
            let spin = self.settings.turn_for(self.plan);
            (
                state.velocity + super::approach_rate(&off, position, braking),
                state.angular_velocity + super::approach_rate(&turn, orientation, spin),
            )
        } else {
            (
                state.velocity + off * position,
                state.angular_velocity + turn * orientation,
            )
        };
        let twist = Vector6::new(
            linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
        );
        self.probe
            .solve(&self.probe_q, &twist, &self.rest, &mut self.scratch)?;
        Ok(tip)
    }

    /// Replay `candidate` from `from` to `to` (stream time) on the arm's
    /// kinematics from the last measured joints, with the resolved rate
    /// and the position and orientation feedback: every joint strictly
    /// inside its limits and below its velocity limit, the tray within
    /// [`REACH_TOLERANCE`] of the motion, at every [`REPLAY_STRIDE`]-th
    /// tick. Allocation-free; about 0.1 microsecond per tick of the motion.
    pub(super) fn replay(
        &mut self,
        candidate: &Reference,
        from: f64,
        to: f64,
    ) -> std::result::Result<(), String> {
        let dt = self.plan.period;
        self.start_probe(from, false);
        // at REPLAY_STRIDE periods a step (the joints' limits are checked
        // at every step; the kinematics are smooth over 5 ms)
        let step = dt * REPLAY_STRIDE as f64;
        let level = self.plan.tilt_reference.is_none();
        let ticks = ((to - from) / step).ceil().max(0.0) as usize + 1;
        // the tray may start off the motion (a bump): it must not get
        // further than that plus the tolerance
        let mut allowed = f64::INFINITY;
        for k in 0..=ticks {
            let t = (from + k as f64 * step).min(to);
            let state = reference::state_at(self.plan, candidate, &self.level, t);
            let tip = self.probe_step(&state, true).map_err(|e| e.to_string())?;
            let error = state.position - tip.translation;
            if k == 0 {
                allowed = error.norm() + REACH_TOLERANCE;
            }
            if error.norm() > allowed {
                return Err(format!(
                    "the arm cannot follow it: {:.1} mm off at {:.3} s of {:.3} s (out of reach)",
                    error.norm() * 1e3,
                    t - from,
                    to - from
                ));
            }
            for (i, joint) in self.chain.joints().iter().enumerate() {
                let l = joint.limits;
                let v = self.scratch[i];
                // (the step's velocity change: `delta` holds the last
                // step's velocities, the filter's own buffer between ticks)
                let rate = (v - self.delta[i]) / step;
                self.delta[i] = v;
                // (a level plan's: a tilting plan's line starts by turning
                // the tray from its tilt, a step the filter spreads)
                if k > 0 && level && rate.abs() > TRACKED_JOINT_SHARE * l.acceleration {
                    return Err(format!(
                        "joint {} would accelerate at {:.2} rad/s^2 at {:.3} s (a re-target keeps \
                         to 90% of its limit {}, as a tracked plan does)",
                        i + 1,
                        rate,
                        t - from,
                        crate::error::short(l.acceleration)
                    ));
                }
                if v.abs() > TRACKED_JOINT_SHARE * l.velocity {
                    return Err(format!(
                        "joint {} would move at {:.3} rad/s at {:.3} s (a re-target keeps to \
                         90% of its limit {}, as a tracked plan does: the tracker's commands \
                         keep to 95%, the rest is their room to correct)",
                        i + 1,
                        v,
                        t - from,
                        crate::error::short(l.velocity)
                    ));
                }
                let next = self.probe_q[i] + v * step;
                if next <= l.lower || next >= l.upper {
                    return Err(format!(
                        "joint {} would reach {:.4} at {:.3} s (limits [{}, {}])",
                        i + 1,
                        next,
                        t - from,
                        crate::error::short(l.lower),
                        crate::error::short(l.upper)
                    ));
                }
                self.probe_q[i] = next;
            }
        }
        // (where it comes to rest, to within a stride)
        let conditioning = smallest_singular_value(self.probe.jacobian());
        if conditioning < self.settings.min_singular_value {
            return Err(format!(
                "it ends {conditioning:.4} from a singularity (the Jacobian's smallest \
                 singular value; the tracker keeps at least {}: \
                 TrackerSettings::min_singular_value)",
                crate::error::short(self.settings.min_singular_value)
            ));
        }
        Ok(())
    }
}

/// The smallest singular value of a 6-row Jacobian (m/rad for the linear
/// rows, rad/rad for the angular ones): the slowest tray twist a unit of
/// joint speed gives; 0 at a singularity. Allocation-free.
pub(super) fn smallest_singular_value(jacobian: &nalgebra::Matrix6xX<f64>) -> f64 {
    let mut normal = nalgebra::Matrix6::<f64>::zeros();
    for i in 0..6 {
        for j in i..6 {
            let v = jacobian.row(i).dot(&jacobian.row(j));
            normal[(i, j)] = v;
            normal[(j, i)] = v;
        }
    }
    normal.symmetric_eigenvalues().min().max(0.0).sqrt()
}

/// How far past a plan's end (m, along its last segment) the arm must stay
/// [`TrackerSettings::min_singular_value`] from a singularity: 0.02. A bump
/// near the end, while the plan brakes at its margin, leaves the payload
/// only the bound's 0.1 beyond the plan's braking: the default move's tray
/// ran up to 14 mm past its end, and a fitted 0.39 m outward move (0.047
/// at its end, 0.0167 a centimetre further) ran 14 mm past, through the
/// stretched elbow, and lost the block (tipping 32,272 through a 0.02 s
/// lag).
///
/// [`TrackerSettings::min_singular_value`]: super::TrackerSettings::min_singular_value
pub const END_OVERSHOOT: f64 = 0.02;

/// Does `plan` keep the arm at least [`TrackerSettings::min_singular_value`]
/// from a singularity (the Jacobian's smallest singular value at every
/// [`REPLAY_STRIDE`]-th configuration of its stream and the last, and
/// [`END_OVERSHOOT`] past its end)?
///
/// # Errors
/// [`WaiterError::Refused`] with the value and the time; kinematics errors.
///
/// [`TrackerSettings::min_singular_value`]: super::TrackerSettings::min_singular_value
pub(super) fn conditioned(
    chain: &waiter_kinematics::Chain,
    plan: &crate::plan::Plan,
    settings: &super::TrackerSettings,
) -> Result<()> {
    let mut jacobian = nalgebra::Matrix6xX::<f64>::zeros(chain.dof());
    let last = plan.ticks().saturating_sub(1);
    let (mut worst, mut at) = (f64::INFINITY, 0);
    for tick in (0..last).step_by(REPLAY_STRIDE).chain([last]) {
        chain.jacobian_into(plan.position(tick), &mut jacobian)?;
        let value = smallest_singular_value(&jacobian);
        if value < worst {
            (worst, at) = (value, tick);
        }
    }
    if worst < settings.min_singular_value {
        return Err(WaiterError::Refused {
            what: "tracking the plan".into(),
            reason: format!(
                "the arm comes within {worst:.4} of a singularity at {:.3} s (the Jacobian's \
                 smallest singular value, m/rad; the tracker needs at least {}, \
                 TrackerSettings::min_singular_value: near it a bump cannot be corrected and the \
                 closed loop can lose the payload); plan a move farther from the arm's reach, or \
                 run the plan open loop",
                at as f64 * plan.period,
                crate::error::short(settings.min_singular_value)
            ),
        });
    }
    // past the end: a bump near it runs the tray on by up to END_OVERSHOOT
    // (braking within the payload); the arm must not be near a singularity
    // there either
    let end = chain.tip_frame(plan.position(last))?;
    if let Some(segment) = plan.path.segments().last() {
        let ahead = end.translation + segment.direction * END_OVERSHOOT;
        let target = nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::from(ahead),
            nalgebra::UnitQuaternion::from_matrix(&end.rotation),
        );
        let mut ik = waiter_kinematics::InverseKinematics::new(chain, Default::default())?;
        let mut q = plan.position(last).to_vec();
        let beyond = match ik.solve(chain, &target, plan.position(last), &mut q) {
            Ok(_) => {
                chain.jacobian_into(&q, &mut jacobian)?;
                smallest_singular_value(&jacobian)
            }
            Err(_) => 0.0,
        };
        if beyond < settings.min_singular_value {
            return Err(WaiterError::Refused {
                what: "tracking the plan".into(),
                reason: format!(
                    "{} mm past its end (where a bump near the end can run the tray while it \
                     brakes within the payload) the arm is {}: the tracker needs at least {} \
                     (TrackerSettings::min_singular_value), and through a singularity the closed \
                     loop lost the payload; plan a move that ends farther from the arm's reach, \
                     or run the plan open loop",
                    END_OVERSHOOT * 1e3,
                    if beyond > 0.0 {
                        format!(
                            "within {beyond:.4} of a singularity (the Jacobian's smallest \
                             singular value; along the plan at least {worst:.4})"
                        )
                    } else {
                        "out of reach".to_string()
                    },
                    crate::error::short(settings.min_singular_value)
                ),
            });
        }
    }
    Ok(())
}

/// How many measurements in a row, each refused for a jump but within
/// `max_joint_jump` of the one before, make the tracker take the jump as
/// the arm's: 3 (a single wild value is refused; a real bump, confirmed by
/// the next two, is where the arm is).
pub const REANCHOR_MEASUREMENTS: usize = 3;

/// The most the tray's normal may be turned from its reference's (rad)
/// for a confirmed jump to be taken as the arm's: 0.02 (a bump about the
/// vertical or the tray normal, or a small one). Beyond, the tracker keeps braking without the
/// measurements (recovering from a tray tilted by 0.15 rad was seen to run
/// 0.5 m off and lose the payload).
pub const REANCHOR_TURN: f64 = 0.02;

/// How far (m, and the Frobenius norm of the rotation difference) the
/// robot's tray frame at a plan's first configuration may be from the
/// plan's start before [`Tracker::new`] refuses it as another robot's or
/// another mount's: 1e-9.
pub const PLAN_FRAME_TOLERANCE: f64 = 1e-9;

/// How far (m, horizontally in the tray frame) an object's centre of mass
/// may be from a tilting tray's pivot for the plan to be tracked.
pub const PIVOT_TOLERANCE: f64 = 1e-3;

/// Can `plan` be tracked on `chain`: the chain's tray frame at the plan's
/// first configuration the plan's start (not another robot's or mount's),
/// and, on a tilting plan, every object's centre of mass within
/// [`PIVOT_TOLERANCE`] of the vertical through the pivot? The tray frame
/// there.
/// (Every object of a tray is judged at its place.)
///
/// # Errors
/// [`WaiterError::InvalidArgument`] naming `plan` or `tray`; kinematics
/// errors.
pub(super) fn trackable(
    chain: &waiter_kinematics::Chain,
    plan: &crate::plan::Plan,
) -> Result<waiter_kinematics::Frame> {
    // a tilting tray turns about the set's centre of mass: an object beside
    // it feels the turn's `al x (c_i - c)`, and after a 0.02 rad bump the
    // closed loop tipped the shipped set (1.00-1.05, the filter predicting
    // 0.80) where the open loop kept it. Such a plan is refused rather than
    // tracked on a promise the filter does not keep; objects on the
    // vertical through the pivot (one object, a stack) are tracked.
    // a plan is tracked only when planned for the closed loop: at the
    // joints' full share the tracker (which keeps to 95%) cannot correct
    // (a 0.4 m move fitted to a joint's whole acceleration ran 410 mm off
    // and lost the payload), nor follow a tilt (a 0.02 rad bump took the
    // cup on its saucer to 1.30 where the filter predicted 0.80; within
    // 0.85 when planned within 90%)
    let tilting = if plan.tilt_reference.is_some() {
        "a tilting plan"
    } else {
        "a plan"
    };
    let usage = &plan.verification.joint_limit_usage;
    for (what, shares) in [
        ("velocity", &usage.velocity),
        ("acceleration", &usage.acceleration),
        ("jerk", &usage.jerk),
    ] {
        if let Some((joint, most)) = shares
            .iter()
            .enumerate()
            .find(|(_, u)| u.is_nan() || **u > TRACKED_JOINT_SHARE * (1.0 + 1e-9))
        {
            return Err(WaiterError::InvalidArgument {
                name: "plan",
                value: format!(
                    "{tilting} at {:.1}% of joint {}'s {what} limit",
                    most * 100.0,
                    joint + 1
                ),
                reason: format!(
                    "a plan is tracked when planned for the closed loop, within {}% of every \
                     joint limit (the tracker keeps 95% and needs room to correct): `waiter \
                     track` and `simulate` plan so; Python waiter.plan(..., tracked=True); Rust: \
                     VerifySettings::joint_share (and Tilt::joint_share) at TRACKED_JOINT_SHARE",
                    TRACKED_JOINT_SHARE * 100.0
                ),
            });
        }
    }
    if let Some(tilt) = &plan.tilt_reference {
        for c in &plan.carried {
            let beside = c.balance.mass_distribution().map_or(f64::INFINITY, |m| {
                let com = c.offset + c.in_tray * nalgebra::Vector3::from(m.centre_of_mass);
                (com - tilt.centre_of_mass).xy().norm()
            });
            if beside.is_nan() || beside > PIVOT_TOLERANCE {
                return Err(WaiterError::InvalidArgument {
                    name: "tray",
                    value: format!(
                        "`{}` {:.1} mm beside the tilting tray's pivot (the set's centre of mass)",
                        c.name,
                        beside * 1e3
                    ),
                    reason: "a tilting tray of objects side by side is planned and verified \
                             off-line, not tracked yet (its closed loop is not payload-safe \
                             after a bump); track its level plan (without --tilt)"
                        .into(),
                });
            }
        }
    }
    let start = chain.tip_frame(plan.position(0))?;
    // the plan's tray frame: a robot whose tray sits elsewhere (another
    // mount) would follow the plan with the wrong frame
    let offset = (start.translation - plan.path.points()[0]).norm();
    let turned = (start.rotation - plan.start_rotation).norm();
    if !(offset <= PLAN_FRAME_TOLERANCE && turned <= PLAN_FRAME_TOLERANCE) {
        return Err(WaiterError::InvalidArgument {
            name: "plan",
            value: format!(
                "a tray frame {offset:.4} m and {turned:.3e} (rotation) off the robot's"
            ),
            reason: "the plan was made for another robot or tray mount: track it with the \
                     robot it was planned with"
                .into(),
        });
    }
    Ok(start)
}
