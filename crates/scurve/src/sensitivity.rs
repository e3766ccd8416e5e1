//! Constraint quantities of a mirrored profile with their exact partial
//! derivatives, for the optimizer (paper eqs. 22 and 26-27).
//!
//! The quantities are computed by the very same construction as
//! [`crate::SCurve`] (eq. 17 integration of piecewise polynomials), run on
//! [`Dual`] numbers seeded with the free durations and the top magnitude, so
//! the gradients are exact to rounding: no finite differences.

use crate::error::ScurveError;
use crate::profile::{
    build_layers, check_mirrored, expand_free, FreeDurations, Section, MAX_ORDER,
};
use crate::scalar::{Dual, Scalar};

/// Capacity of the dual numbers used here: enough for the `2 n` variables of
/// the highest order.
pub const MAX_VARIABLES: usize = 2 * MAX_ORDER;

type D = Dual<MAX_VARIABLES>;

/// One of the variables the gradients are taken with respect to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variable {
    /// Speed-up hold duration `s` (see [`FreeDurations::speed_up`]).
    SpeedUp(usize),
    /// The cruise duration.
    Cruise,
    /// Braking hold duration `s` (see [`FreeDurations::braking`]).
    Braking(usize),
    /// The top-layer magnitude `M^n_peak`.
    Top,
}

impl Variable {
    /// The position of this variable in every gradient of an order-`order`
    /// profile: speed-up holds, cruise, braking holds, top (`2 order` in all).
    pub fn index(self, order: usize) -> usize {
        let free = order - 1;
        match self {
            Variable::SpeedUp(s) => s,
            Variable::Cruise => free,
            Variable::Braking(s) => free + 1 + s,
            Variable::Top => 2 * free + 1,
        }
    }
}

/// A value and its gradient with respect to the variables laid out by
/// [`Variable::index`].
#[derive(Clone, Debug, PartialEq)]
pub struct Sensitive {
    /// The value.
    pub value: f64,
    /// `d value / d variable`, one entry per variable.
    pub gradient: Vec<f64>,
}

impl Sensitive {
    fn from_dual(d: D, count: usize) -> Self {
        Self {
            value: d.re,
            gradient: d.eps[..count].to_vec(),
        }
    }

    /// The partial derivative with respect to `variable` of an order-`order`
    /// profile.
    pub fn partial(&self, variable: Variable, order: usize) -> f64 {
        self.gradient
            .get(variable.index(order))
            .copied()
            .unwrap_or(0.0)
    }
}

/// Everything the optimizer constrains, with exact gradients.
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintQuantities {
    /// The profile order.
    pub order: usize,
    /// The value of layers `0..order` at the end of the profile (index =
    /// layer; index 0 is the final position).
    pub final_values: Vec<Sensitive>,
    /// The largest magnitude of each layer `0..order` inside the speed-up
    /// section (index = layer): the reached peaks `M^k_1` for `k >= 2`, the
    /// cruise velocity for `k = 1`.
    pub speed_up_peaks: Vec<Sensitive>,
    /// Likewise inside the braking section: the reached peaks `M^k_2`.
    pub braking_peaks: Vec<Sensitive>,
    /// The total duration.
    pub duration: Sensitive,
}

impl ConstraintQuantities {
    /// The final position (layer 0 at the end).
    pub fn final_position(&self) -> &Sensitive {
        &self.final_values[0]
    }

    /// The reached peak of `layer` in `section` (`None` for the cruise
    /// section or a layer outside `0..order`).
    pub fn peak(&self, layer: usize, section: Section) -> Option<&Sensitive> {
        match section {
            Section::SpeedUp => self.speed_up_peaks.get(layer),
            Section::Braking => self.braking_peaks.get(layer),
            Section::Cruise => None,
        }
    }
}

/// The constraint quantities of the mirrored order-`order` profile with top
/// magnitude `top` and free durations `free`, with exact gradients with
/// respect to every free duration and the top magnitude.
///
/// Where a section's innermost hold is 0, all its peaks are 0 and their
/// gradients here are 0: the largest magnitude has no derivative there.
/// [`crate::quantities_with_hessians`] gives the one-sided derivative (and
/// Hessians) in closed form.
///
/// ```
/// use waiter_scurve::{constraint_quantities, FreeDurations, Variable};
/// let free = FreeDurations { speed_up: vec![0.1, 0.5], cruise: 0.2, braking: vec![0.05, 0.9] };
/// let q = constraint_quantities(3, 9.0, &free)?;
/// // A1 = J T01, so dA1/dT01 = J and dA1/dJ = T01
/// let a1 = &q.speed_up_peaks[2];
/// assert!((a1.value - 0.9).abs() < 1e-15);
/// assert!((a1.partial(Variable::SpeedUp(0), 3) - 9.0).abs() < 1e-15);
/// assert!((a1.partial(Variable::Top, 3) - 0.1).abs() < 1e-15);
/// # Ok::<(), waiter_scurve::ScurveError>(())
/// ```
pub fn constraint_quantities(
    order: usize,
    top: f64,
    free: &FreeDurations,
) -> Result<ConstraintQuantities, ScurveError> {
    check_mirrored(order, top, free)?;
    let count = 2 * order;
    let var = |value: f64, v: Variable| D::variable(value, v.index(order));
    let holds = |values: &[f64], variable: fn(usize) -> Variable| -> Vec<D> {
        values
            .iter()
            .enumerate()
            .map(|(s, &d)| var(d, variable(s)))
            .collect()
    };
    let speed_up = holds(&free.speed_up, Variable::SpeedUp);
    let braking = holds(&free.braking, Variable::Braking);
    let durations = expand_free(&speed_up, var(free.cruise, Variable::Cruise), &braking);
    let layers = build_layers(order, var(top, Variable::Top), &durations);

    let section_peaks = |section: Section| -> Vec<Sensitive> {
        let range = section.segments(order);
        layers[..order]
            .iter()
            .map(|layer| {
                let magnitude = layer.extrema_in_segments(range.start, range.end).map_or(
                    D::zero(),
                    |(min, max)| {
                        if max.value.re().abs() >= min.value.re().abs() {
                            if max.value.re() >= 0.0 {
                                max.value
                            } else {
                                -max.value
                            }
                        } else if min.value.re() >= 0.0 {
                            min.value
                        } else {
                            -min.value
                        }
                    },
                );
                Sensitive::from_dual(magnitude, count)
            })
            .collect()
    };

    Ok(ConstraintQuantities {
        order,
        final_values: layers[..order]
            .iter()
            .map(|l| Sensitive::from_dual(l.final_value(), count))
            .collect(),
        speed_up_peaks: section_peaks(Section::SpeedUp),
        braking_peaks: section_peaks(Section::Braking),
        duration: Sensitive::from_dual(layers[0].end(), count),
    })
}
