//! The paper's Tables I, IV and V and its Fig. 5-7 inputs, reproduced by all
//! three planners of `waiter-mintime`.

use waiter_mintime::{
    divide_and_concur, minimum_time, optimize, MintimeError, Objective, OptimizeSettings, Request,
    Solution,
};

fn total_duration() -> OptimizeSettings {
    OptimizeSettings::default()
}

/// Table I: J, A1, A2, V, S, Time-1 (divide and concur), Time-2 (optimization).
const TABLE_I: [[f64; 7]; 10] = [
    [13.993, 29.524, 39.512, 111.573, 931.040, 14.113, 14.113],
    [17.379, 18.734, 30.036, 51.912, 298.339, 9.400, 9.400],
    [15.612, 55.095, 73.073, 342.028, 3384.488, 19.445, 19.444],
    [14.283, 27.565, 30.816, 66.488, 471.026, 11.413, 11.413],
    [19.827, 57.953, 70.299, 249.257, 2524.689, 17.287, 17.286],
    [18.797, 61.521, 70.647, 265.525, 2137.765, 15.604, 15.604],
    [13.196, 28.042, 41.902, 133.057, 1077.500, 14.709, 14.708],
    [19.687, 41.873, 53.159, 143.541, 837.230, 11.311, 11.310],
    [15.271, 27.977, 47.733, 149.203, 1284.563, 15.318, 15.318],
    [10.680, 10.904, 14.949, 20.925, 114.303, 8.334, 8.332],
];

/// The rows whose two printed columns differ (the paper calls it numerical
/// error): 3, 5, 7, 8 and 10 (1-based).
const TABLE_I_DISAGREEING_ROWS: [usize; 5] = [3, 5, 7, 8, 10];

#[test]
fn table_i_both_methods_agree_with_each_other_and_the_paper() {
    for (i, row) in TABLE_I.iter().enumerate() {
        let [j, a1, a2, v, s, time1, time2] = *row;
        let request = Request::jerk_limited(s, v, a1, a2, j);
        let dc = divide_and_concur(&request).unwrap();
        let exact = minimum_time(&request).unwrap();
        let t_dc = dc.duration();
        let opt = optimize(&request, &total_duration())
            .unwrap_or_else(|e| panic!("row {}: optimize: {e}", i + 1));
        let t_opt = opt.duration();
        assert!(
            (t_dc - t_opt).abs() <= 1e-9 * t_dc,
            "row {}: {t_dc} vs {t_opt}",
            i + 1
        );
        assert!(opt.constraint_violation.unwrap() <= 1e-10);
        assert!((exact.duration() - t_dc).abs() <= 1e-9 * t_dc);
        let printed = format!("{t_dc:.3}");
        assert!(
            printed == format!("{time1:.3}") || printed == format!("{time2:.3}"),
            "row {}: {printed} matches neither {time1} nor {time2}",
            i + 1
        );
        assert!((t_dc - time1).abs() <= 0.002 && (t_dc - time2).abs() <= 0.002);
        assert_eq!(
            time1 != time2,
            TABLE_I_DISAGREEING_ROWS.contains(&(i + 1)),
            "row {}",
            i + 1
        );
    }
}

/// Checks the durations T01, T12, T34, T45, T56 and the total against
/// printed values (3 and 5 decimals).
fn assert_row(s: &Solution, printed: [f64; 5], total: f64, label: &str) {
    let f = &s.free;
    let ours = [
        f.speed_up[0],
        f.speed_up[1],
        f.cruise,
        f.braking[0],
        f.braking[1],
    ];
    for (k, (o, p)) in ours.iter().zip(printed).enumerate() {
        assert!(
            (o - p).abs() <= 5e-4 + 1e-12,
            "{label}: duration {k}: {o} vs printed {p}"
        );
    }
    assert_eq!(
        format!("{:.5}", s.duration()),
        format!("{total:.5}"),
        "{label}: total"
    );
}

fn all_methods(request: &Request) -> [Solution; 3] {
    [
        divide_and_concur(request).unwrap(),
        optimize(request, &total_duration()).unwrap(),
        minimum_time(request).unwrap(),
    ]
}

#[test]
fn table_iv_symmetric_rows() {
    // A1 = A2, T01, T12, T34, total (J = 9, V = 0.3, S = 0.4)
    let rows = [
        (0.3, 0.033, 0.967, 0.3, 2.36667),
        (0.35, 0.039, 0.818, 0.437, 2.22937),
        (0.4, 0.044, 0.706, 0.539, 2.12778),
        (0.42, 0.047, 0.668, 0.572, 2.09429),
        (0.44, 0.049, 0.633, 0.603, 2.06404),
        (0.46, 0.051, 0.601, 0.63, 2.03662),
        (0.48, 0.053, 0.572, 0.655, 2.01167),
        (0.5, 0.056, 0.544, 0.678, 1.98889),
        (0.51, 0.057, 0.532, 0.688, 1.97824),
        (0.52, 0.058, 0.519, 0.699, 1.96803),
    ];
    for (a, t01, t12, t34, total) in rows {
        for s in all_methods(&Request::jerk_limited(0.4, 0.3, a, a, 9.0)) {
            assert_row(
                &s,
                [t01, t12, t34, t01, t12],
                total,
                &format!("Table IV A = {a} {:?}", s.method),
            );
        }
    }
}

#[test]
fn table_v_asymmetric_rows() {
    // A1, T01, T12, T34, T45, T56, total (J = 9, A2 = 0.4, V = 0.3, S = 0.4)
    let rows = [
        (0.55, 0.061, 0.484, 0.633, 2.03384),
        (0.62, 0.069, 0.415, 0.660, 2.00694),
        (0.64, 0.071, 0.398, 0.666, 2.00049),
        (0.68, 0.076, 0.366, 0.678, 1.98892),
        (0.70, 0.078, 0.351, 0.683, 1.98373),
        (0.72, 0.080, 0.337, 0.688, 1.97889),
        (0.74, 0.082, 0.323, 0.692, 1.97437),
        (0.75, 0.083, 0.317, 0.694, 1.97222),
        (0.78, 0.087, 0.298, 0.700, 1.96620),
        (0.80, 0.089, 0.286, 0.704, 1.96250),
    ];
    for (a1, t01, t12, t34, total) in rows {
        for s in all_methods(&Request::jerk_limited(0.4, 0.3, a1, 0.4, 9.0)) {
            assert_row(
                &s,
                [t01, t12, t34, 0.044, 0.706],
                total,
                &format!("Table V A1 = {a1} {:?}", s.method),
            );
        }
    }
}

#[test]
fn headline_asymmetric_is_6_8_percent_faster() {
    let sym = minimum_time(&Request::jerk_limited(0.4, 0.3, 0.4, 0.4, 9.0)).unwrap();
    let asym = minimum_time(&Request::jerk_limited(0.4, 0.3, 0.7, 0.4, 9.0)).unwrap();
    let gain = 1.0 - asym.duration() / sym.duration();
    assert_eq!(format!("{:.1}", 100.0 * gain), "6.8");
}

#[test]
fn fig_5_divide_and_concur_total_is_0_46_s() {
    let request = Request::jerk_limited(0.2, 0.8, 8.0, 4.0, 100.0);
    let s = divide_and_concur(&request).unwrap();
    assert!((s.duration() - 0.46).abs() <= 1e-12);
    assert!((optimize(&request, &total_duration()).unwrap().duration() - 0.46).abs() <= 1e-9);
}

#[test]
fn fig_7_divide_and_concur_fails_where_optimize_succeeds() {
    let request = Request::jerk_limited(0.2, 0.8, 10.0, 15.0, 100.0);
    match divide_and_concur(&request) {
        Err(MintimeError::Infeasible { segment, value, .. }) => {
            assert_eq!(segment, "T12");
            assert!((value + 0.02).abs() <= 1e-12, "{value}");
        }
        other => panic!("expected T12 infeasible, got {other:?}"),
    }
    for objective in [
        Objective::TotalDuration,
        Objective::TimeEffort { weight: 0.001 },
    ] {
        let settings = OptimizeSettings {
            objective,
            ..OptimizeSettings::default()
        };
        let s = optimize(&request, &settings).unwrap();
        assert!(s.reached.speed_up[0] < 10.0 && s.reached.braking[0] < 15.0);
        assert!(s.constraint_violation.unwrap() <= 1e-10);
        let end = s.profile.final_state();
        assert!((end.position() - 0.2).abs() <= 1e-12 && end.velocity().abs() <= 1e-12);
    }
    let exact = minimum_time(&request).unwrap();
    let opt = optimize(&request, &total_duration()).unwrap();
    assert!((exact.duration() - opt.duration()).abs() <= 1e-9 * exact.duration());
}

#[test]
fn fig_6_larger_effort_weight_lowers_accelerations_and_lengthens_the_move() {
    let request = Request::jerk_limited(0.2, 0.8, 10.0, 15.0, 100.0);
    let mut previous: Option<Solution> = None;
    for weight in [0.0, 1e-4, 1e-3, 5e-3, 1e-2, 5e-2] {
        let settings = OptimizeSettings {
            objective: Objective::TimeEffort { weight },
            ..OptimizeSettings::default()
        };
        let s = optimize(&request, &settings).unwrap();
        if let Some(p) = &previous {
            assert!(
                s.reached.speed_up[0] < p.reached.speed_up[0]
                    && s.reached.braking[0] < p.reached.braking[0],
                "R = {weight}: A1 {} A2 {} vs {:?}",
                s.reached.speed_up[0],
                s.reached.braking[0],
                p.reached
            );
            assert!(s.duration() > p.duration(), "R = {weight}");
        }
        previous = Some(s);
    }
}
