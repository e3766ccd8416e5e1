//! Algorithm 1, "divide and concur" (paper section III-B, eqs. 11-13, 19-21).

use waiter_scurve::{FreeDurations, Section};

use crate::error::MintimeError;
use crate::request::{levels, Method, Request, Solution};
use crate::section::{cruise, reach_caps, reached};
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
    let section = |section: Section| -> Result<(Vec<f64>, f64), MintimeError> {
        let mut targets = request.level_caps(section);
        targets.push(request.velocity);
        targets.truncate(levels(order));
        let mut holds = vec![0.0; targets.len()];
        let duration = reach_caps(order, section, top, &targets, &mut holds)?;
        Ok((holds, duration))
    };
    let (speed_up, d_up) = section(Section::SpeedUp)?;
    let (braking, d_down) = section(Section::Braking)?;
    let cruise = cruise(order, request.distance, request.velocity, d_up, d_down)?;
    let free = FreeDurations {
        speed_up,
        cruise,
        braking,
    };
    let reached = reached(top, &free);
    Solution::build(Method::DivideAndConcur, request, free, reached)
}
