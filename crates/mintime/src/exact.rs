//! The exact minimum-time profile of the family, for any valid request.

use waiter_scurve::{FreeDurations, Section, MAX_ORDER};

use crate::error::MintimeError;
use crate::jerk::{JerkLimited, JerkLimits};
use crate::request::{levels, Method, Request, Solution};
use crate::section::{reached, shortest_section, solve_increasing};

/// Plans the minimum-duration rest-to-rest profile of the family for any
/// valid request: peaks that cannot be reached are not, and a move too short
/// to reach `V` cruises at the highest velocity it can reach.
///
/// Section by section and layer by layer it decides which peaks are reached
/// (nested monotone one-dimensional solves, closed form where it exists),
/// then picks the cruise velocity `v_c <= V`: a mirrored section that speeds
/// up to `v_c` in time `D` covers `v_c D / 2`, so the move covers
/// `v_c (D_up + D_down) / 2` plus the cruise. For `n = 3` this is the true
/// time optimum (Ruckig's duration with `max_acceleration = A1`,
/// `min_acceleration = -A2`).
///
/// ```
/// use waiter_mintime::{minimum_time, Request};
/// // The paper's headline asymmetric profile: A1 = 0.7, A2 = 0.4 (Table V)
/// let s = minimum_time(&Request::jerk_limited(0.4, 0.3, 0.7, 0.4, 9.0))?;
/// assert_eq!(format!("{:.5}", s.duration()), "1.98373");
/// // Where divide-and-concur fails (Fig. 7), the peaks are not reached:
/// let s = minimum_time(&Request::jerk_limited(0.2, 0.8, 10.0, 15.0, 100.0))?;
/// assert!(s.reached.speed_up[0] < 10.0 && s.reached.braking[0] < 15.0);
/// # Ok::<(), waiter_mintime::MintimeError>(())
/// ```
pub fn minimum_time(request: &Request) -> Result<Solution, MintimeError> {
    request.validate()?;
    if request.order == 3 {
        // The jerk-limited case in closed form (the nested solves below give
        // the same profile: see this module's tests).
        let caps = request.layers[0];
        let limits = JerkLimits::new(
            request.distance,
            request.velocity,
            caps.speed_up,
            caps.braking,
            request.top,
        );
        let free = JerkLimited::minimum_time(&limits)?.free_durations();
        let reached = reached(request.top, &free);
        return Solution::build(Method::MinimumTime, request, free, reached);
    }
    nested_minimum_time(request)
}

/// [`minimum_time`] by the nested monotone solves, for any order.
fn nested_minimum_time(request: &Request) -> Result<Solution, MintimeError> {
    let order = request.order;
    let top = request.top_magnitude();
    let free_levels = levels(order);
    let (v_max, distance) = (request.velocity, request.distance);
    let caps_up = request.level_caps(Section::SpeedUp);
    let caps_down = request.level_caps(Section::Braking);
    let mut up = [0.0; MAX_ORDER];
    let mut down = [0.0; MAX_ORDER];

    // the holds written last are the profile's; its velocity follows from them
    let cruise = if free_levels == 0 {
        distance / v_max
    } else {
        let covered = |v: f64, up: &mut [f64], down: &mut [f64]| {
            let d_up = shortest_section(top, &caps_up, v, up);
            let d_down = shortest_section(top, &caps_down, v, down);
            v * (d_up + d_down) / 2.0
        };
        let at_cap = covered(v_max, &mut up[..free_levels], &mut down[..free_levels]);
        if at_cap <= distance {
            (distance - at_cap) / v_max
        } else {
            let (mut su, mut sd) = ([0.0; MAX_ORDER], [0.0; MAX_ORDER]);
            let v = solve_increasing(
                |v| covered(v, &mut su[..free_levels], &mut sd[..free_levels]) - distance,
                0.0,
                v_max,
            );
            covered(v, &mut up[..free_levels], &mut down[..free_levels]);
            0.0
        }
    };

    let free = FreeDurations {
        speed_up: up[..free_levels].to_vec(),
        cruise,
        braking: down[..free_levels].to_vec(),
    };
    let reached = reached(top, &free);
    Solution::build(Method::MinimumTime, request, free, reached)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::section::section_peaks;

    #[test]
    fn solve_increasing_finds_roots_to_the_last_bit() {
        let r = solve_increasing(|x| x * x * x - 2.0, 0.0, 2.0);
        assert!((r - 2f64.cbrt()).abs() <= 4.0 * f64::EPSILON);
        let r = solve_increasing(|x| (x - 1e-9).max(-1.0), 0.0, 1.0);
        assert!((r - 1e-9).abs() <= 1e-24);
    }

    /// For n = 3 `minimum_time` takes the closed form of `JerkLimited`; the
    /// nested solves every other order uses give the same profile.
    #[test]
    fn nested_solves_equal_the_closed_form_at_order_3() {
        let mut rng = waiter_testkit::Rng::new(waiter_testkit::DEFAULT_SEED);
        let mut log_uniform = move |lo: f64, hi: f64| rng.log_uniform(lo, hi);
        for case in 0..2000 {
            let a1 = log_uniform(0.1, 20.0);
            let request = Request::jerk_limited(
                log_uniform(1e-4, 10.0),
                log_uniform(0.05, 5.0),
                a1,
                a1 / log_uniform(0.01, 100.0),
                log_uniform(1.0, 1e5),
            );
            let closed = minimum_time(&request).unwrap();
            let nested = nested_minimum_time(&request).unwrap();
            let scale = closed.duration();
            assert!(
                (closed.duration() - nested.duration()).abs() <= 1e-12 * scale,
                "case {case}: {} vs {}",
                closed.duration(),
                nested.duration()
            );
            for (a, b) in closed
                .profile
                .durations()
                .iter()
                .zip(nested.profile.durations())
            {
                assert!((a - b).abs() <= 1e-9 * scale, "case {case}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn unsaturated_section_is_the_closed_form() {
        // n = 3, huge acceleration cap: T01 = sqrt(v / J), T12 = 0
        let mut holds = [0.0; 2];
        let d = shortest_section(9.0, &[100.0], 0.3, &mut holds);
        assert!((holds[0] - (0.3f64 / 9.0).sqrt()).abs() < 1e-15);
        assert_eq!(holds[1], 0.0);
        assert!((d - 2.0 * holds[0]).abs() < 1e-15);
        assert_eq!(section_peaks(9.0, &holds).0.len(), 1);
    }
}
