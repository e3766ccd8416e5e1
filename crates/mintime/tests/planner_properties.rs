//! Property tests (fixed seeds) for all three planners: caps respected,
//! rest-to-rest, final position S, every layer below the top continuous;
//! and for n >= 4, optimize (total duration) agrees with minimum_time.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use waiter_mintime::{
    divide_and_concur, minimum_time, optimize, MintimeError, Objective, OptimizeSettings, Request,
    Solution,
};
use waiter_scurve::Section;

fn runner(seed: u8, cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]),
    )
}

fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

fn jerk_limited() -> impl Strategy<Value = Request> {
    (
        log_uniform(1e-3, 10.0),
        log_uniform(0.05, 5.0),
        log_uniform(0.1, 20.0),
        log_uniform(0.01, 100.0),
        log_uniform(1.0, 1e3),
    )
        .prop_map(|(s, v, a1, ratio, j)| {
            Request::jerk_limited(s, v, a1, (a1 / ratio.sqrt()).max(0.05), j)
        })
}

/// Checks every property of a planned profile against its request: ends at
/// rest and at `S` to `tolerance` (relative to each layer's cap and to `S`),
/// caps respected, every layer below the top continuous at every knot.
fn check_within(
    request: &Request,
    solution: &Solution,
    tolerance: f64,
) -> Result<(), TestCaseError> {
    let p = &solution.profile;
    let n = request.order;
    let end = p.final_state();
    // Rest to rest: every layer 1..n-1 is 0 at both ends, position 0 -> S.
    let start = p.state_at(0.0);
    for k in 1..n {
        let scale = cap_of(request, k);
        prop_assert!(start.layer(k) == 0.0, "layer {k} start");
        prop_assert!(
            end.layer(k).abs() <= tolerance * scale,
            "layer {k} end {}",
            end.layer(k)
        );
    }
    prop_assert!(start.position() == 0.0);
    prop_assert!((end.position() - request.distance).abs() <= tolerance * request.distance);
    // Caps respected, section by section.
    let v_peak = p.peak(1, Section::SpeedUp).unwrap();
    prop_assert!(v_peak <= request.velocity * (1.0 + 1e-12));
    for k in 2..n {
        let caps = request.layers[k - 2];
        prop_assert!(p.peak(k, Section::SpeedUp).unwrap() <= caps.speed_up * (1.0 + 1e-12));
        prop_assert!(p.peak(k, Section::Braking).unwrap() <= caps.braking * (1.0 + 1e-12));
    }
    // Continuity of every layer below the top at every knot.
    for k in 0..n {
        let layer = p.layer(k).unwrap();
        let scale = cap_of(request, k).max(request.distance);
        for seg in 0..layer.segment_count() - 1 {
            let left = layer.end_value(seg);
            let right = layer.pieces()[seg + 1].eval(0.0);
            prop_assert!(
                (left - right).abs() <= 1e-12 * scale,
                "layer {k} knot {seg}: {left} vs {right}"
            );
        }
    }
    Ok(())
}

/// Rest-to-rest and final position hold to this fraction of the caps and `S`.
const REST_TOLERANCE: f64 = 1e-12;

fn check(request: &Request, solution: &Solution) -> Result<(), TestCaseError> {
    check_within(request, solution, REST_TOLERANCE)
}

/// `optimize`'s results: polished onto the constraints, they meet the same
/// tolerance as the exact planners (its own acceptance threshold is
/// `CONSTRAINT_TOLERANCE`, 1e-10, but no result of these seeds needs it).
fn check_optimized(request: &Request, solution: &Solution) -> Result<(), TestCaseError> {
    check_within(request, solution, REST_TOLERANCE)
}

fn cap_of(request: &Request, layer: usize) -> f64 {
    match layer {
        0 => request.distance,
        1 => request.velocity,
        k if k < request.order => request.layers[k - 2]
            .speed_up
            .max(request.layers[k - 2].braking),
        _ => request.top,
    }
}

#[test]
fn minimum_time_properties() {
    runner(31, 512)
        .run(&jerk_limited(), |request| {
            let s = minimum_time(&request).unwrap();
            check(&request, &s)
        })
        .unwrap();
}

#[test]
fn divide_and_concur_properties_or_a_typed_infeasibility() {
    runner(32, 512)
        .run(&jerk_limited(), |request| {
            match divide_and_concur(&request) {
                Ok(s) => {
                    check(&request, &s)?;
                    // Every cap reached exactly, and it is the optimum then.
                    prop_assert!(
                        (s.reached.speed_up[0] - request.layers[0].speed_up).abs()
                            <= 1e-12 * request.layers[0].speed_up
                    );
                    let exact = minimum_time(&request).unwrap();
                    prop_assert!(
                        (s.duration() - exact.duration()).abs() <= 1e-9 * exact.duration()
                    );
                }
                Err(MintimeError::Infeasible { value, .. }) => prop_assert!(value < 0.0),
                Err(other) => return Err(TestCaseError::fail(format!("{other}"))),
            }
            Ok(())
        })
        .unwrap();
}

/// `optimize` is a local method: on these random problems it converges
/// (from the paper's start or a restart) on at least this fraction, and every
/// profile it returns has all the properties and the minimum duration. (A
/// sweep of 4,000 such problems with four seeds left 3 unconverged.)
const OPTIMIZE_CONVERGENCE: f64 = 0.99;

/// Runs `optimize` with `settings` on `cases` problems of `strategy` (fixed
/// `seed`): `before` checks every problem, `after` every profile `optimize`
/// returns; `NotConverged` and Clarabel statuses count against the
/// convergence rate, which must be at least `threshold`; any other error
/// fails.
fn optimize_cases(
    label: &str,
    (seed, cases): (u8, u32),
    strategy: impl Strategy<Value = Request>,
    settings: &OptimizeSettings,
    threshold: f64,
    before: impl Fn(&Request) -> Result<(), TestCaseError>,
    after: impl Fn(&Request, &Solution) -> Result<(), TestCaseError>,
) {
    let failures = std::cell::Cell::new(0u32);
    runner(seed, cases)
        .run(&strategy, |request| {
            before(&request)?;
            match optimize(&request, settings) {
                Ok(s) => {
                    check_optimized(&request, &s)?;
                    after(&request, &s)?;
                }
                Err(MintimeError::NotConverged { .. } | MintimeError::Solver { .. }) => {
                    failures.set(failures.get() + 1)
                }
                Err(other) => return Err(TestCaseError::fail(format!("{other}"))),
            }
            Ok(())
        })
        .unwrap();
    let rate = 1.0 - f64::from(failures.get()) / f64::from(cases);
    println!(
        "optimize ({label}) converged on {:.1}% of {cases} problems",
        100.0 * rate
    );
    assert!(rate >= threshold, "{label}: converged on {rate}");
}

#[test]
fn optimize_properties_and_agreement_with_minimum_time() {
    optimize_cases(
        "order 3",
        (33, 200),
        jerk_limited(),
        &OptimizeSettings::default(),
        OPTIMIZE_CONVERGENCE,
        |_| Ok(()),
        |request, s| {
            let exact = minimum_time(request).unwrap();
            prop_assert!((s.duration() - exact.duration()).abs() <= 1e-6 * exact.duration());
            prop_assert!(s.constraint_violation.unwrap() <= 1e-10);
            Ok(())
        },
    );
}

/// Orders 4 to 7: caps of each layer drawn around a consistent scale.
fn higher_order() -> impl Strategy<Value = Request> {
    (
        4usize..=7,
        log_uniform(0.05, 5.0),
        log_uniform(0.1, 2.0),
        log_uniform(0.5, 5.0),
        log_uniform(0.3, 3.0),
    )
        .prop_map(|(order, s, v, a, r)| Request::with_growing_caps(order, s, v, a, a / r, 10.0))
}

#[test]
fn higher_orders_minimum_time_and_optimize_agree() {
    optimize_cases(
        "orders 4-7",
        (34, 48),
        higher_order(),
        &OptimizeSettings::default(),
        HIGHER_ORDER_CONVERGENCE,
        |request| check(request, &minimum_time(request).unwrap()),
        |request, s| {
            let exact = minimum_time(request).unwrap();
            prop_assert!(
                (s.duration() - exact.duration()).abs() <= 1e-6 * exact.duration(),
                "order {}: optimize {} vs minimum_time {}",
                request.order,
                s.duration(),
                exact.duration()
            );
            Ok(())
        },
    );
}

/// The same for orders 4 to 7 (a sweep of 4,800 such problems with four
/// seeds left 3 unconverged, at orders 6 and 7).
const HIGHER_ORDER_CONVERGENCE: f64 = 0.97;

/// The sum eq. 23 minimises: every distinct free interval once.
fn distinct_intervals(s: &Solution) -> f64 {
    s.free.speed_up.iter().sum::<f64>() + s.free.cruise + s.free.braking.iter().sum::<f64>()
}

/// Eq. 23 as printed (the distinct intervals): optimize's profile has all the
/// properties, a distinct-interval sum no larger than the minimum-time
/// profile's, and a total duration no shorter (both optima over the same
/// feasible set). For n = 3 the two optima coincide on every case here: a
/// section's distinct sum `v / (J T01)` and duration `T01 + v / (J T01)`
/// both want the longest rise the cap and `T12 >= 0` allow.
#[test]
fn optimize_distinct_intervals_objective() {
    let settings = OptimizeSettings {
        objective: Objective::DistinctIntervals,
        ..OptimizeSettings::default()
    };
    optimize_cases(
        "eq. 23",
        (35, 64),
        jerk_limited(),
        &settings,
        OPTIMIZE_CONVERGENCE,
        |_| Ok(()),
        |request, s| {
            let exact = minimum_time(request).unwrap();
            let tolerance = 1e-9 * exact.duration();
            prop_assert!(
                distinct_intervals(s) <= distinct_intervals(&exact) + tolerance,
                "eq. 23 sum {} vs minimum time's {}",
                distinct_intervals(s),
                distinct_intervals(&exact)
            );
            prop_assert!(s.duration() >= exact.duration() - tolerance);
            Ok(())
        },
    );
}

/// `stop` and `to_rest` from random moving states: the limits respected at
/// every sample, velocity and acceleration continuous (steps within what
/// the jerk and the acceleration allow over a sample), at rest at the end,
/// `to_rest` on its target.
#[test]
fn moving_state_solvers_respect_limits_end_at_rest_and_stay_continuous() {
    use waiter_mintime::{stop, to_rest, LineState, StateLimits};
    let strategy = (
        log_uniform(0.05, 5.0),
        log_uniform(0.05, 5.0),
        log_uniform(0.05, 20.0),
        log_uniform(0.05, 20.0),
        log_uniform(0.5, 500.0),
        (0.0..1.0f64, 0.0..1.0f64, -5.0..5.0f64),
    );
    let checked = std::cell::Cell::new(0usize);
    runner(7, 400)
        .run(&strategy, |(vmax, vmin, amax, amin, j, (fv, fa, d))| {
            let l = StateLimits {
                max_velocity: vmax,
                min_velocity: -vmin,
                max_acceleration: amax,
                min_acceleration: -amin,
                jerk: j,
            };
            let start = LineState {
                position: 0.0,
                velocity: -vmin + fv * (vmax + vmin),
                acceleration: -amin + fa * (amax + amin),
            };
            if start.validate(&l).is_err() {
                return Ok(());
            }
            checked.set(checked.get() + 1);
            for (profile, target) in [
                (stop(start, &l).unwrap(), None),
                (to_rest(start, d, &l).unwrap(), Some(d)),
            ] {
                let end = profile.end();
                prop_assert!(end.velocity.abs() <= 1e-9 * vmax.max(vmin));
                prop_assert!(end.acceleration.abs() <= 1e-9 * j);
                if let Some(d) = target {
                    prop_assert!(
                        (end.position - d).abs() <= 1e-9 * (1.0 + d.abs() + 100.0 * vmax.max(vmin))
                    );
                }
                let n = 2_000;
                let dt = profile.duration() / n as f64;
                let mut previous = profile.state_at(0.0);
                for k in 1..=n {
                    let s = profile.state_at(k as f64 * dt);
                    prop_assert!(s[1] <= vmax * (1.0 + 1e-9) && s[1] >= -vmin * (1.0 + 1e-9));
                    prop_assert!(
                        s[2] <= amax * (1.0 + 1e-9) + 1e-12 && s[2] >= -amin * (1.0 + 1e-9) - 1e-12
                    );
                    prop_assert!((s[2] - previous[2]).abs() <= j * dt * (1.0 + 1e-9) + 1e-12);
                    prop_assert!(
                        (s[1] - previous[1]).abs() <= amax.max(amin) * dt * (1.0 + 1e-9) + 1e-12
                    );
                    previous = s;
                }
            }
            Ok(())
        })
        .unwrap();
    assert!(checked.get() >= 100, "{} states checked", checked.get());
    assert!(checked.get() >= 100, "{} states checked", checked.get());
}
