//! The constraint quantities of a mirrored profile in closed form, with their
//! exact gradients *and Hessians* with respect to the free durations, for a
//! Newton-type optimizer (paper eqs. 22 and 26-27).
//!
//! Every section of a mirrored profile is the block recursion of
//! [`FreeDurations`]: `block(d) = block(d-1), hold h_{d-1}, -block(d-1)`. By
//! induction each block returns every layer above `n - d` to zero and moves
//! layer `n - d` monotonically (and point-symmetrically about the block's
//! middle) by
//!
//! ```text
//! A_0 = M,   A_d = A_{d-1} (D_{d-1} + h_{d-1}),   D_0 = 0,   D_d = 2 D_{d-1} + h_{d-1},
//! ```
//!
//! where `M` is the top magnitude and `D_d` the block's duration. So the peak
//! of layer `n - d` in a section is `A_d` (the cruise velocity is
//! `A_{n-1}` of the speed-up section), and since the velocity of each section
//! is point-symmetric about its middle, the section covers
//! `v_start D + (v_end - v_start) D / 2`. With `a = A_{n-1}` and `D` of the
//! speed-up section, `b` and `E` of the braking section and the cruise time
//! `c`:
//!
//! ```text
//! final velocity = a - b,   final position = a D / 2 + a c + a E - b E / 2,
//! duration = D + c + E.
//! ```
//!
//! These are polynomials in the durations, evaluated here on second-order
//! dual numbers: exact to rounding, a few hundred flops, no allocation. They
//! agree with [`crate::constraint_quantities`] (which integrates the layers as
//! [`crate::SCurve`] does) to rounding; that function is the independent check
//! in this crate's tests.

use crate::error::ScurveError;
use crate::profile::{
    check_mirrored, section_free_count, section_recursion, FreeDurations, Section, MAX_ORDER,
};

/// The most free durations of any supported order: `2 (n - 1) + 1`.
pub const MAX_FREE_DURATIONS: usize = 2 * (MAX_ORDER - 1) + 1;

const N: usize = MAX_FREE_DURATIONS;

/// A value with its exact gradient and Hessian with respect to the free
/// durations, laid out as [`crate::Variable::index`] lays them out (speed-up
/// holds, cruise, braking holds); entries past the order's own count are 0.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SecondOrder {
    /// The value.
    pub value: f64,
    /// `d value / d duration_i`.
    pub gradient: [f64; N],
    /// `d^2 value / (d duration_i d duration_j)` (symmetric).
    pub hessian: [[f64; N]; N],
}

impl SecondOrder {
    fn constant(value: f64) -> Self {
        Self {
            value,
            gradient: [0.0; N],
            hessian: [[0.0; N]; N],
        }
    }

    fn variable(value: f64, index: usize) -> Self {
        let mut v = Self::constant(value);
        v.gradient[index] = 1.0;
        v
    }

    fn plus(&self, other: &Self) -> Self {
        self.combine(1.0, other, 1.0)
    }

    /// `alpha self + beta other`.
    fn combine(&self, alpha: f64, other: &Self, beta: f64) -> Self {
        let mut out = Self::constant(alpha * self.value + beta * other.value);
        for i in 0..N {
            out.gradient[i] = alpha * self.gradient[i] + beta * other.gradient[i];
            for j in 0..N {
                out.hessian[i][j] = alpha * self.hessian[i][j] + beta * other.hessian[i][j];
            }
        }
        out
    }

    fn times(&self, other: &Self) -> Self {
        let (a, b) = (self.value, other.value);
        let mut out = Self::constant(a * b);
        for i in 0..N {
            out.gradient[i] = a * other.gradient[i] + b * self.gradient[i];
        }
        for i in 0..N {
            let (gai, gbi) = (self.gradient[i], other.gradient[i]);
            for j in i..N {
                let h = a * other.hessian[i][j]
                    + b * self.hessian[i][j]
                    + (gai * other.gradient[j] + gbi * self.gradient[j]);
                out.hessian[i][j] = h;
                out.hessian[j][i] = h;
            }
        }
        out
    }
}

impl std::ops::Add for SecondOrder {
    type Output = Self;
    fn add(self, other: Self) -> Self {
        self.plus(&other)
    }
}

impl std::ops::Mul for SecondOrder {
    type Output = Self;
    fn mul(self, other: Self) -> Self {
        self.times(&other)
    }
}

/// The quantities an optimizer of a mirrored profile constrains, each with
/// its exact gradient and Hessian with respect to the free durations.
#[derive(Clone, Debug, PartialEq)]
pub struct CurvedQuantities {
    order: usize,
    speed_up_peaks: Vec<SecondOrder>,
    braking_peaks: Vec<SecondOrder>,
    /// The velocity at the end of the profile (0 when the braking section
    /// removes exactly the cruise velocity).
    pub final_velocity: SecondOrder,
    /// The position at the end of the profile.
    pub final_position: SecondOrder,
    /// The total duration (linear in the free durations).
    pub duration: SecondOrder,
}

impl CurvedQuantities {
    /// The profile order.
    pub fn order(&self) -> usize {
        self.order
    }

    /// The reached peak magnitude of `layer` (`1..order`) in `section`;
    /// `None` for the cruise section or a layer outside `1..order`. Layer 1
    /// of the speed-up section is the cruise velocity it reaches; layer 1 of
    /// the braking section is the velocity it *removes* (the cruise velocity
    /// when the profile ends at rest).
    pub fn peak(&self, layer: usize, section: Section) -> Option<&SecondOrder> {
        let peaks = match section {
            Section::SpeedUp => &self.speed_up_peaks,
            Section::Braking => &self.braking_peaks,
            Section::Cruise => return None,
        };
        layer.checked_sub(1).and_then(|i| peaks.get(i))
    }

    /// The reached peaks of layers `1..order` in `section`, indexed by
    /// `layer - 1` (see [`Self::peak`]); empty for the cruise section.
    pub fn peaks(&self, section: Section) -> &[SecondOrder] {
        match section {
            Section::SpeedUp => &self.speed_up_peaks,
            Section::Braking => &self.braking_peaks,
            Section::Cruise => &[],
        }
    }
}

/// The section recursion ([`section_recursion`]) on second-order dual
/// numbers: the peaks indexed by layer - 1, and the section's duration.
fn section(order: usize, top: f64, holds: &[SecondOrder]) -> (Vec<SecondOrder>, SecondOrder) {
    let mut peaks = vec![SecondOrder::constant(0.0); order - 1];
    // level 0 gives the peak of layer n - 1
    let duration = section_recursion(SecondOrder::constant(top), holds, |level, a| {
        peaks[order - 2 - level] = a
    });
    (peaks, duration)
}

/// The constraint quantities of the mirrored order-`order` profile with top
/// magnitude `top` and free durations `free`, in closed form with exact
/// gradients and Hessians (see the module documentation for the formulas).
///
/// ```
/// use waiter_scurve::{quantities_with_hessians, FreeDurations, Section};
/// // n = 3: A1 = J T01, v = A1 (T01 + T12), so d^2 v / dT01 dT12 = J
/// let free = FreeDurations { speed_up: vec![0.1, 0.5], cruise: 0.2, braking: vec![0.05, 0.9] };
/// let q = quantities_with_hessians(3, 9.0, &free)?;
/// let v = q.peak(1, Section::SpeedUp).unwrap();
/// assert!((v.value - 9.0 * 0.1 * 0.6).abs() < 1e-15);
/// assert_eq!(v.hessian[0][1], 9.0);
/// # Ok::<(), waiter_scurve::ScurveError>(())
/// ```
pub fn quantities_with_hessians(
    order: usize,
    top: f64,
    free: &FreeDurations,
) -> Result<CurvedQuantities, ScurveError> {
    check_mirrored(order, top, free)?;
    let m = section_free_count(order);
    let cruise = SecondOrder::variable(free.cruise, m);
    if order == 1 {
        // a single cruise segment at the top layer's value (the velocity)
        return Ok(CurvedQuantities {
            order,
            speed_up_peaks: Vec::new(),
            braking_peaks: Vec::new(),
            final_velocity: SecondOrder::constant(top),
            final_position: cruise.combine(top, &cruise, 0.0),
            duration: cruise,
        });
    }
    let up: Vec<SecondOrder> = (0..m)
        .map(|s| SecondOrder::variable(free.speed_up[s], s))
        .collect();
    let down: Vec<SecondOrder> = (0..m)
        .map(|s| SecondOrder::variable(free.braking[s], m + 1 + s))
        .collect();
    let (speed_up_peaks, d_up) = section(order, top, &up);
    let (braking_peaks, d_down) = section(order, top, &down);
    let a = speed_up_peaks[0];
    let b = braking_peaks[0];
    // a D / 2 + a c + a E - b E / 2 = a (D / 2 + c + E) - b E / 2
    let reach = d_up.combine(0.5, &cruise, 1.0).plus(&d_down);
    let final_position = a.times(&reach).combine(1.0, &b.times(&d_down), -0.5);
    Ok(CurvedQuantities {
        order,
        final_velocity: a.combine(1.0, &b, -1.0),
        final_position,
        duration: d_up.plus(&cruise).plus(&d_down),
        speed_up_peaks,
        braking_peaks,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensitivity::constraint_quantities;

    fn frees(order: usize) -> Vec<FreeDurations> {
        let m = section_free_count(order);
        let mut rng = waiter_testkit::Rng::new(waiter_testkit::DEFAULT_SEED ^ order as u64);
        let mut unit = move || rng.unit();
        (0..40)
            .map(|case| {
                // some holds exactly zero, as at the optimizer's vertices
                let mut hold = |s: usize| {
                    if (case + s).is_multiple_of(5) {
                        0.0
                    } else {
                        0.5 * unit()
                    }
                };
                let speed_up = (0..m).map(&mut hold).collect();
                let braking = (m..2 * m).map(&mut hold).collect();
                FreeDurations {
                    speed_up,
                    cruise: 0.3 * unit(),
                    braking,
                }
            })
            .collect()
    }

    /// Values and gradients equal the integrated profile's
    /// (`constraint_quantities`) for every order.
    #[test]
    fn agrees_with_the_integrated_profile() {
        for order in 1..=MAX_ORDER {
            let top = 7.0;
            for free in frees(order) {
                let q = quantities_with_hessians(order, top, &free).unwrap();
                let r = constraint_quantities(order, top, &free).unwrap();
                let count = 2 * section_free_count(order) + 1;
                let same = |a: &SecondOrder, b: &crate::Sensitive, what: &str| {
                    let scale = b.value.abs().max(1.0);
                    // the integration rounds over up to 127 segments
                    assert!(
                        (a.value - b.value).abs() <= 1e-11 * scale,
                        "order {order} {what}: {} vs {}",
                        a.value,
                        b.value
                    );
                    if b.value.abs() <= 1e-12 * scale {
                        // a section whose innermost hold is 0 reaches no
                        // peak: the integrated maximum has no derivative
                        // there, while the closed form gives the one-sided
                        // derivative for growing holds
                        return;
                    }
                    for i in 0..count {
                        let g = b.gradient[i];
                        assert!(
                            (a.gradient[i] - g).abs() <= 1e-11 * g.abs().max(scale),
                            "order {order} {what} d/d{i}: {} vs {g}",
                            a.gradient[i]
                        );
                    }
                };
                same(&q.duration, &r.duration, "duration");
                same(&q.final_position, r.final_position(), "position");
                if order > 1 {
                    same(&q.final_velocity, &r.final_values[1], "velocity");
                }
                for layer in 1..order {
                    for section in [Section::SpeedUp, Section::Braking] {
                        if layer == 1 && section == Section::Braking {
                            // the velocity braking removes (checked through
                            // the final velocity), not the largest velocity
                            continue;
                        }
                        same(
                            q.peak(layer, section).unwrap(),
                            r.peak(layer, section).unwrap(),
                            &format!("peak {layer} {section:?}"),
                        );
                    }
                }
            }
        }
    }

    /// Hessians equal forward differences of the exact gradients.
    #[test]
    fn hessians_match_differences_of_the_gradients() {
        for order in 2..=MAX_ORDER {
            let m = section_free_count(order);
            let count = 2 * m + 1;
            let all = |q: &CurvedQuantities| {
                let mut v = vec![q.final_position, q.final_velocity, q.duration];
                for layer in 1..order {
                    v.push(*q.peak(layer, Section::SpeedUp).unwrap());
                    v.push(*q.peak(layer, Section::Braking).unwrap());
                }
                v
            };
            for free in frees(order).into_iter().take(10) {
                let base = all(&quantities_with_hessians(order, 3.0, &free).unwrap());
                let h = 1e-7;
                for i in 0..count {
                    let mut f = free.clone();
                    if i < m {
                        f.speed_up[i] += h;
                    } else if i == m {
                        f.cruise += h;
                    } else {
                        f.braking[i - m - 1] += h;
                    }
                    let shifted = all(&quantities_with_hessians(order, 3.0, &f).unwrap());
                    for (k, (b, s)) in base.iter().zip(&shifted).enumerate() {
                        for j in 0..count {
                            let fd = (s.gradient[j] - b.gradient[j]) / h;
                            let exact = b.hessian[i][j];
                            assert!(
                                (fd - exact).abs() <= 1e-5 * exact.abs().max(1.0),
                                "order {order} quantity {k} d2/d{i}d{j}: {fd} vs {exact}"
                            );
                            assert_eq!(exact, b.hessian[j][i], "symmetric");
                        }
                    }
                }
            }
        }
    }
}
