//! Jerk-limited motion from a moving state: the time-optimal stop (to rest,
//! position free) and the time-optimal move to rest at a target position,
//! with asymmetric velocity and acceleration limits.
//!
//! The paper's profiles start and end at rest; a robot that must stop or
//! change its goal mid-motion starts from a state `(p0, v0, a0)` with
//! `v0, a0 != 0`. Both problems are solved exactly from one building block,
//! the time-optimal *velocity change* of order 3: from `(v0, a0)` to
//! `(v1, 0)` the acceleration ramps at the jerk `J` to a peak `a_p`, holds
//! it (when `a_p` is capped at a limit) and ramps back to zero,
//!
//! ```text
//! a_p = +sqrt(J (v1 - v0) + a0^2 / 2)   when v1 >= v0 + a0 |a0| / (2 J)
//! a_p = -sqrt(J (v0 - v1) + a0^2 / 2)   otherwise
//! ```
//!
//! (the velocity `v0 + a0 |a0| / (2J)` is where bringing `a0` straight back
//! to zero ends). A stop is the change to `v1 = 0`.
//!
//! A move to rest at `p0 + D` either cruises at a velocity limit (a change
//! to it, the cruise, a change to rest) or, by Pontryagin's principle for
//! the triple integrator, is three ramps of alternating jerk `s J, -s J,
//! s J` (`s = ±1`) with the acceleration turning at `m` and then `n`, held
//! where it reaches a limit. Reaching rest fixes `m` from `n`, so each sign
//! is a one-parameter family; the members that land on `p0 + D` are found
//! by scanning it between its breakpoints and bisecting, and the fastest
//! candidate wins. This is Ruckig's time-optimal state-to-state result for
//! targets at rest (tested against `rsruckig` on 10,000 random states, to
//! 1e-9 s).
//!
//! # Limitations
//! - Order 3 (jerk-limited) only.
//! - The start must be within the limits with room to stop accelerating:
//!   `a_min <= a0 <= a_max` and `v0 + a0 |a0| / (2J)` within the velocity
//!   limits. Ruckig first brakes states outside that set (a profile that is
//!   not time-optimal); here they are refused with a typed error.
//! - Target states at rest only (`v = a = 0` at the end).
//! - [`to_rest`] finds its roots by a scan: two landing members closer
//!   together than its nodes would be missed (a slower candidate returned).
//!   Over 140,000 random states (14 seeds) none was.

use crate::error::MintimeError;

/// The limits of a state-to-state motion along one line (SI units).
/// Asymmetric: the negative side has its own limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateLimits {
    /// The largest velocity (m/s, > 0).
    pub max_velocity: f64,
    /// The smallest velocity (m/s, < 0): `-max_velocity` for a symmetric
    /// problem.
    pub min_velocity: f64,
    /// The largest acceleration (m/s^2, > 0).
    pub max_acceleration: f64,
    /// The smallest acceleration (m/s^2, < 0).
    pub min_acceleration: f64,
    /// The jerk limit, both signs (m/s^3, > 0).
    pub jerk: f64,
}

impl StateLimits {
    /// Symmetric velocity limits `±velocity`, acceleration in
    /// `[-braking, speed_up]`, jerk `±jerk`.
    pub fn new(velocity: f64, speed_up: f64, braking: f64, jerk: f64) -> Self {
        Self {
            max_velocity: velocity,
            min_velocity: -velocity,
            max_acceleration: speed_up,
            min_acceleration: -braking,
            jerk,
        }
    }

    /// Check every limit: finite, with the signs documented on each field.
    ///
    /// # Errors
    /// [`MintimeError::InvalidState`] naming the limit.
    pub fn validate(&self) -> Result<(), MintimeError> {
        for (quantity, value) in [
            ("max_velocity", self.max_velocity),
            ("max_acceleration", self.max_acceleration),
            ("jerk", self.jerk),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return invalid(quantity, value, "finite and > 0");
            }
        }
        for (quantity, value) in [
            ("min_velocity", self.min_velocity),
            ("min_acceleration", self.min_acceleration),
        ] {
            if !(value.is_finite() && value < 0.0) {
                return invalid(quantity, value, "finite and < 0");
            }
        }
        Ok(())
    }
}

/// The error for a state quantity or limit out of range.
fn invalid<T>(
    quantity: &'static str,
    value: f64,
    requirement: &'static str,
) -> Result<T, MintimeError> {
    Err(MintimeError::InvalidState {
        quantity,
        value,
        requirement,
    })
}

/// A state on a line: position (m), velocity (m/s), acceleration (m/s^2).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LineState {
    /// Position (m).
    pub position: f64,
    /// Velocity (m/s).
    pub velocity: f64,
    /// Acceleration (m/s^2).
    pub acceleration: f64,
}

impl LineState {
    /// Check that the state is finite and can be brought to a steady
    /// velocity within `limits` (see the module's limitations).
    ///
    /// # Errors
    /// [`MintimeError::InvalidState`] naming the quantity.
    pub fn validate(&self, limits: &StateLimits) -> Result<(), MintimeError> {
        for (quantity, value) in [
            ("position", self.position),
            ("velocity", self.velocity),
            ("acceleration", self.acceleration),
        ] {
            if !value.is_finite() {
                return invalid(quantity, value, "finite");
            }
        }
        let slack = STATE_TOLERANCE * limits.max_acceleration.max(-limits.min_acceleration);
        let a = self.acceleration;
        if a > limits.max_acceleration + slack || a < limits.min_acceleration - slack {
            return invalid(
                "acceleration",
                a,
                "within [min_acceleration, max_acceleration]",
            );
        }
        let settles = self.velocity + a * a.abs() / (2.0 * limits.jerk);
        let slack = STATE_TOLERANCE * limits.max_velocity.max(-limits.min_velocity);
        if settles > limits.max_velocity + slack || settles < limits.min_velocity - slack {
            return invalid(
                "velocity",
                self.velocity,
                "such that v + a|a|/(2J) is within the velocity limits",
            );
        }
        Ok(())
    }
}

/// Relative slack on a start state's limits (rounding of a state that was
/// itself planned within them).
pub const STATE_TOLERANCE: f64 = 1e-9;

/// A jerk-limited motion from a moving state: up to seven pieces of
/// constant jerk. Immutable; query it with [`Self::state_at`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateTrajectory {
    start: LineState,
    jerks: [f64; 7],
    durations: [f64; 7],
    /// The state at the start of each piece.
    knots: [LineState; 7],
}

impl StateTrajectory {
    fn from_pieces(start: LineState, pieces: &[(f64, f64)]) -> Self {
        let mut jerks = [0.0; 7];
        let mut durations = [0.0; 7];
        let mut knots = [start; 7];
        let mut state = start;
        for (i, &(j, d)) in pieces.iter().enumerate() {
            jerks[i] = j;
            durations[i] = d;
            knots[i] = state;
            state = advance(state, j, d);
        }
        for knot in knots.iter_mut().skip(pieces.len()) {
            *knot = state;
        }
        Self {
            start,
            jerks,
            durations,
            knots,
        }
    }

    /// The start state.
    pub fn start(&self) -> LineState {
        self.start
    }

    /// The total duration (s).
    pub fn duration(&self) -> f64 {
        self.durations.iter().sum()
    }

    /// The seven pieces' durations (s; unused pieces are 0).
    pub fn durations(&self) -> &[f64; 7] {
        &self.durations
    }

    /// The seven pieces' jerks (m/s^3).
    pub fn jerks(&self) -> &[f64; 7] {
        &self.jerks
    }

    /// `[position, velocity, acceleration, jerk]` at time `t` (s) from the
    /// start, clamped to `[0, duration]` (at rest at the end's position
    /// afterwards). Allocation-free.
    pub fn state_at(&self, t: f64) -> [f64; 4] {
        let mut t = t.max(0.0);
        for i in 0..7 {
            if t <= self.durations[i] || i == 6 {
                let t = t.min(self.durations[i]);
                let s = advance(self.knots[i], self.jerks[i], t);
                let j = if t < self.durations[i] {
                    self.jerks[i]
                } else {
                    0.0
                };
                return [s.position, s.velocity, s.acceleration, j];
            }
            t -= self.durations[i];
        }
        unreachable!("the loop returns at its last piece")
    }

    /// The state at the end.
    pub fn end(&self) -> LineState {
        advance(self.knots[6], self.jerks[6], self.durations[6])
    }
}

/// Integrate a piece of constant jerk `j` for `t` seconds.
fn advance(s: LineState, j: f64, t: f64) -> LineState {
    LineState {
        position: s.position + t * (s.velocity + t * (s.acceleration / 2.0 + t * j / 6.0)),
        velocity: s.velocity + t * (s.acceleration + t * j / 2.0),
        acceleration: s.acceleration + t * j,
    }
}

/// The time-optimal change from `(v0, a0)` to `(v1, 0)`: three pieces
/// `(jerk, duration)` and the distance they cover.
fn velocity_change(v0: f64, a0: f64, v1: f64, limits: &StateLimits) -> ([(f64, f64); 3], f64) {
    let j = limits.jerk;
    let settles = v0 + a0 * a0.abs() / (2.0 * j);
    let (sign, cap) = if v1 >= settles {
        (1.0, limits.max_acceleration)
    } else {
        (-1.0, -limits.min_acceleration)
    };
    // in the direction `sign`: a0' = sign a0, dv = sign (v1 - v0) >= -a0'^2/(2J)
    let a0s = sign * a0;
    let dv = sign * (v1 - v0);
    let peak_free = (j * dv + a0s * a0s / 2.0).max(0.0).sqrt();
    let (peak, hold) = if peak_free <= cap {
        (peak_free, 0.0)
    } else {
        (
            cap,
            ((dv - (2.0 * cap * cap - a0s * a0s) / (2.0 * j)) / cap).max(0.0),
        )
    };
    let pieces = [
        (sign * j, ((peak - a0s) / j).max(0.0)),
        (0.0, hold),
        (-sign * j, peak / j),
    ];
    let mut s = LineState {
        position: 0.0,
        velocity: v0,
        acceleration: a0,
    };
    for &(jerk, d) in &pieces {
        s = advance(s, jerk, d);
    }
    (pieces, s.position)
}

/// The time-optimal jerk-limited stop from `start`: to rest, wherever that
/// is (Ruckig's velocity interface with a zero target). Allocation-free and
/// closed-form.
///
/// ```
/// use waiter_mintime::{stop, to_rest, LineState, StateLimits};
/// // cruising at 0.3 m/s, braking limit 0.39 m/s^2, J = 9 m/s^3
/// let limits = StateLimits::new(0.3, 0.6, 0.39, 9.0);
/// let moving = LineState { position: 0.0, velocity: 0.3, acceleration: 0.0 };
/// let s = stop(moving, &limits)?;
/// // ramp to -0.39 (0.0433 s), hold, ramp back: 0.3 / 0.39 + 0.39 / 9
/// assert!((s.duration() - (0.3 / 0.39 + 0.39 / 9.0)).abs() < 1e-12);
/// // or come to rest 5 cm further than the stop would
/// let farther = to_rest(moving, s.end().position + 0.05, &limits)?;
/// assert!((farther.end().position - s.end().position - 0.05).abs() < 1e-12);
/// # Ok::<(), waiter_mintime::MintimeError>(())
/// ```
///
/// # Errors
/// [`MintimeError::InvalidState`] for bad limits or a start outside them.
pub fn stop(start: LineState, limits: &StateLimits) -> Result<StateTrajectory, MintimeError> {
    limits.validate()?;
    start.validate(limits)?;
    let (pieces, _) = velocity_change(start.velocity, start.acceleration, 0.0, limits);
    Ok(StateTrajectory::from_pieces(start, &pieces))
}

/// How many Chebyshev nodes [`to_rest`] scans each smooth piece of its
/// one-parameter profile families on before it bisects each sign change of
/// the distance mismatch.
pub const PROFILE_SCAN: usize = 64;

/// How close (relative) a [`to_rest`] candidate must end to the target state
/// to count.
pub const LANDING_TOLERANCE: f64 = 1e-9;

/// The time-optimal jerk-limited motion from `start` to rest at `target`
/// (m): for order 3, Ruckig's time-optimal state-to-state duration.
/// Allocation-free.
///
/// The optimum either cruises at a velocity limit (a change to it, the
/// cruise, a change to rest) or has no cruise: three ramps of alternating
/// jerk `s J, -s J, s J` (`s = ±1`), the acceleration turning at `m` and
/// `n`, held at a limit when it reaches one. The velocity at the end fixes
/// `m` from `n`, so each `s` is a one-parameter family (`n`, then the hold
/// at `n`'s limit); the target fixes the member. Every member that lands on
/// the target is a candidate, the fastest wins.
///
/// # Errors
/// [`MintimeError::InvalidState`] for bad limits, a start outside them or a
/// non-finite target.
pub fn to_rest(
    start: LineState,
    target: f64,
    limits: &StateLimits,
) -> Result<StateTrajectory, MintimeError> {
    limits.validate()?;
    start.validate(limits)?;
    if !target.is_finite() {
        return Err(MintimeError::InvalidState {
            quantity: "target",
            value: target,
            requirement: "finite",
        });
    }
    let distance = target - start.position;
    let mut best: Option<(f64, [(f64, f64); 7])> = None;
    // Every candidate must land: a sign change of the mismatch across a
    // branch's edge is not a root.
    let reach = limits.max_velocity.max(-limits.min_velocity);
    let landing = LANDING_TOLERANCE * (distance.abs() + reach * reach / limits.jerk.sqrt() + 1e-3);
    let mut consider = |pieces: [(f64, f64); 7]| {
        let total: f64 = pieces.iter().map(|p| p.1).sum();
        let end = StateTrajectory::from_pieces(start, &pieces).end();
        let lands = (end.position - target).abs() <= landing
            && end.velocity.abs() <= LANDING_TOLERANCE * reach
            && end.acceleration.abs() <= LANDING_TOLERANCE * limits.jerk;
        if lands && best.is_none_or(|(t, _)| total < t) {
            best = Some((total, pieces));
        }
    };
    // A cruise at a velocity limit, when the changes leave room for it.
    for vp in [limits.max_velocity, limits.min_velocity] {
        let (first, d1) = velocity_change(start.velocity, start.acceleration, vp, limits);
        let (second, d2) = velocity_change(vp, 0.0, 0.0, limits);
        let cruise = (distance - d1 - d2) / vp;
        if cruise >= 0.0 {
            let mut pieces = [(0.0, 0.0); 7];
            pieces[..3].copy_from_slice(&first);
            pieces[3] = (0.0, cruise);
            pieces[4..].copy_from_slice(&second);
            consider(pieces);
        }
    }
    // Three ramps, for both signs (s = -1 by mirroring the problem).
    for sign in [1.0, -1.0] {
        let mirrored = Ramps {
            v0: sign * start.velocity,
            a0: sign * start.acceleration,
            distance: sign * distance,
            limits: if sign > 0.0 {
                *limits
            } else {
                StateLimits {
                    max_velocity: -limits.min_velocity,
                    min_velocity: -limits.max_velocity,
                    max_acceleration: -limits.min_acceleration,
                    min_acceleration: -limits.max_acceleration,
                    jerk: limits.jerk,
                }
            },
        };
        mirrored.roots(|pieces| {
            let mut out = [(0.0, 0.0); 7];
            for (o, p) in out.iter_mut().zip(&pieces) {
                *o = (sign * p.0, p.1);
            }
            consider(out)
        });
    }
    let (_, pieces) = best.ok_or(MintimeError::InvalidState {
        quantity: "target",
        value: target,
        requirement: "reachable by a jerk-limited profile within the limits",
    })?;
    Ok(StateTrajectory::from_pieces(start, &pieces))
}

/// The three-ramp family with jerk `+J, -J, +J` from `(v0, a0)` to rest:
/// up from `a0` to `m >= max(a0, 0)` (held at the cap), down to
/// `n in [a_min, 0]` (held at `a_min` for `h`), up to 0.
struct Ramps {
    v0: f64,
    a0: f64,
    distance: f64,
    limits: StateLimits,
}

impl Ramps {
    /// The member at parameter `x`: `n = x` for `x in [a_min, 0]`, else
    /// `n = a_min` held for `(a_min - x) / J`. `None` when no `m` fits.
    fn member(&self, x: f64, branch: f64) -> Option<([(f64, f64); 7], f64)> {
        let l = &self.limits;
        let j = l.jerk;
        let (n, hold_n) = if x >= l.min_acceleration {
            (x, 0.0)
        } else {
            (l.min_acceleration, (l.min_acceleration - x) / j)
        };
        // v_end - v0 = (2m^2 - a0^2 - 2n^2)/(2J) + m h_m + n h_n = -v0
        let parts = [
            -self.v0,
            (self.a0 * self.a0 + 2.0 * n * n) / (2.0 * j),
            -n * hold_n,
        ];
        let rhs = parts.iter().sum::<f64>();
        // (a branch's first member, rhs = 0, up to rounding)
        let rounding = 1e-14 * parts.iter().map(|p| p.abs()).sum::<f64>();
        let rhs = if rhs < 0.0 && rhs >= -rounding {
            0.0
        } else {
            rhs
        };
        if rhs < 0.0 {
            return None;
        }
        // m = ±sqrt(J rhs): the acceleration turns above zero, or (the
        // negative branch) below it, before falling to n
        let free = (j * rhs).sqrt();
        let cap = l.max_acceleration;
        let (m, hold_m) = if branch < 0.0 {
            if -free < l.min_acceleration || -free < n {
                return None;
            }
            if -free < self.a0 && free * free - self.a0 * self.a0 <= 4.0 * j * rounding {
                (self.a0, 0.0)
            } else {
                (-free, 0.0)
            }
        } else if free <= cap {
            (free, 0.0)
        } else {
            (cap, (rhs - cap * cap / j) / cap)
        };
        // (at a branch's first member `m = a0` exactly, up to the rounding
        // of rhs: m^2 = J rhs within J times it)
        let m = if m < self.a0 && (m * m - self.a0 * self.a0).abs() <= 4.0 * j * rounding {
            self.a0
        } else {
            m
        };
        if m < self.a0 {
            return None;
        }
        let pieces = [
            (j, (m - self.a0) / j),
            (0.0, hold_m),
            (-j, (m - n) / j),
            (0.0, 0.0),
            (0.0, hold_n),
            (j, -n / j),
            (0.0, 0.0),
        ];
        // the velocity peaks where the acceleration crosses zero, at most
        // the limit (else the cruise family applies)
        let mut s = LineState {
            position: 0.0,
            velocity: self.v0,
            acceleration: self.a0,
        };
        s = advance(s, pieces[0].0, pieces[0].1);
        s = advance(s, pieces[1].0, pieces[1].1);
        // (on the negative branch the velocity only falls)
        let peak = s.velocity + m * m / (2.0 * j);
        if m > 0.0 && peak > l.max_velocity * (1.0 + STATE_TOLERANCE) {
            return None;
        }
        for p in &pieces[2..] {
            s = advance(s, p.0, p.1);
        }
        Some((pieces, self.distance - s.position))
    }

    /// Every member that covers the distance, to `found`.
    fn roots(&self, mut found: impl FnMut([(f64, f64); 7])) {
        let l = &self.limits;
        let j = l.jerk;
        let amin = l.min_acceleration;
        let span = l.max_velocity - l.min_velocity;
        let longest_hold = 2.0 * span / -amin + 2.0 * (l.max_acceleration - amin) / j;
        let x_lo = amin - longest_hold * j;
        // The members are smooth between the parameters where `m` reaches
        // a bound (where a branch begins) or the cap, or the peak velocity
        // the limit (where the family ends): scan each piece between them
        // on Chebyshev nodes, which include its ends.
        let rhs_at_amin = -self.v0 + (self.a0 * self.a0 + 2.0 * amin * amin) / (2.0 * j);
        let mut breaks = [0.0; 12];
        breaks[..3].copy_from_slice(&[x_lo, amin, 0.0]);
        let mut count = 3;
        let lowest = self.a0.max(0.0);
        for r in [
            lowest * lowest / j,
            l.max_acceleration * l.max_acceleration / j,
            self.a0 * self.a0 / j,
            amin * amin / j,
        ] {
            let square = j * (r + self.v0) - self.a0 * self.a0 / 2.0;
            if square >= 0.0 && -square.sqrt() > amin {
                breaks[count] = -square.sqrt();
                count += 1;
            }
            if r > rhs_at_amin {
                breaks[count] = amin - (r - rhs_at_amin) * j / -amin;
                count += 1;
            }
        }
        // and where the peak velocity `n^2/J - n h_n` reaches the limit
        let vmax = l.max_velocity;
        if -(j * vmax).sqrt() > amin {
            breaks[count] = -(j * vmax).sqrt();
        } else {
            breaks[count] = amin - (vmax - amin * amin / j) * j / -amin;
        }
        count += 1;
        let breaks = &mut breaks[..count];
        breaks.sort_by(f64::total_cmp);
        for pair in breaks.windows(2) {
            let (lo, hi) = (pair[0], pair[1]);
            if lo >= hi {
                continue;
            }
            for branch in [1.0, -1.0] {
                let mut previous: Option<(f64, f64)> = None;
                for i in 0..=PROFILE_SCAN {
                    let c =
                        0.5 * (1.0 - (std::f64::consts::PI * i as f64 / PROFILE_SCAN as f64).cos());
                    let x = (lo + (hi - lo) * c).clamp(lo, hi);
                    let Some((pieces, left)) = self.member(x, branch) else {
                        previous = None;
                        continue;
                    };
                    if left == 0.0 {
                        found(pieces);
                    } else if let Some(p) =
                        previous.filter(|p| p.1 != 0.0 && (left < 0.0) != (p.1 < 0.0))
                    {
                        if let Some(root) = self.bisect(p, (x, left), branch) {
                            found(root);
                        }
                    }
                    previous = Some((x, left));
                }
            }
        }
    }

    /// The member between two parameters whose mismatches have opposite
    /// signs, to the last representable interval.
    fn bisect(&self, mut a: (f64, f64), mut b: (f64, f64), branch: f64) -> Option<[(f64, f64); 7]> {
        loop {
            let mid = 0.5 * (a.0 + b.0);
            if mid <= a.0.min(b.0) || mid >= a.0.max(b.0) {
                break;
            }
            let (_, left) = self.member(mid, branch)?;
            if left == 0.0 {
                return self.member(mid, branch).map(|m| m.0);
            }
            if (left < 0.0) == (a.1 < 0.0) {
                a = (mid, left);
            } else {
                b = (mid, left);
            }
        }
        let x = if a.1.abs() <= b.1.abs() { a.0 } else { b.0 };
        self.member(x, branch).map(|m| m.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> StateLimits {
        StateLimits::new(0.3, 0.6, 0.4, 9.0)
    }

    #[test]
    fn a_stop_ends_at_rest_within_the_limits() {
        let start = LineState {
            position: 0.1,
            velocity: 0.25,
            acceleration: 0.5,
        };
        let stop = stop(start, &limits()).unwrap();
        let end = stop.end();
        assert!(end.velocity.abs() < 1e-15 && end.acceleration.abs() < 1e-15);
        let mut t = 0.0;
        while t < stop.duration() {
            let [_, v, a, _] = stop.state_at(t);
            assert!((-0.4 - 1e-12..=0.6 + 1e-12).contains(&a) && v <= 0.3 + 1e-12);
            t += 1e-4;
        }
    }

    #[test]
    fn from_rest_a_move_to_rest_is_the_paper_profile() {
        let l = limits();
        let ours = to_rest(LineState::default(), 0.4, &l).unwrap();
        let paper =
            crate::JerkLimited::minimum_time(&crate::JerkLimits::new(0.4, 0.3, 0.6, 0.4, 9.0))
                .unwrap();
        assert!((ours.duration() - paper.duration()).abs() < 1e-12);
        assert!((ours.end().position - 0.4).abs() < 1e-12);
    }

    #[test]
    fn bad_states_and_limits_are_refused() {
        let l = limits();
        let s = LineState {
            acceleration: 0.7,
            ..LineState::default()
        };
        assert!(matches!(
            stop(s, &l),
            Err(MintimeError::InvalidState {
                quantity: "acceleration",
                ..
            })
        ));
        let s = LineState {
            velocity: 0.29,
            acceleration: 0.5,
            ..LineState::default()
        };
        assert!(to_rest(s, 1.0, &l).is_err());
        let bad = StateLimits {
            jerk: f64::NAN,
            ..l
        };
        assert!(stop(LineState::default(), &bad).is_err());
        assert!(to_rest(LineState::default(), f64::INFINITY, &l).is_err());
    }
}
