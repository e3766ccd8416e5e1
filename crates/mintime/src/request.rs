//! The validated input of every planner.

use waiter_scurve::{section_free_count, FreeDurations, SCurve, Section, MAX_ORDER};

use crate::error::{Field, MintimeError};

/// The caps of one intermediate layer (`2..n-1`) in the two sections.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayerCaps {
    /// The cap while speeding up (`M^k_1peak`, e.g. `A1peak`), > 0.
    pub speed_up: f64,
    /// The cap while braking (`M^k_2peak`, e.g. `A2peak`), > 0, as a magnitude.
    pub braking: f64,
}

/// A rest-to-rest move and the peaks a user allows (paper section III).
///
/// Units are SI: metres, m/s, m/s^2, m/s^3, ... (or radians for a joint).
///
/// ```
/// use waiter_mintime::Request;
/// // The paper's Fig. 5 input: J = 100, A1 = 8, A2 = 4, V = 0.8, S = 0.2
/// let request = Request::jerk_limited(0.2, 0.8, 8.0, 4.0, 100.0);
/// assert!(request.validate().is_ok());
/// assert!(Request::jerk_limited(-0.2, 0.8, 8.0, 4.0, 100.0).validate().is_err());
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Request {
    /// The profile order `n` (3 = jerk-limited), `1..=7`.
    pub order: usize,
    /// The distance `S = M^0_peak` (m), > 0.
    pub distance: f64,
    /// The velocity cap `V = M^1_peak` (m/s), > 0.
    pub velocity: f64,
    /// The caps of layers `2..n-1` in order (`layers[0]` is the
    /// acceleration); empty for `n <= 2`.
    pub layers: Vec<LayerCaps>,
    /// The top-layer magnitude `M^n_peak` (the jerk for `n = 3`), > 0. For
    /// `n = 1` the top layer is the velocity and this field is not used.
    pub top: f64,
}

impl Request {
    /// An order-`n` request whose caps grow by `growth` per layer: layer
    /// `k` (`2..n-1`) is capped at `speed_up growth^(k-2)` and
    /// `braking growth^(k-2)`, the top layer at `speed_up growth^(n-2)`.
    ///
    /// ```
    /// let r = waiter_mintime::Request::with_growing_caps(5, 0.4, 0.3, 0.7, 0.4, 10.0);
    /// assert_eq!(r.layers.len(), 3);
    /// assert!((r.layers[2].braking - 40.0).abs() < 1e-12 && (r.top - 700.0).abs() < 1e-9);
    /// ```
    pub fn with_growing_caps(
        order: usize,
        distance: f64,
        velocity: f64,
        speed_up: f64,
        braking: f64,
        growth: f64,
    ) -> Self {
        let mut layers = Vec::new();
        let mut scale = 1.0;
        for _ in 2..order {
            layers.push(LayerCaps {
                speed_up: speed_up * scale,
                braking: braking * scale,
            });
            scale *= growth;
        }
        Self {
            order,
            distance,
            velocity,
            layers,
            top: speed_up * scale,
        }
    }

    /// A 3rd-order (jerk-limited) request: distance `S`, velocity cap `V`,
    /// speed-up acceleration cap `A1`, braking deceleration cap `A2` (a
    /// positive magnitude) and jerk `J`.
    pub fn jerk_limited(distance: f64, velocity: f64, accel: f64, decel: f64, jerk: f64) -> Self {
        Self {
            order: 3,
            distance,
            velocity,
            layers: vec![LayerCaps {
                speed_up: accel,
                braking: decel,
            }],
            top: jerk,
        }
    }

    /// Checks the order, the number of layer caps and that every value is
    /// finite and positive; errors name the field.
    pub fn validate(&self) -> Result<(), MintimeError> {
        if !(1..=MAX_ORDER).contains(&self.order) {
            return Err(MintimeError::UnsupportedOrder {
                order: self.order,
                max: MAX_ORDER,
            });
        }
        let expected = self.order.saturating_sub(2);
        if self.layers.len() != expected {
            return Err(MintimeError::LayerCount {
                order: self.order,
                expected,
                got: self.layers.len(),
            });
        }
        positive(Field::Distance, self.distance)?;
        positive(Field::Velocity, self.velocity)?;
        for (i, caps) in self.layers.iter().enumerate() {
            positive(Field::SpeedUp { layer: i + 2 }, caps.speed_up)?;
            positive(Field::Braking { layer: i + 2 }, caps.braking)?;
        }
        if self.order > 1 {
            positive(Field::Top, self.top)?;
        }
        Ok(())
    }

    /// The magnitude of the profile's top layer: `top`, or the velocity cap
    /// for `n = 1`.
    pub fn top_magnitude(&self) -> f64 {
        if self.order == 1 {
            self.velocity
        } else {
            self.top
        }
    }

    /// The cap of layer `k` (`2..n-1`) in `section`; `None` otherwise.
    pub fn cap(&self, layer: usize, section: Section) -> Option<f64> {
        let caps = self.layers.get(layer.checked_sub(2)?)?;
        match section {
            Section::SpeedUp => Some(caps.speed_up),
            Section::Braking => Some(caps.braking),
            Section::Cruise => None,
        }
    }

    /// The caps on the section's levels, innermost first: level `j` of a
    /// section (`1..n-1`) peaks layer `n - j`, so this is the caps of layers
    /// `n-1, n-2, ..., 2`.
    pub(crate) fn level_caps(&self, section: Section) -> Vec<f64> {
        (2..self.order)
            .rev()
            .filter_map(|layer| self.cap(layer, section))
            .collect()
    }
}

/// `Ok` for a finite, positive `value`; otherwise the error `invalid`
/// builds from it.
pub(crate) fn require_positive(
    value: f64,
    invalid: impl FnOnce(f64) -> MintimeError,
) -> Result<(), MintimeError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(value))
    }
}

/// A request field that must be finite and positive.
pub(crate) fn positive(field: Field, value: f64) -> Result<(), MintimeError> {
    require_positive(value, |value| MintimeError::InvalidField {
        field,
        value,
        requirement: "> 0",
    })
}

/// How a [`Solution`] was planned.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// [`crate::minimum_time`]: the exact optimum of the family.
    MinimumTime,
    /// [`crate::divide_and_concur`]: Algorithm 1, every cap reached.
    DivideAndConcur,
    /// [`crate::optimize`]: Algorithm 2 by SQP with Clarabel.
    Optimize,
}

impl Method {
    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Method::MinimumTime => "minimum-time",
            Method::DivideAndConcur => "divide-and-concur",
            Method::Optimize => "optimize",
        }
    }
}

/// The peaks a planned profile reaches.
#[derive(Clone, Debug, PartialEq)]
pub struct Reached {
    /// The cruise velocity (m/s), `<= V`.
    pub velocity: f64,
    /// The speed-up peaks of layers `2..n-1` (`speed_up[0]` = `A1`).
    pub speed_up: Vec<f64>,
    /// The braking peak magnitudes of layers `2..n-1` (`braking[0]` = `A2`).
    pub braking: Vec<f64>,
}

/// The relative error in the distance a planned profile may have (1e-6):
/// the exact solvers are at rounding (1e-12), the optimizer at its
/// constraint tolerance; anything further is a failure
/// ([`MintimeError::IllConditioned`]).
pub const COVERAGE_TOLERANCE: f64 = 1e-6;

/// A planned rest-to-rest profile: immutable, query its [`SCurve`].
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// The planner that produced it.
    pub method: Method,
    /// The paper's free durations.
    pub free: FreeDurations,
    /// The profile.
    pub profile: SCurve,
    /// The peaks it reaches.
    pub reached: Reached,
    /// SQP iterations ([`Method::Optimize`] only).
    pub iterations: Option<usize>,
    /// The largest scaled constraint violation ([`Method::Optimize`] only).
    pub constraint_violation: Option<f64>,
}

impl Solution {
    /// The total duration (s).
    pub fn duration(&self) -> f64 {
        self.profile.duration()
    }

    pub(crate) fn build(
        method: Method,
        request: &Request,
        free: FreeDurations,
        reached: Reached,
    ) -> Result<Self, MintimeError> {
        let profile = SCurve::from_free_durations(request.order, request.top_magnitude(), &free)?;
        // Every planner's self-check: the profile covers the distance (caps
        // many orders of magnitude apart can defeat the arithmetic, and a
        // profile that stops short must not be used).
        let covered = profile.final_state().position();
        let within = (covered - request.distance).abs() <= COVERAGE_TOLERANCE * request.distance;
        if !within {
            return Err(MintimeError::IllConditioned {
                distance: request.distance,
                covered,
            });
        }
        Ok(Self {
            method,
            free,
            profile,
            reached,
            iterations: None,
            constraint_violation: None,
        })
    }
}

/// The holds of a mirrored section of depth `levels` expanded into the
/// paper's segment numbering: hold `s` of the speed-up section is
/// `T_{2^s - 1, 2^s}`, of the braking section `T_{mid - 1 + 2^s, mid + 2^s}`;
/// `None` gives the cruise `T_{mid - 1, mid}`.
pub(crate) fn segment_name(order: usize, section: Section, level: usize) -> String {
    let mid = 1usize << (order - 1);
    let start = match section {
        Section::SpeedUp => (1usize << level) - 1,
        Section::Braking => mid - 1 + (1usize << level),
        Section::Cruise => mid - 1,
    };
    let end = start + 1;
    if end < 10 {
        format!("T{start}{end}")
    } else {
        format!("T{start},{end}")
    }
}

/// The number of holds per section.
pub(crate) fn levels(order: usize) -> usize {
    section_free_count(order)
}
