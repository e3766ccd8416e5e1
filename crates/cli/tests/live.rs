//! `waiter simulate` and `waiter track`: the disturbances through
//! the command line, the line protocol, and the refusals.

mod common;

use common::{success_json, temp, track, waiter};
use serde_json::Value;

#[test]
fn simulate_reports_both_loops_under_lag_drops_and_a_bump() {
    let v = success_json(&[
        "simulate",
        "--json",
        "--lag",
        "0.02",
        "--drop-every",
        "100",
        "--push-at",
        "1.0",
        "--push",
        "0.02",
    ]);
    let (open, closed) = (&v["open"], &v["closed"]);
    let f = |x: &Value| x.as_f64().unwrap();
    // the closed loop is back within 1 mm of the path in under 0.2 s and
    // stays there, the payload stable; the open loop never comes back
    assert!(f(&closed["back_within_1mm_after_s"]) <= 0.2, "{closed}");
    let after = f(&closed["max_path_error_after_recovery_m"]);
    assert!(after < 1e-3, "{closed}");
    assert_eq!(closed["payload"]["stable"], true);
    assert!(open["back_within_1mm_after_s"].is_null());
    assert!(f(&open["final_path_error_m"]) >= 10.0 * after, "{open}");
    assert!(f(&closed["joint_jerk_usage"]) < 1.0);
    assert_eq!(v["arm"]["push"]["joint"], 1);
    assert_eq!(v["plan"]["ticks"], 2024);
}

#[test]
fn simulate_stops_and_retargets() {
    let v = success_json(&["simulate", "--json", "--stop-at", "0.8"]);
    let m = &v["closed"]["maneuver"];
    assert_eq!(m["kind"], "stop", "{v}");
    assert!(m["end_error_m"].as_f64().unwrap() < 1e-3);
    assert_eq!(v["closed"]["done"], true);
    let v = success_json(&["simulate", "--json", "--retarget-at", "1", "--to", "0,0.3"]);
    let m = &v["closed"]["maneuver"];
    assert_eq!(m["kind"], "retarget", "{v}");
    assert!(m["end_error_m"].as_f64().unwrap() < 1e-3);
}

#[test]
fn simulate_refuses_bad_options_with_exit_2() {
    for (args, text) in [
        (vec!["--push", "0.02"], "--push-at"),
        (vec!["--push-at", "1"], "--push"),
        (vec!["--lag", "-1"], "--lag"),
        (vec!["--lag", "nan"], "--lag"),
        (
            vec!["--push-at", "1", "--push", "0.02", "--push-joint", "8"],
            "--push-joint is 8",
        ),
        (
            vec!["--push-at", "1", "--push", "0.02", "--push-joint", "0"],
            "--push-joint",
        ),
        (
            vec!["--push-at", "1e300", "--push", "0.02"],
            "--push-at is 1e300",
        ),
        (
            vec!["--stop-at", "1", "--retarget-at", "1", "--to", "0,0.3"],
            "one event",
        ),
        (vec!["--retarget-at", "1"], "--to"),
        (
            vec!["--retarget-at", "1", "--to", "0.05,0.3"],
            "off the line",
        ),
        (vec!["--stop-at", "inf"], "event time"),
    ] {
        let mut all = vec!["simulate"];
        all.extend(&args);
        let out = waiter(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(text), "{args:?}: {err}");
    }
}

/// The planned stream's rows: (t, q, dq).
fn planned_rows() -> Vec<(f64, Vec<f64>, Vec<f64>)> {
    let csv = temp("track-plan.csv");
    let out = waiter(&["plan", "--out", csv.to_str().unwrap()]);
    assert!(out.status.success());
    let text = std::fs::read_to_string(&csv).unwrap();
    text.lines()
        .skip(1)
        .map(|line| {
            let x: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
            (x[0], x[1..8].to_vec(), x[8..15].to_vec())
        })
        .collect()
}

#[test]
fn track_answers_every_line_follows_the_plan_and_survives_bad_lines() {
    let rows = planned_rows();
    let mut input = String::new();
    for (t, q, _) in &rows {
        input.push_str(&serde_json::json!({"t": t, "q": q}).to_string());
        input.push('\n');
    }
    // bad lines in the middle of the stream, and blank ones
    input.push_str(
        "not json\n\n{\"t\": 1.0}\n{\"t\": 1.0, \"q\": [1, 2]}\n{\"t\": \"x\", \"q\": []}\n",
    );
    input.push_str("{\"t\": 1, \"q\": [0,0,0,0,0,0,0], \"colour\": 1}\n");
    // after the end, at the end pose: done
    let (t_end, q_end, _) = rows.last().unwrap();
    input.push_str(&serde_json::json!({"t": t_end + 0.1, "q": q_end}).to_string());
    input.push('\n');
    let (answers, code) = track(&input);
    assert_eq!(code, 0);
    assert_eq!(answers.len(), rows.len() + 6);
    // measured on the plan, it commands the plan (to the feedback on the
    // plan's own sub-micrometre tracking error)
    let mut worst = 0.0f64;
    for (answer, (_, _, dq)) in answers.iter().zip(&rows) {
        let ours: Vec<f64> = answer["dq"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        for (a, b) in ours.iter().zip(dq) {
            worst = worst.max((a - b).abs());
        }
    }
    assert!(worst < 2e-3, "{worst}");
    for (k, text) in [
        (rows.len(), "not JSON"),
        (rows.len() + 1, "missing \"q\""),
        (rows.len() + 2, "7 joints"),
        (rows.len() + 3, "t must be a number"),
        (rows.len() + 4, "unknown field \"colour\""),
    ] {
        let e = answers[k]["error"].as_str().unwrap_or_default();
        assert!(e.contains(text), "{k}: {}", answers[k]);
    }
    // the line numbers count the blank one
    assert_eq!(answers[rows.len() + 1]["line"], rows.len() as u64 + 3);
    assert_eq!(answers.last().unwrap()["done"], true);
}

#[test]
fn track_stops_and_retargets_on_request() {
    let rows = planned_rows();
    let mut input = String::new();
    for (k, (t, q, _)) in rows.iter().enumerate().take(1200) {
        let mut line = serde_json::json!({"t": t, "q": q});
        if k == 1000 {
            line["stop"] = true.into();
        }
        if k == 1100 {
            line["target"] = serde_json::json!([0.0, 0.05, 0.0]);
        }
        input.push_str(&line.to_string());
        input.push('\n');
    }
    let (answers, code) = track(&input);
    assert_eq!(code, 0);
    let stop = &answers[1000]["stop"];
    assert!(
        stop["duration"].as_f64().unwrap() > 0.1,
        "{}",
        answers[1000]
    );
    assert!(stop["distance"].as_f64().unwrap() > 0.01);
    // at 1.1 s the stop has not ended: the tray still moves along +y, and
    // 5 cm from the start lies behind it, on the line: a reverse
    let retarget = &answers[1100]["retarget"];
    assert!(
        retarget["duration"].as_f64().unwrap() > 0.1,
        "{}",
        answers[1100]
    );
    // and a target off the line is an error line, the stream goes on
    let mut input = String::new();
    for (k, (t, q, _)) in rows.iter().enumerate().take(1002) {
        let mut line = serde_json::json!({"t": t, "q": q});
        if k == 1000 {
            line["target"] = serde_json::json!([0.05, 0.3]);
        }
        input.push_str(&line.to_string());
        input.push('\n');
    }
    let (answers, _) = track(&input);
    assert!(answers[1000]["error"]
        .as_str()
        .unwrap()
        .contains("off the line"));
    assert!(answers[1001]["dq"].is_array());
}
