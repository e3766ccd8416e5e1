//! The paper's Tables I, IV and V and its Fig. 5-7 inputs, reproduced by all
//! three planners of `waiter-mintime`.

use waiter::paper::{TABLE_I, TABLE_IV, TABLE_I_DISAGREEING_ROWS, TABLE_V};
use waiter_mintime::{
    divide_and_concur, minimum_time, optimize, MintimeError, Objective, OptimizeSettings, Request,
    Solution,
};

fn total_duration() -> OptimizeSettings {
    OptimizeSettings::default()
}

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
    for (a, t01, t12, t34, total, _remark) in TABLE_IV {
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
    for (a1, t01, t12, t34, t45, t56, total, _remark) in TABLE_V {
        for s in all_methods(&Request::jerk_limited(0.4, 0.3, a1, 0.4, 9.0)) {
            assert_row(
                &s,
                [t01, t12, t34, t45, t56],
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
