//! Algorithm 1, "divide and concur" (paper section III-B, eqs. 11-13, 19-21).

use waiter_scurve::{FreeDurations, Section};

use crate::error::MintimeError;
use crate::request::{levels, segment_name, Method, Reached, Request, Solution};

/// A computed hold counts as zero, not negative, down to this fraction of
/// the section's time scale: rounding in `cap / peak - duration` when a cap
/// is reached exactly at the end of the previous level.
pub const NEGATIVE_SEGMENT_TOLERANCE: f64 = 1e-12;

/// Plans the profile that reaches every cap exactly (Algorithm 1).
///
/// Level by level, the hold `T_{2^s - 1, 2^s}` of each section is the one
/// that makes layer `n - s - 1` reach its cap (eqs. 19-20; for `n = 3`:
/// `T01 = A1 / J`, `T12 = V / A1 - T01`), then the cruise `T_{mid-1,mid}`
/// makes the final position `S` (eq. 21). When a segment comes out negative
/// the caps cannot all be reached and the error names it.
///
/// ```
/// use waiter_mintime::{divide_and_concur, MintimeError, Request};
/// // Fig. 5: total 0.46 s
/// let s = divide_and_concur(&Request::jerk_limited(0.2, 0.8, 8.0, 4.0, 100.0))?;
/// assert!((s.duration() - 0.46).abs() < 1e-12);
/// // Section III-B's failing example: T12 = 0.8 / 10 - 10 / 100 = -0.02 s
/// match divide_and_concur(&Request::jerk_limited(0.2, 0.8, 10.0, 15.0, 100.0)) {
///     Err(MintimeError::Infeasible { segment, value, .. }) => {
///         assert_eq!(segment, "T12");
///         assert!((value + 0.02).abs() < 1e-12);
///     }
///     other => panic!("{other:?}"),
/// }
/// # Ok::<(), MintimeError>(())
/// ```
pub fn divide_and_concur(request: &Request) -> Result<Solution, MintimeError> {
    request.validate()?;
    let order = request.order;
    let top = request.top_magnitude();
    let mut sections = [(Vec::new(), 0.0), (Vec::new(), 0.0)];
    for (slot, section) in sections
        .iter_mut()
        .zip([Section::SpeedUp, Section::Braking])
    {
        let mut targets = request.level_caps(section);
        targets.push(request.velocity);
        targets.truncate(levels(order));
        let (mut peak, mut duration) = (top, 0.0);
        for (level, &target) in targets.iter().enumerate() {
            let raw = target / peak - duration;
            let hold = if raw < 0.0 && raw >= -NEGATIVE_SEGMENT_TOLERANCE * (target / peak) {
                0.0
            } else {
                raw
            };
            if hold < 0.0 {
                let layer = order - level - 1;
                return Err(MintimeError::Infeasible {
                    segment: segment_name(order, section, level),
                    value: hold,
                    reason: format!(
                        "layer {layer} would pass its cap {target} before layer {} is done rising: \
                         the caps of the {} section are not reachable together",
                        layer + 1,
                        if section == Section::SpeedUp { "speed-up" } else { "braking" }
                    ),
                });
            }
            slot.0.push(hold);
            duration = 2.0 * duration + hold;
            peak = target;
        }
        slot.1 = duration;
    }
    let [(speed_up, d_up), (braking, d_down)] = sections;
    let v = request.velocity;
    let cruise = (request.distance - v * (d_up + d_down) / 2.0) / v;
    if cruise < 0.0 {
        return Err(MintimeError::Infeasible {
            segment: segment_name(order, Section::Cruise, 0),
            value: cruise,
            reason: format!(
                "speeding up to {v} m/s and braking from it already covers {:.6} m > {}",
                v * (d_up + d_down) / 2.0,
                request.distance
            ),
        });
    }
    let reached = Reached {
        velocity: v,
        speed_up: request.layers.iter().map(|c| c.speed_up).collect(),
        braking: request.layers.iter().map(|c| c.braking).collect(),
    };
    let free = FreeDurations {
        speed_up,
        cruise,
        braking,
    };
    Solution::build(Method::DivideAndConcur, request, free, reached)
}
