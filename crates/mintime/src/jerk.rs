//! The jerk-limited case (`n = 3`) in closed form and fixed-size storage:
//! [`JerkLimited`] plans and evaluates without allocating.

use waiter_scurve::{FreeDurations, Section};

use crate::error::{Field, MintimeError};
use crate::request::{positive, Method, Request, Solution};
use crate::section::{cruise, reach_caps, reached};

/// Newton iterations allowed to the one quartic of [`JerkLimited::minimum_time`]
/// (a monotone convex function: it converges from above in a handful).
const QUARTIC_ITERATIONS: usize = 60;
/// A Newton step on the quartic at most this fraction of the root ends the
/// iteration: the next step would be below its square, ~1e-16.
const QUARTIC_CONVERGED: f64 = 1e-8;

/// A rest-to-rest jerk-limited profile: seven segments, jerk `+J, 0, -J, 0,
/// -J, 0, +J`, stored as the state at each segment's start. `Copy`, no heap.
///
/// ```
/// use waiter_mintime::{JerkLimited, JerkLimits};
/// // Table V, A1 = 0.7: 1.98373 s
/// let p = JerkLimited::minimum_time(&JerkLimits::new(0.4, 0.3, 0.7, 0.4, 9.0))?;
/// assert_eq!(format!("{:.5}", p.duration()), "1.98373");
/// let [position, velocity, _, _] = p.state_at(p.duration());
/// assert!((position - 0.4).abs() < 1e-15 && velocity.abs() < 1e-15);
/// # Ok::<(), waiter_mintime::MintimeError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JerkLimited {
    jerk: f64,
    durations: [f64; 7],
    knots: [f64; 8],
    /// Position, velocity, acceleration at the start of each segment.
    starts: [[f64; 3]; 7],
    reached: [f64; 3],
}

const PATTERN: [f64; 7] = [1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0];

/// The inputs of a rest-to-rest jerk-limited move: distance `S` (m),
/// velocity cap `V` (m/s), speed-up cap `A1` and braking cap `A2` (m/s^2,
/// both positive) and jerk `J` (m/s^3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JerkLimits {
    /// Distance `S` (m).
    pub distance: f64,
    /// Velocity cap `V` (m/s).
    pub velocity: f64,
    /// Speed-up acceleration cap `A1` (m/s^2).
    pub speed_up: f64,
    /// Braking deceleration cap `A2` (m/s^2, positive).
    pub braking: f64,
    /// Jerk `J` (m/s^3).
    pub jerk: f64,
}

impl JerkLimits {
    /// The limits `S, V, A1, A2, J` in that order (as
    /// [`Request::jerk_limited`] takes them).
    pub fn new(distance: f64, velocity: f64, speed_up: f64, braking: f64, jerk: f64) -> Self {
        Self {
            distance,
            velocity,
            speed_up,
            braking,
            jerk,
        }
    }

    /// Check every field is finite and positive.
    ///
    /// # Errors
    /// [`MintimeError::InvalidField`] naming the first field that is not.
    pub fn validate(&self) -> Result<(), MintimeError> {
        positive(Field::Distance, self.distance)?;
        positive(Field::Velocity, self.velocity)?;
        positive(Field::SpeedUp { layer: 2 }, self.speed_up)?;
        positive(Field::Braking { layer: 2 }, self.braking)?;
        positive(Field::Top, self.jerk)
    }
}

/// The shortest section reaching velocity `v` with acceleration cap `a`:
/// `(rise, hold, duration)`.
#[inline]
fn section(v: f64, a: f64, jerk: f64) -> (f64, f64, f64) {
    if a * a <= jerk * v {
        let rise = a / jerk;
        let hold = v / a - rise;
        (rise, hold, 2.0 * rise + hold)
    } else {
        let rise = (v / jerk).sqrt();
        (rise, 0.0, 2.0 * rise)
    }
}

/// Distance a section speeding up to `v` covers: `v D / 2`.
#[inline]
fn covered(v: f64, a: f64, jerk: f64) -> f64 {
    v * section(v, a, jerk).2 / 2.0
}

impl JerkLimited {
    /// From the holds: `T01, T12` (speed-up), the cruise `T34`, `T45, T56`
    /// (braking); the mirrored `T23 = T01`, `T67 = T45`.
    pub fn from_holds(jerk: f64, speed_up: [f64; 2], cruise: f64, braking: [f64; 2]) -> Self {
        let durations = [
            speed_up[0],
            speed_up[1],
            speed_up[0],
            cruise,
            braking[0],
            braking[1],
            braking[0],
        ];
        let mut knots = [0.0; 8];
        let mut starts = [[0.0; 3]; 7];
        let mut state = [0.0f64; 3];
        for k in 0..7 {
            starts[k] = state;
            knots[k + 1] = knots[k] + durations[k];
            let (t, j) = (durations[k], jerk * PATTERN[k]);
            let [p, v, a] = state;
            state = [
                p + t * (v + t * (a / 2.0 + t * j / 6.0)),
                v + t * (a + t * j / 2.0),
                a + t * j,
            ];
        }
        let peak_velocity = starts[3][1];
        Self {
            jerk,
            durations,
            knots,
            starts,
            reached: [peak_velocity, jerk * speed_up[0], jerk * braking[0]],
        }
    }

    /// The minimum-time profile for distance `S`, velocity cap `V`,
    /// speed-up cap `A1`, braking cap `A2` and jerk `J` (all > 0): the
    /// same optimum as [`crate::minimum_time`] (and Ruckig), in closed form
    /// but for one monotone quartic when exactly one section reaches its
    /// acceleration cap and `V` is not reached. Does not allocate.
    ///
    /// # Errors
    /// [`MintimeError::InvalidField`] naming a non-finite or non-positive input.
    pub fn minimum_time(limits: &JerkLimits) -> Result<Self, MintimeError> {
        limits.validate()?;
        let JerkLimits {
            distance,
            velocity,
            speed_up: accel,
            braking: decel,
            jerk,
        } = *limits;
        let total = |v: f64| covered(v, accel, jerk) + covered(v, decel, jerk);
        let at_cap = total(velocity);
        let (v, cruise) = if at_cap <= distance {
            (velocity, (distance - at_cap) / velocity)
        } else {
            // Below V: each section is either capped (quadratic in v) or not
            // (v^1.5 / sqrt(J)); the thresholds are v = A^2 / J.
            let (small, large) = if accel <= decel {
                (accel, decel)
            } else {
                (decel, accel)
            };
            let (v_small, v_large) = (small * small / jerk, large * large / jerk);
            let v = if distance <= total(v_small.min(velocity)) {
                // neither capped: 2 v^1.5 / sqrt(J) = S
                let root = (distance * jerk.sqrt() / 2.0).cbrt();
                root * root
            } else if v_large < velocity && total(v_large) <= distance {
                // both capped: v^2 (1/A1 + 1/A2) / 2 + v (A1 + A2) / (2 J) = S
                let qa = 0.5 * (1.0 / accel + 1.0 / decel);
                let qb = 0.5 * (accel + decel) / jerk;
                2.0 * distance / (qb + (qb * qb + 4.0 * qa * distance).sqrt())
            } else {
                // the smaller cap binds: w = sqrt(v),
                // f(w) = w^4 / (2 a) + w^3 / sqrt(J) + w^2 a / (2 J) - S = 0
                let (c4, c3, c2) = (0.5 / small, 1.0 / jerk.sqrt(), 0.5 * small / jerk);
                let f = |w: f64| ((c4 * w + c3) * w + c2) * w * w - distance;
                let df = |w: f64| ((4.0 * c4 * w + 3.0 * c3) * w + 2.0 * c2) * w;
                // Every term is positive, so the root is below both
                // sqrt(min(A_large^2 / J, V)) and (S / c4)^(1/4): Newton
                // from the smaller descends monotonically (f is convex).
                let mut w = v_large
                    .min(velocity)
                    .sqrt()
                    .min((distance / c4).sqrt().sqrt());
                for _ in 0..QUARTIC_ITERATIONS {
                    let step = f(w) / df(w);
                    let next = w - step;
                    // Stop when Newton no longer moves down (or NaN)...
                    if next.is_nan() || next >= w {
                        break;
                    }
                    w = next;
                    // ... or after a step this small: convergence is
                    // quadratic, so the error left is ~1e-16 of w.
                    if step <= QUARTIC_CONVERGED * w {
                        break;
                    }
                }
                w * w
            };
            (v.min(velocity), 0.0)
        };
        let (r1, h1, _) = section(v, accel, jerk);
        let (r2, h2, _) = section(v, decel, jerk);
        Ok(Self::from_holds(jerk, [r1, h1], cruise, [r2, h2]))
    }

    /// Algorithm 1 for `n = 3`: every cap reached exactly. Does not allocate
    /// on success.
    ///
    /// # Errors
    /// [`MintimeError::InvalidField`]; [`MintimeError::Infeasible`] naming
    /// the negative segment (`T12`, `T56` or `T34`).
    pub fn divide_and_concur(limits: &JerkLimits) -> Result<Self, MintimeError> {
        limits.validate()?;
        let (velocity, jerk) = (limits.velocity, limits.jerk);
        let (mut up, mut down) = ([0.0; 2], [0.0; 2]);
        let section = |section, cap, holds: &mut [f64; 2]| {
            reach_caps(3, section, jerk, &[cap, velocity], holds)
        };
        let d_up = section(Section::SpeedUp, limits.speed_up, &mut up)?;
        let d_down = section(Section::Braking, limits.braking, &mut down)?;
        let cruise = cruise(3, limits.distance, velocity, d_up, d_down)?;
        Ok(Self::from_holds(jerk, up, cruise, down))
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.knots[7]
    }

    /// The seven segment durations `T01 .. T67` (s).
    pub fn durations(&self) -> &[f64; 7] {
        &self.durations
    }

    /// The reached cruise velocity (m/s).
    pub fn reached_velocity(&self) -> f64 {
        self.reached[0]
    }

    /// The reached speed-up acceleration `A1` (m/s^2).
    pub fn reached_speed_up(&self) -> f64 {
        self.reached[1]
    }

    /// The reached braking deceleration `A2` (m/s^2, positive).
    pub fn reached_braking(&self) -> f64 {
        self.reached[2]
    }

    /// `[position, velocity, acceleration, jerk]` at `t` (clamped to the
    /// profile; at rest at both ends).
    #[inline]
    pub fn state_at(&self, t: f64) -> [f64; 4] {
        let t = if t < 0.0 { 0.0 } else { t.min(self.duration()) };
        let k = self.knots[1..7].partition_point(|&knot| knot <= t);
        let tau = if t >= self.duration() {
            self.durations[6]
        } else {
            t - self.knots[k]
        };
        let j = self.jerk * PATTERN[k];
        let [p, v, a] = self.starts[k];
        [
            p + tau * (v + tau * (a / 2.0 + tau * j / 6.0)),
            v + tau * (a + tau * j / 2.0),
            a + tau * j,
            j,
        ]
    }

    /// The paper's free durations `[T01, T12]`, `T34`, `[T45, T56]`.
    pub fn free_durations(&self) -> FreeDurations {
        let d = &self.durations;
        FreeDurations {
            speed_up: vec![d[0], d[1]],
            cruise: d[3],
            braking: vec![d[4], d[5]],
        }
    }

    /// The full [`Solution`] (an `SCurve` of `waiter-scurve`) for `method`,
    /// for the move of `limits`.
    ///
    /// # Errors
    /// Only if the durations were invalid (not for a planned profile).
    pub fn to_solution(
        &self,
        limits: &JerkLimits,
        method: Method,
    ) -> Result<Solution, MintimeError> {
        let request = Request::jerk_limited(
            limits.distance,
            limits.velocity,
            limits.speed_up,
            limits.braking,
            self.jerk,
        );
        let free = self.free_durations();
        let reached = reached(self.jerk, &free);
        Solution::build(method, &request, free, reached)
    }
}
