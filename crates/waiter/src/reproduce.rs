//! `waiter reproduce`: the paper's tables next to ours, with differences.

use serde_json::{json, Value};
use waiter_mintime::{
    divide_and_concur, minimum_time, optimize, OptimizeSettings, Request, Solution,
};
use waiter_stability::{simulate, RockingSettings, TrialSummary, Verdict, PAPER_GRAVITY};

use crate::error::Result;
use crate::paper::{
    EXPERIMENT, HEADLINE, TABLE_I, TABLE_III, TABLE_III_AVERAGE, TABLE_IV, TABLE_V,
};

/// Rocking verdict of the plywood block (its equivalent block along `+x`)
/// under a planned profile, then 2 s at rest.
///
/// # Errors
/// Payload or simulation errors (not expected for the compiled-in block).
pub fn plywood_verdict(solution: &Solution) -> Result<(Verdict, f64)> {
    let plywood = crate::stability::load_payload(None)?;
    let block = plywood.rocking_block([1.0, 0.0], PAPER_GRAVITY)?;
    let p = &solution.profile;
    let out = simulate(
        &block,
        |t| p.state_at(t).acceleration(),
        p.duration(),
        &RockingSettings::default(),
    )?;
    Ok((out.verdict, out.max_tilt))
}

fn verdict_name(v: Verdict) -> &'static str {
    match v {
        Verdict::Stable => "Stable",
        Verdict::Wobble => "Wobble",
        Verdict::TipOver => "Tip over",
    }
}

fn experiment(a1: f64, a2: f64) -> Request {
    let (j, v, s) = EXPERIMENT;
    Request::jerk_limited(s, v, a1, a2, j)
}

/// Every table of the paper we reproduce, as one JSON object with a key per
/// table (`table_i`, `table_iii`, `table_iv`, `table_v`, `headline`).
///
/// # Errors
/// Planner or payload errors (none expected: every printed input is valid).
pub fn report() -> Result<Value> {
    let mut table_i = Vec::new();
    for (i, row) in TABLE_I.iter().enumerate() {
        let [j, a1, a2, v, s, t1, t2] = *row;
        let request = Request::jerk_limited(s, v, a1, a2, j);
        let dc = divide_and_concur(&request)?.duration();
        let opt = optimize(&request, &OptimizeSettings::default())?.duration();
        let exact = minimum_time(&request)?.duration();
        table_i.push(json!({
            "row": i + 1,
            "inputs": {"jerk": j, "accel": a1, "decel": a2, "velocity": v, "distance": s},
            "paper": {"time_1": t1, "time_2": t2},
            "ours": {"divide_and_concur": dc, "optimize": opt, "minimum_time": exact},
            "difference": {"time_1": dc - t1, "time_2": opt - t2},
        }));
    }

    let back: Vec<f64> = TABLE_III.iter().map(|r| r.0).collect();
    let front: Vec<f64> = TABLE_III.iter().map(|r| r.1).collect();
    let b = TrialSummary::from_angles("back", &back, PAPER_GRAVITY)?;
    let f = TrialSummary::from_angles("front", &front, PAPER_GRAVITY)?;
    let trials: Vec<Value> = TABLE_III
        .iter()
        .enumerate()
        .map(|(i, r)| {
            json!({
                "trial": i + 1,
                "paper": {"back_angle": r.0, "front_angle": r.1, "back_acceleration": r.2, "front_acceleration": r.3},
                "ours": {"back_acceleration": b.accelerations[i], "front_acceleration": f.accelerations[i]},
                "difference": {"back_acceleration": b.accelerations[i] - r.2, "front_acceleration": f.accelerations[i] - r.3},
            })
        })
        .collect();
    let (pa, pf, pab, paf) = TABLE_III_AVERAGE;
    let table_iii = json!({
        "trials": trials,
        "average": {
            "paper": {"back_angle": pa, "front_angle": pf, "back_acceleration": pab, "front_acceleration": paf},
            "ours": {"back_angle": b.mean_angle, "front_angle": f.mean_angle, "back_acceleration": b.mean_acceleration, "front_acceleration": f.mean_acceleration},
            "difference": {"back_angle": b.mean_angle - pa, "front_angle": f.mean_angle - pf, "back_acceleration": b.mean_acceleration - pab, "front_acceleration": f.mean_acceleration - paf},
        },
        "note": "g = 9.81 m/s^2; the paper's front average angle 0.0570 is not the mean of its printed trials (0.05708)",
    });

    let mut table_iv = Vec::new();
    for &(a, t01, t12, t34, total, remark) in &TABLE_IV {
        let s = minimum_time(&experiment(a, a))?;
        let d = s.profile.durations();
        let (verdict, tilt) = plywood_verdict(&s)?;
        table_iv.push(json!({
            "a": a,
            "paper": {"t01": t01, "t12": t12, "t34": t34, "total": total, "remark": remark},
            "ours": {"t01": d[0], "t12": d[1], "t34": d[3], "total": s.duration(), "verdict": verdict_name(verdict), "max_tilt_rad": tilt},
            "difference": {"t01": d[0] - t01, "t12": d[1] - t12, "t34": d[3] - t34, "total": s.duration() - total},
        }));
    }
    let mut table_v = Vec::new();
    for &(a1, t01, t12, t34, t45, t56, total, remark) in &TABLE_V {
        let s = minimum_time(&experiment(a1, 0.4))?;
        let d = s.profile.durations();
        let (verdict, tilt) = plywood_verdict(&s)?;
        table_v.push(json!({
            "a1": a1,
            "paper": {"t01": t01, "t12": t12, "t34": t34, "t45": t45, "t56": t56, "total": total, "remark": remark},
            "ours": {"t01": d[0], "t12": d[1], "t34": d[3], "t45": d[4], "t56": d[5], "total": s.duration(), "verdict": verdict_name(verdict), "max_tilt_rad": tilt},
            "difference": {"t01": d[0] - t01, "t12": d[1] - t12, "t34": d[3] - t34, "t45": d[4] - t45, "t56": d[5] - t56, "total": s.duration() - total},
        }));
    }
    let sym = minimum_time(&experiment(0.4, 0.4))?.duration();
    let asym = minimum_time(&experiment(0.7, 0.4))?.duration();
    let gain = 100.0 * (1.0 - asym / sym);
    let (psym, pasym, pgain) = HEADLINE;
    let headline = json!({
        "symmetric": {"paper": psym, "ours": sym, "difference": sym - psym},
        "asymmetric": {"paper": pasym, "ours": asym, "difference": asym - pasym},
        "gain_percent": {"paper": pgain, "ours": gain, "difference": gain - pgain},
    });
    Ok(json!({
        "table_i": table_i,
        "table_iii": table_iii,
        "table_iv": table_iv,
        "table_v": table_v,
        "headline": headline,
    }))
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// The report as text tables: paper, ours, difference.
pub fn report_text(report: &Value) -> String {
    let mut out = String::new();
    out.push_str("Table I: total time (s), paper Time-1 / Time-2 vs divide-and-concur / optimize / minimum_time\n");
    out.push_str(" row |  Time-1  Time-2 |   d&c      optimize  minimum  | diff-1   diff-2\n");
    for r in report["table_i"].as_array().into_iter().flatten() {
        out.push_str(&format!(
            " {:>3} | {:>7.3} {:>7.3} | {:>8.5} {:>9.5} {:>8.5} | {:+.1e} {:+.1e}\n",
            r["row"].as_u64().unwrap_or(0),
            f(&r["paper"]["time_1"]),
            f(&r["paper"]["time_2"]),
            f(&r["ours"]["divide_and_concur"]),
            f(&r["ours"]["optimize"]),
            f(&r["ours"]["minimum_time"]),
            f(&r["difference"]["time_1"]),
            f(&r["difference"]["time_2"]),
        ));
    }
    out.push_str("\nTable III: critical acceleration g tan(theta) (m/s^2), g = 9.81\n");
    out.push_str(" trial | back: paper  ours     diff     | front: paper  ours     diff\n");
    let t3 = &report["table_iii"];
    for r in t3["trials"].as_array().into_iter().flatten() {
        out.push_str(&format!(
            " {:>5} |       {:.4}  {:.5}  {:+.1e} |        {:.4}  {:.5}  {:+.1e}\n",
            r["trial"].as_u64().unwrap_or(0),
            f(&r["paper"]["back_acceleration"]),
            f(&r["ours"]["back_acceleration"]),
            f(&r["difference"]["back_acceleration"]),
            f(&r["paper"]["front_acceleration"]),
            f(&r["ours"]["front_acceleration"]),
            f(&r["difference"]["front_acceleration"]),
        ));
    }
    let a = &t3["average"];
    out.push_str(&format!(
        "  mean |       {:.4}  {:.5}  {:+.1e} |        {:.4}  {:.5}  {:+.1e}\n  angles: back {:.4} vs {:.5}, front {:.4} vs {:.5} rad ({})\n",
        f(&a["paper"]["back_acceleration"]), f(&a["ours"]["back_acceleration"]), f(&a["difference"]["back_acceleration"]),
        f(&a["paper"]["front_acceleration"]), f(&a["ours"]["front_acceleration"]), f(&a["difference"]["front_acceleration"]),
        f(&a["paper"]["back_angle"]), f(&a["ours"]["back_angle"]), f(&a["paper"]["front_angle"]), f(&a["ours"]["front_angle"]),
        t3["note"].as_str().unwrap_or(""),
    ));
    out.push_str("\nTable IV: symmetric, J = 9, V = 0.3, S = 0.4 (paper / ours)\n");
    out.push_str("    A  |  T01          T12          T34          | total               diff     | remark   / rocking\n");
    for r in report["table_iv"].as_array().into_iter().flatten() {
        out.push_str(&format!(
            " {:>5} | {:.3}/{:.4} {:.3}/{:.4} {:.3}/{:.4} | {:.5}/{:.6} {:+.1e} | {:<8} / {}\n",
            f(&r["a"]),
            f(&r["paper"]["t01"]),
            f(&r["ours"]["t01"]),
            f(&r["paper"]["t12"]),
            f(&r["ours"]["t12"]),
            f(&r["paper"]["t34"]),
            f(&r["ours"]["t34"]),
            f(&r["paper"]["total"]),
            f(&r["ours"]["total"]),
            f(&r["difference"]["total"]),
            r["paper"]["remark"].as_str().unwrap_or(""),
            r["ours"]["verdict"].as_str().unwrap_or(""),
        ));
    }
    out.push_str("\nTable V: asymmetric, A2 = 0.4 (paper / ours)\n");
    out.push_str("   A1  |  T01          T12          T34          T45          T56          | total               diff     | remark   / rocking\n");
    for r in report["table_v"].as_array().into_iter().flatten() {
        out.push_str(&format!(
            " {:>5} | {:.3}/{:.4} {:.3}/{:.4} {:.3}/{:.4} {:.3}/{:.4} {:.3}/{:.4} | {:.5}/{:.6} {:+.1e} | {:<8} / {}\n",
            f(&r["a1"]), f(&r["paper"]["t01"]), f(&r["ours"]["t01"]), f(&r["paper"]["t12"]), f(&r["ours"]["t12"]),
            f(&r["paper"]["t34"]), f(&r["ours"]["t34"]), f(&r["paper"]["t45"]), f(&r["ours"]["t45"]),
            f(&r["paper"]["t56"]), f(&r["ours"]["t56"]), f(&r["paper"]["total"]), f(&r["ours"]["total"]),
            f(&r["difference"]["total"]), r["paper"]["remark"].as_str().unwrap_or(""), r["ours"]["verdict"].as_str().unwrap_or(""),
        ));
    }
    let h = &report["headline"];
    out.push_str(&format!(
        "\nHeadline: symmetric 0.4 m/s^2 {:.5} s (paper {:.5}), asymmetric 0.7/0.4 {:.5} s (paper {:.5}): {:.1}% faster (paper {:.1}%)\n",
        f(&h["symmetric"]["ours"]), f(&h["symmetric"]["paper"]), f(&h["asymmetric"]["ours"]), f(&h["asymmetric"]["paper"]),
        f(&h["gain_percent"]["ours"]), f(&h["gain_percent"]["paper"]),
    ));
    out
}
