//! Known answers and properties of `waiter-scurve` profiles.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use waiter_scurve::{
    constraint_quantities, segment_count, FreeDurations, SCurve, Section, Variable, MAX_ORDER,
};

/// Tolerance of the exact-arithmetic identities (relative to the scale of
/// the compared quantity).
const EXACT: f64 = 1e-12;

fn config(seed: u64, cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

/// The closed-form durations of a symmetric 3rd-order profile that reaches
/// its acceleration and velocity caps (Table IV).
fn table_iv_free(j: f64, a: f64, v: f64, s: f64) -> FreeDurations {
    let t01 = a / j;
    let t12 = v / a - t01;
    let t34 = (s - v * (2.0 * t01 + t12)) / v;
    FreeDurations {
        speed_up: vec![t01, t12],
        cruise: t34,
        braking: vec![t01, t12],
    }
}

#[test]
fn paper_table_iv_row_a_0_4() {
    let free = table_iv_free(9.0, 0.4, 0.3, 0.4);
    // The printed durations, to their 3 decimals.
    for (got, printed) in [free.speed_up[0], free.speed_up[1], free.cruise]
        .iter()
        .zip([0.044, 0.706, 0.539])
    {
        assert!((got - printed).abs() <= 5e-4, "{got} vs printed {printed}");
    }
    let p = SCurve::from_free_durations(3, 9.0, &free).unwrap();
    assert_eq!(p.durations().len(), 7);
    assert_eq!(format!("{:.5}", p.duration()), "2.12778");
    let end = p.final_state();
    assert!((end.position() - 0.4).abs() <= EXACT);
    assert!(end.velocity().abs() <= EXACT);
    assert!(end.acceleration().abs() <= EXACT);
    assert!((p.peak(1, Section::SpeedUp).unwrap() - 0.3).abs() <= EXACT);
    assert!((p.peak(2, Section::SpeedUp).unwrap() - 0.4).abs() <= EXACT);
    assert!((p.peak(2, Section::Braking).unwrap() - 0.4).abs() <= EXACT);
    assert_eq!(p.peak(3, Section::Cruise).unwrap(), 0.0);
}

#[test]
fn every_table_iv_total_is_reproduced() {
    let rows = [
        (0.3, 2.36667),
        (0.35, 2.22937),
        (0.4, 2.12778),
        (0.42, 2.09429),
        (0.44, 2.06404),
        (0.46, 2.03662),
        (0.48, 2.01167),
        (0.5, 1.98889),
        (0.51, 1.97824),
        (0.52, 1.96803),
    ];
    for (a, total) in rows {
        let p = SCurve::from_free_durations(3, 9.0, &table_iv_free(9.0, a, 0.3, 0.4)).unwrap();
        assert!(
            (p.duration() - total).abs() <= 5e-6,
            "A = {a}: {} vs {total}",
            p.duration()
        );
    }
}

#[test]
fn order_one_and_two_closed_forms() {
    let p = SCurve::from_durations(1, 0.5, &[2.0]).unwrap();
    assert_eq!(p.final_state().position(), 1.0);
    // trapezoidal velocity: A = 2, ramps of 0.5 s, hold 1 s: v = 1, s = 1.5
    let p = SCurve::from_durations(2, 2.0, &[0.5, 1.0, 0.5]).unwrap();
    let end = p.final_state();
    assert!((end.position() - 1.5).abs() <= EXACT && end.velocity().abs() <= EXACT);
    assert_eq!(p.state_at(1.0).velocity(), 1.0);
}

/// Five-point Gauss-Legendre nodes and weights on [-1, 1]: exact for
/// polynomials of degree <= 9, so exact for the velocity of any order <= 7
/// profile on each segment. Independent of the crate's own integration.
const GAUSS: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

fn quadrature_of_velocity(p: &SCurve) -> f64 {
    let knots = p.knots();
    let velocity = p.layer(1).unwrap();
    knots
        .windows(2)
        .map(|w| {
            let (mid, half) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
            GAUSS
                .iter()
                .map(|(x, wt)| wt * half * velocity.eval(mid + half * x))
                .sum::<f64>()
        })
        .sum()
}

fn free_strategy(lo: f64) -> impl Strategy<Value = (usize, f64, FreeDurations)> {
    (1..=MAX_ORDER).prop_flat_map(move |order| {
        let holds = proptest::collection::vec(lo..1.0, order - 1);
        (Just(order), 0.1f64..50.0, holds.clone(), lo..1.0, holds).prop_map(
            |(order, top, speed_up, cruise, braking)| {
                (
                    order,
                    top,
                    FreeDurations {
                        speed_up,
                        cruise,
                        braking,
                    },
                )
            },
        )
    })
}

/// The largest magnitude a layer reaches, for relative tolerances.
fn scale(p: &SCurve, layer: usize) -> f64 {
    let (min, max) = p.layer(layer).unwrap().extrema(0.0, p.duration()).unwrap();
    min.value.abs().max(max.value.abs()).max(f64::MIN_POSITIVE)
}

/// The size of the terms that are summed to get layer `layer`: the layer's
/// own magnitude plus every higher layer's magnitude times `T^i / i!`. Values
/// that cancel to zero (a section ending at rest) carry rounding error
/// relative to this, not relative to the (zero) result.
fn rounding_scale(p: &SCurve, layer: usize) -> f64 {
    let t = p.duration();
    let mut factor = 1.0;
    let mut total = 0.0;
    for (i, j) in (layer..=p.order()).enumerate() {
        if i > 0 {
            factor *= t / i as f64;
        }
        total += scale(p, j) * factor;
    }
    total
}

proptest! {
    #![proptest_config(config(0x5eed_0002, 256))]

    #[test]
    fn mirrored_sections_end_intermediate_layers_at_zero((order, top, free) in free_strategy(0.0)) {
        let p = SCurve::from_free_durations(order, top, &free).unwrap();
        prop_assert_eq!(p.durations().len(), segment_count(order));
        let knots = p.knots();
        let ends = [Section::SpeedUp.segments(order).end, segment_count(order)];
        for layer in 2..order {
            let tol = EXACT * rounding_scale(&p, layer);
            for &end in &ends {
                let value = p.layer(layer).unwrap().eval(knots[end]);
                prop_assert!(value.abs() <= tol, "layer {} at knot {}: {}", layer, end, value);
            }
        }
    }

    #[test]
    fn every_layer_below_the_top_is_continuous((order, top, free) in free_strategy(0.0)) {
        let p = SCurve::from_free_durations(order, top, &free).unwrap();
        for layer in 0..order {
            let l = p.layer(layer).unwrap();
            let tol = EXACT * scale(&p, layer);
            for k in 1..l.segment_count() {
                let left = l.end_value(k - 1);
                let right = l.pieces()[k].eval(0.0);
                prop_assert!((left - right).abs() <= tol, "layer {} knot {}", layer, k);
            }
        }
    }

    #[test]
    fn position_equals_quadrature_of_velocity(
        order in 1..=MAX_ORDER,
        top in 0.1f64..50.0,
        raw in proptest::collection::vec(0.0f64..1.0, segment_count(MAX_ORDER)),
    ) {
        let p = SCurve::from_durations(order, top, &raw[..segment_count(order)]).unwrap();
        let exact = p.final_state().position();
        let quad = quadrature_of_velocity(&p);
        let tol = EXACT * (scale(&p, 0) + scale(&p, 1) * p.duration());
        prop_assert!((exact - quad).abs() <= tol, "{} vs {}", exact, quad);
    }

    #[test]
    fn gradients_agree_with_central_differences((order, top, free) in free_strategy(0.05)) {
        let q = constraint_quantities(order, top, &free).unwrap();
        let values = |top: f64, f: &FreeDurations| -> Vec<f64> {
            let q = constraint_quantities(order, top, f).unwrap();
            q.final_values.iter()
                .chain(q.speed_up_peaks.iter().skip(2))
                .chain(q.braking_peaks.iter().skip(2))
                .chain(std::iter::once(&q.duration))
                .map(|s| s.value)
                .collect()
        };
        let analytic: Vec<_> = q.final_values.iter()
            .chain(q.speed_up_peaks.iter().skip(2))
            .chain(q.braking_peaks.iter().skip(2))
            .chain(std::iter::once(&q.duration))
            .collect();
        // The magnitude each quantity is computed from, for the rounding
        // part of the central-difference error.
        let p = SCurve::from_free_durations(order, top, &free).unwrap();
        let magnitudes: Vec<f64> = (0..order)
            .chain(2..order)
            .chain(2..order)
            .map(|layer| rounding_scale(&p, layer))
            .chain(std::iter::once(p.duration()))
            .collect();
        let mut variables: Vec<Variable> = (0..order - 1).map(Variable::SpeedUp).collect();
        variables.push(Variable::Cruise);
        variables.extend((0..order - 1).map(Variable::Braking));
        variables.push(Variable::Top);
        for v in variables {
            let (mut plus, mut minus) = (free.clone(), free.clone());
            let (mut top_plus, mut top_minus) = (top, top);
            let h = 1e-6 * match v {
                Variable::Top => top,
                _ => 1.0,
            };
            match v {
                Variable::SpeedUp(s) => { plus.speed_up[s] += h; minus.speed_up[s] -= h; }
                Variable::Braking(s) => { plus.braking[s] += h; minus.braking[s] -= h; }
                Variable::Cruise => { plus.cruise += h; minus.cruise -= h; }
                Variable::Top => { top_plus += h; top_minus -= h; }
            }
            let (fp, fm) = (values(top_plus, &plus), values(top_minus, &minus));
            for (i, s) in analytic.iter().enumerate() {
                let numeric = (fp[i] - fm[i]) / (2.0 * h);
                let d = s.partial(v, order);
                // truncation O(h^2) relative, rounding ~ eps * magnitude / h
                let unit = h / 1e-6;
                let tol = 1e-6 * d.abs() + 1e-8 * magnitudes[i] / unit;
                prop_assert!((numeric - d).abs() <= tol,
                    "quantity {} wrt {:?}: analytic {} numeric {}", i, v, d, numeric);
            }
        }
    }
}

#[test]
fn sampled_states_match_direct_queries_at_1khz() {
    let p = SCurve::from_free_durations(3, 9.0, &table_iv_free(9.0, 0.4, 0.3, 0.4)).unwrap();
    let mut buf = vec![waiter_scurve::State::default(); p.sample_count(1000.0).unwrap()];
    let n = p.sample_into(1000.0, &mut buf).unwrap();
    // 2.12778 s: k = 0..=2127 below the end, plus the end itself.
    assert_eq!(n, 2129);
    for (k, s) in buf[..n - 1].iter().enumerate() {
        assert_eq!(s.time, k as f64 / 1000.0);
        assert_eq!(s.values(), p.state_at(s.time).values());
    }
    assert!(buf[n - 1].velocity().abs() <= EXACT);
}
