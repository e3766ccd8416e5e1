//! Rocking of a rigid block on an accelerating tray (issue 4, item 6).
//!
//! The block rests until the tray acceleration `a(t)` along the move exceeds
//! `g b_rear / h` (it then rocks backward about its rear edge) or falls below
//! `-g b_front / h` (forward about its front edge). About an edge at distance
//! `R` from the centre of mass, with `alpha = atan(b / h)` and tilt `phi`:
//!
//! ```text
//! rear:  I_e phi'' = m R ( a cos(alpha - phi) - g sin(alpha - phi))
//! front: I_e phi'' = m R (-a cos(alpha - phi) - g sin(alpha - phi))
//! ```
//!
//! with `I_e = I_G + m R^2`. When the tilt returns to zero the block lands on
//! the other edge; angular momentum about that edge is conserved, so the
//! rate is multiplied by `(I_G + m (h^2 - b_rear b_front)) / (I_G + m (h^2 +
//! b_new^2))` (Housner's coefficient for a symmetric block). The block tips
//! over when the centre of mass passes over the edge, `phi >= alpha`.
//! Integration is classical fixed-step Runge-Kutta (order 4); impacts are
//! located by bisection inside the step.

use serde::Serialize;

use crate::error::{non_negative, positive, Result};

/// Below this rate (rad/s) right after an impact, the block is back at rest.
pub const REST_RATE: f64 = 1e-4;

/// Impacts are located to this time (s).
pub const IMPACT_TIME_TOLERANCE: f64 = 1e-12;

/// A rigid block for rocking in the vertical plane of the move.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Block {
    /// Centre-of-mass height above the tray `h` (m).
    pub height: f64,
    /// Horizontal distance from the centre of mass back to the rear edge (m).
    pub rear: f64,
    /// Horizontal distance from the centre of mass forward to the front edge (m).
    pub front: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Moment of inertia about the centre of mass, for rotation in the
    /// plane of the move (kg m^2).
    pub inertia: f64,
}

impl Block {
    /// Check every field: all finite and positive.
    ///
    /// # Errors
    /// [`crate::StabilityError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<()> {
        positive("block.height", self.height)?;
        positive("block.rear", self.rear)?;
        positive("block.front", self.front)?;
        positive("block.mass", self.mass)?;
        positive("block.inertia", self.inertia)?;
        Ok(())
    }

    /// A uniform rectangular block of length `rear + front` and height
    /// `2 h`, with its centre of mass at height `h` (its inertia).
    pub fn uniform(height: f64, rear: f64, front: f64, mass: f64) -> Self {
        let length = rear + front;
        Self {
            height,
            rear,
            front,
            mass,
            inertia: mass * (length * length + 4.0 * height * height) / 12.0,
        }
    }

    /// Static speed-up limit `g b_rear / h` (m/s^2).
    pub fn critical_speed_up(&self, gravity: f64) -> f64 {
        gravity * self.rear / self.height
    }

    /// Static braking limit `g b_front / h` (m/s^2).
    pub fn critical_braking(&self, gravity: f64) -> f64 {
        gravity * self.front / self.height
    }

    fn lever(&self, edge: Edge) -> (f64, f64, f64) {
        let b = match edge {
            Edge::Rear => self.rear,
            Edge::Front => self.front,
        };
        let radius = b.hypot(self.height);
        let alpha = (b / self.height).atan();
        let inertia = self.inertia + self.mass * radius * radius;
        (alpha, self.mass * radius / inertia, inertia)
    }

    /// Rate multiplier when landing on `new` edge after rocking on the other.
    fn restitution(&self, new: Edge) -> f64 {
        let b_new = match new {
            Edge::Rear => self.rear,
            Edge::Front => self.front,
        };
        let h2 = self.height * self.height;
        (self.inertia + self.mass * (h2 - self.rear * self.front))
            / (self.inertia + self.mass * (h2 + b_new * b_new))
    }

    /// Potential plus kinetic energy relative to rest (J) while rocking on
    /// `edge` with tilt `tilt` and rate `rate` (for energy checks).
    pub fn energy(&self, edge: Edge, tilt: f64, rate: f64, gravity: f64) -> f64 {
        let (alpha, _, inertia) = self.lever(edge);
        let b = match edge {
            Edge::Rear => self.rear,
            Edge::Front => self.front,
        };
        let radius = b.hypot(self.height);
        0.5 * inertia * rate * rate
            + self.mass * gravity * (radius * (alpha - tilt).cos() - self.height)
    }
}

/// The edge a block rocks about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Edge {
    /// Leaning back (speeding up).
    Rear,
    /// Leaning forward (braking).
    Front,
}

/// What the motion did to the payload.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// Never lifted.
    Stable,
    /// Lifted and did not tip over (settled, or still rocking at the end of
    /// the settle time).
    Wobble,
    /// The centre of mass passed over an edge.
    TipOver,
}

/// Settings for [`simulate`]; plain data with documented defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RockingSettings {
    /// Gravitational acceleration (m/s^2). Default [`crate::PAPER_GRAVITY`].
    pub gravity: f64,
    /// Runge-Kutta step (s). Default 1e-4.
    pub step: f64,
    /// Time simulated after the motion ends, at zero acceleration (s).
    /// Default 2.
    pub settle_time: f64,
    /// Static friction coefficient for the sliding flag; `None` never
    /// flags sliding. Default `None`.
    pub friction: Option<f64>,
}

impl Default for RockingSettings {
    fn default() -> Self {
        Self {
            gravity: crate::PAPER_GRAVITY,
            step: 1e-4,
            settle_time: 2.0,
            friction: None,
        }
    }
}

impl RockingSettings {
    /// Check every field.
    ///
    /// # Errors
    /// [`crate::StabilityError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<()> {
        positive("gravity", self.gravity)?;
        positive("step", self.step)?;
        non_negative("settle_time", self.settle_time)?;
        if let Some(mu) = self.friction {
            non_negative("friction", mu)?;
        }
        Ok(())
    }
}

/// One state of the simulation, handed to an observer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RockingSample {
    /// Time (s).
    pub time: f64,
    /// The rocking edge, `None` at rest.
    pub edge: Option<Edge>,
    /// Tilt about that edge (rad, >= 0).
    pub tilt: f64,
    /// Tilt rate (rad/s).
    pub rate: f64,
}

impl RockingSample {
    /// Tilt with a sign: positive leaning back, negative leaning forward (rad).
    pub fn signed_tilt(&self) -> f64 {
        match self.edge {
            Some(Edge::Front) => -self.tilt,
            _ => self.tilt,
        }
    }
}

/// The result of [`simulate`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RockingOutcome {
    /// Stable, wobble or tip-over.
    pub verdict: Verdict,
    /// Largest tilt reached (rad), with the edge it was on.
    pub max_tilt: f64,
    /// The edge of the largest tilt, `None` when stable.
    pub max_tilt_edge: Option<Edge>,
    /// When the block first lifted (s).
    pub lift_off_time: Option<f64>,
    /// When it tipped over (s).
    pub tip_over_time: Option<f64>,
    /// Impacts on return.
    pub impacts: usize,
    /// `|a(t)| > g mu` at some step (only with a friction coefficient).
    pub slides: bool,
}

/// Simulate `block` on a tray with acceleration `acceleration(t)` (m/s^2,
/// along the move) for `t` in `[0, duration]`, then `settle_time` more at
/// zero acceleration.
///
/// # Errors
/// [`crate::StabilityError::InvalidValue`] for a bad block, setting or
/// duration.
pub fn simulate(
    block: &Block,
    acceleration: impl Fn(f64) -> f64,
    duration: f64,
    settings: &RockingSettings,
) -> Result<RockingOutcome> {
    simulate_observed(block, acceleration, duration, settings, |_| {})
}

/// [`simulate`], calling `observer` at every step (and at impacts).
///
/// # Errors
/// As [`simulate`].
pub fn simulate_observed(
    block: &Block,
    acceleration: impl Fn(f64) -> f64,
    duration: f64,
    settings: &RockingSettings,
    mut observer: impl FnMut(RockingSample),
) -> Result<RockingOutcome> {
    block.validate()?;
    settings.validate()?;
    non_negative("duration", duration)?;
    let g = settings.gravity;
    let end = duration + settings.settle_time;
    let accel = |t: f64| if t <= duration { acceleration(t) } else { 0.0 };
    let crit_rear = block.critical_speed_up(g);
    let crit_front = block.critical_braking(g);
    let sliding_limit = settings.friction.map(|mu| g * mu);

    let mut outcome = RockingOutcome {
        verdict: Verdict::Stable,
        max_tilt: 0.0,
        max_tilt_edge: None,
        lift_off_time: None,
        tip_over_time: None,
        impacts: 0,
        slides: false,
    };
    let mut edge: Option<Edge> = None;
    let (mut tilt, mut rate) = (0.0f64, 0.0f64);
    let mut t = 0.0f64;
    let n_steps = (end / settings.step).ceil().max(1.0) as u64;
    let mut step_index = 0u64;
    observer(RockingSample {
        time: 0.0,
        edge: None,
        tilt: 0.0,
        rate: 0.0,
    });
    while step_index < n_steps {
        let t_next = ((step_index + 1) as f64 * settings.step).min(end);
        let a_now = accel(t);
        if let Some(limit) = sliding_limit {
            if a_now.abs() > limit {
                outcome.slides = true;
            }
        }
        if edge.is_none() {
            edge = lifting(a_now, crit_rear, crit_front);
            if edge.is_none() {
                let a_next = accel(t_next);
                if lifting(a_next, crit_rear, crit_front).is_some() {
                    // Lifts inside the step: find when, by bisection.
                    let (mut lo, mut hi) = (t, t_next);
                    while hi - lo > IMPACT_TIME_TOLERANCE {
                        let mid = 0.5 * (lo + hi);
                        if lifting(accel(mid), crit_rear, crit_front).is_some() {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    t = hi;
                    edge = lifting(accel(hi), crit_rear, crit_front);
                }
            }
            if edge.is_some() && outcome.lift_off_time.is_none() {
                outcome.lift_off_time = Some(t);
                outcome.verdict = Verdict::Wobble;
            }
        }
        match edge {
            None => {
                t = t_next;
                step_index += 1;
            }
            Some(e) => {
                let (alpha, gain, _) = block.lever(e);
                let sign = if e == Edge::Rear { 1.0 } else { -1.0 };
                let f = |time: f64, phi: f64| {
                    gain * (sign * accel(time) * (alpha - phi).cos() - g * (alpha - phi).sin())
                };
                let (phi1, w1) = rk4(&f, t, tilt, rate, t_next - t);
                if phi1 < 0.0 {
                    // Landed inside the step: find when, by bisection.
                    let (mut lo, mut hi) = (0.0, t_next - t);
                    while hi - lo > IMPACT_TIME_TOLERANCE {
                        let mid = 0.5 * (lo + hi);
                        if rk4(&f, t, tilt, rate, mid).0 < 0.0 {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    let (_, w_impact) = rk4(&f, t, tilt, rate, hi);
                    t += hi;
                    outcome.impacts += 1;
                    let other = if e == Edge::Rear {
                        Edge::Front
                    } else {
                        Edge::Rear
                    };
                    let new_rate = -block.restitution(other) * w_impact;
                    tilt = 0.0;
                    if new_rate < REST_RATE {
                        edge = None;
                        rate = 0.0;
                    } else {
                        edge = Some(other);
                        rate = new_rate;
                    }
                    observer(RockingSample {
                        time: t,
                        edge,
                        tilt,
                        rate,
                    });
                    if t >= t_next {
                        step_index += 1;
                    }
                    continue;
                }
                tilt = phi1;
                rate = w1;
                t = t_next;
                step_index += 1;
                if tilt > outcome.max_tilt {
                    outcome.max_tilt = tilt;
                    outcome.max_tilt_edge = Some(e);
                }
                if tilt >= alpha {
                    outcome.verdict = Verdict::TipOver;
                    outcome.tip_over_time = Some(t);
                    observer(RockingSample {
                        time: t,
                        edge,
                        tilt,
                        rate,
                    });
                    return Ok(outcome);
                }
            }
        }
        observer(RockingSample {
            time: t,
            edge,
            tilt,
            rate,
        });
    }
    Ok(outcome)
}

/// The edge a resting block lifts on at tray acceleration `a`, if any.
fn lifting(a: f64, crit_rear: f64, crit_front: f64) -> Option<Edge> {
    if a > crit_rear {
        Some(Edge::Rear)
    } else if -a > crit_front {
        Some(Edge::Front)
    } else {
        None
    }
}

fn rk4(f: &impl Fn(f64, f64) -> f64, t: f64, phi: f64, w: f64, h: f64) -> (f64, f64) {
    let k1p = w;
    let k1w = f(t, phi);
    let k2p = w + 0.5 * h * k1w;
    let k2w = f(t + 0.5 * h, phi + 0.5 * h * k1p);
    let k3p = w + 0.5 * h * k2w;
    let k3w = f(t + 0.5 * h, phi + 0.5 * h * k2p);
    let k4p = w + h * k3w;
    let k4w = f(t + h, phi + h * k3p);
    (
        phi + h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p),
        w + h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w),
    )
}
