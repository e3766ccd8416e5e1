//! One mirrored s-curve section, the core every planner builds on.
//!
//! A section of an order-`n` profile is `n - 1` nested levels; level `j`
//! holds layer `n - 1 - j` at its peak for `h_j` and its peak follows
//! [`section_recursion`]: `P_{j+1} = P_j (D_j + h_j)`, `D_{j+1} = 2 D_j + h_j`
//! with `P_0` the top magnitude. The planners differ only in how they pick
//! the holds:
//!
//! - [`reach_caps`] (Algorithm 1, eqs. 19-20) inverts the recursion so every
//!   level reaches its cap: `h_j = cap_j / P_j - D_j`;
//! - [`shortest_section`] (the exact minimum time) raises each peak until
//!   its cap binds or its hold reaches zero;
//! - the optimizer takes the holds as variables.
//!
//! Whatever the holds, the peaks reached are the recursion's ([`reached`]),
//! and the cruise that makes the distance is eq. 21 ([`cruise`]).

use waiter_scurve::{bracketed_root, section_recursion, FreeDurations, Section, MAX_ORDER};

use crate::error::MintimeError;
use crate::request::{segment_name, Reached};

/// A computed hold counts as zero, not negative, down to this fraction of
/// the section's time scale: rounding in `cap / peak - duration` when a cap
/// is reached exactly at the end of the previous level.
pub const NEGATIVE_SEGMENT_TOLERANCE: f64 = 1e-12;

/// Algorithm 1 on one section: level by level from the top magnitude `top`,
/// the hold that makes the level reach `targets[j]` (the caps of layers
/// `n-1, ..., 2`, then the cruise velocity). Writes `holds[j]` (as many as
/// `targets`) and returns the section's duration. Does not allocate on
/// success.
///
/// # Errors
/// [`MintimeError::Infeasible`] naming the first negative hold in the
/// paper's notation (the caps of this section are not reachable together).
pub(crate) fn reach_caps(
    order: usize,
    section: Section,
    top: f64,
    targets: &[f64],
    holds: &mut [f64],
) -> Result<f64, MintimeError> {
    let (mut peak, mut duration) = (top, 0.0);
    for (level, (&target, hold)) in targets.iter().zip(holds.iter_mut()).enumerate() {
        let raw = target / peak - duration;
        *hold = if raw < 0.0 && raw >= -NEGATIVE_SEGMENT_TOLERANCE * (target / peak) {
            0.0
        } else {
            raw
        };
        if *hold < 0.0 {
            let layer = order - level - 1;
            return Err(MintimeError::Infeasible {
                segment: segment_name(order, section, level),
                value: *hold,
                reason: format!(
                    "layer {layer} would pass its cap {target} before layer {} is done rising: \
                     the caps of the {} section are not reachable together",
                    layer + 1,
                    if section == Section::SpeedUp {
                        "speed-up"
                    } else {
                        "braking"
                    }
                ),
            });
        }
        duration = 2.0 * duration + *hold;
        peak = target;
    }
    Ok(duration)
}

/// Eq. 21: the cruise at `velocity` that makes the distance, after sections
/// of durations `speed_up` and `braking` (each covers `v D / 2`).
///
/// # Errors
/// [`MintimeError::Infeasible`] naming the cruise segment when the two
/// sections alone already cover more than `distance`.
pub(crate) fn cruise(
    order: usize,
    distance: f64,
    velocity: f64,
    speed_up: f64,
    braking: f64,
) -> Result<f64, MintimeError> {
    let covered = velocity * (speed_up + braking) / 2.0;
    let cruise = (distance - covered) / velocity;
    if cruise < 0.0 {
        return Err(MintimeError::Infeasible {
            segment: segment_name(order, Section::Cruise, 0),
            value: cruise,
            reason: format!(
                "speeding up to {velocity} m/s and braking from it already covers {covered:.6} m > {distance}"
            ),
        });
    }
    Ok(cruise)
}

/// The shortest section of `caps.len() + 1` levels whose last level
/// reaches `target`, given the top magnitude and the caps of the lower levels
/// (innermost first). Writes the holds and returns the section's duration.
///
/// Raising the peak of the level below shortens the section, so it is
/// raised until its cap binds or the hold `h_j` reaches 0: one monotone
/// solve of `P D*(P) = target` per level, nested (closed form
/// `P = sqrt(top * target)` when the level below is the first).
pub(crate) fn shortest_section(top: f64, caps: &[f64], target: f64, holds: &mut [f64]) -> f64 {
    let Some((&cap, inner)) = caps.split_last() else {
        holds[0] = target / top;
        return holds[0];
    };
    let depth = caps.len() + 1;
    let mut scratch = [0.0; MAX_ORDER];
    let duration_at = |p: f64, scratch: &mut [f64]| shortest_section(top, inner, p, scratch);
    let capped = cap * duration_at(cap, &mut scratch[..depth - 1]) <= target;
    let peak = if capped {
        cap
    } else if inner.is_empty() {
        (top * target).sqrt().min(cap)
    } else {
        solve_increasing(
            |p| p * duration_at(p, &mut scratch[..depth - 1]) - target,
            0.0,
            cap,
        )
    };
    let inner_duration = shortest_section(top, inner, peak, &mut holds[..depth - 1]);
    // Below its cap, the peak was chosen to make this level's hold zero.
    let hold = if capped {
        (target / peak - inner_duration).max(0.0)
    } else {
        0.0
    };
    holds[depth - 1] = hold;
    2.0 * inner_duration + hold
}

/// The root of an increasing `f` on `[lo, hi]` with `f(lo) <= 0 <= f(hi)`
/// (an end itself when `f` is already zero or of the wrong sign there),
/// refined to the last representable bracket by
/// [`waiter_scurve::bracketed_root`].
pub(crate) fn solve_increasing(mut f: impl FnMut(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let (flo, fhi) = (f(lo), f(hi));
    if flo >= 0.0 {
        return lo;
    }
    if fhi <= 0.0 {
        return hi;
    }
    bracketed_root(f, lo, hi, flo, fhi)
}

/// The peaks of layers `2..n-1` of a section from its holds, layer 2
/// first, and the velocity its last level reaches.
pub(crate) fn section_peaks(top: f64, holds: &[f64]) -> (Vec<f64>, f64) {
    let mut by_level = [0.0; MAX_ORDER];
    section_recursion(top, holds, |level, peak| by_level[level] = peak);
    // level j peaks layer n - 1 - j: the last level is the velocity
    match holds.len().checked_sub(1) {
        Some(last) => (
            by_level[..last].iter().rev().copied().collect(),
            by_level[last],
        ),
        None => (Vec::new(), top),
    }
}

/// The peaks a profile with top magnitude `top` and free durations `free`
/// reaches: the same recursion for every planner.
pub(crate) fn reached(top: f64, free: &FreeDurations) -> Reached {
    let (speed_up, velocity) = section_peaks(top, &free.speed_up);
    let (braking, _) = section_peaks(top, &free.braking);
    Reached {
        velocity,
        speed_up,
        braking,
    }
}
