//! The `waiter` command line: outputs, exit statuses, no partial files.

use std::process::Command;

mod common;
use common::{assert_plans_refused, json, run, temp, waiter};

use serde_json::Value;

#[test]
fn profile_json_and_samples() {
    let csv = temp("table-v.csv");
    let out = run(&format!("profile --distance 0.4 --velocity 0.3 --accel 0.7 --decel 0.4 --jerk 9 --json --samples {}", csv.display()));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out);
    assert_eq!(v["order"], 3);
    assert_eq!(v["method"], "minimum-time");
    assert_eq!(format!("{:.5}", v["duration"].as_f64().unwrap()), "1.98373");
    assert_eq!(v["durations"].as_array().unwrap().len(), 7);
    assert!((v["reached"]["speed_up"][0].as_f64().unwrap() - 0.7).abs() < 1e-12);
    assert!(v.get("iterations").is_none());
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "t,p,v,a,j");
    // k / 1000 < 1.98373 for k = 0..=1983, then the end: 1985 rows + header.
    assert_eq!(lines.len(), 1 + 1984 + 1);
    let last: Vec<f64> = lines[lines.len() - 1]
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!((last[1] - 0.4).abs() < 1e-12 && last[2].abs() < 1e-12);

    let out = run("profile --distance 0.4 --velocity 0.3 --accel 0.7 --decel 0.4 --jerk 9 --method optimize --json");
    let v = json(&out);
    assert!(v["iterations"].as_u64().unwrap() > 0);
    assert!((v["duration"].as_f64().unwrap() - 1.98373).abs() < 5e-6);

    // Order 4 with --layer and --top, CSV header t,x0..x4.
    let csv4 = temp("order4.csv");
    let out = run(&format!("profile --order 4 --distance 0.4 --velocity 0.3 --layer 2=0.7,0.4 --layer 3=9,9 --top 200 --samples {} --rate 100", csv4.display()));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv4).unwrap();
    assert!(text.starts_with("t,x0,x1,x2,x3,x4\n"));
}

#[test]
fn profile_errors_exit_2_or_3_and_leave_no_file() {
    let csv = temp("never.csv");
    let bad = run(&format!(
        "profile --distance -1 --velocity 0.3 --accel 0.7 --decel 0.4 --jerk 9 --samples {}",
        csv.display()
    ));
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("distance"));
    assert!(!csv.exists());
    let nan = run("profile --distance 0.2 --velocity NaN --accel 1 --decel 1 --jerk 1");
    assert_eq!(nan.status.code(), Some(2));
    // The paper's failing example: divide-and-concur finds T12 = -0.02 s.
    let infeasible = run(&format!("profile --distance 0.2 --velocity 0.8 --accel 10 --decel 15 --jerk 100 --method divide-and-concur --samples {}", csv.display()));
    assert_eq!(infeasible.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&infeasible.stderr).contains("T12"));
    assert!(!csv.exists());
    let missing = run("profile --distance 0.2 --velocity 0.8 --jerk 100");
    assert_eq!(missing.status.code(), Some(2));
}

#[test]
fn stability_json() {
    let out = waiter(&["stability", "--json"]);
    assert!(out.status.success());
    let v = json(&out);
    assert!((v["speed_up"]["critical_acceleration"].as_f64().unwrap() - 0.8598).abs() < 3e-4);
    assert!((v["braking"]["tipping_angle"].as_f64().unwrap() - 0.0570).abs() < 1.5e-4);
    assert!(v["sliding_acceleration"].is_null());
    let glass = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/payloads/tall-glass.json"
    );
    let out = waiter(&[
        "stability",
        "--payload",
        glass,
        "--direction",
        "1,1",
        "--margin",
        "0.5",
        "--json",
    ]);
    let v = json(&out);
    assert!((v["sliding_acceleration"].as_f64().unwrap() - 0.5 * 9.81).abs() < 1e-12);
    assert!((v["limits"]["speed_up"].as_f64().unwrap() - 0.5 * 9.81 * 0.03 / 0.075).abs() < 1e-6);
    let bad = temp("bad-payload.json");
    std::fs::write(&bad, r#"{"name": "x", "parts": [{"box": {"size": [0.1, 0.1, 0.1]}, "mass": -1, "position": [0, 0, 0.05]}]}"#).unwrap();
    let out = waiter(&["stability", "--payload", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("parts[0].mass"));
}

#[test]
fn fk_and_ik() {
    let out = run("fk --q 0,-0.7853981633974483,0,-2.356194490192345,0,1.5707963267948966,0.7853981633974483 --json");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out);
    let p = &v["flange"]["position"];
    assert!((p[0].as_f64().unwrap() - 0.307).abs() < 1e-3);
    assert!((p[2].as_f64().unwrap() - 0.590).abs() < 1e-3);
    assert!((v["tray"]["quaternion"][0].as_f64().unwrap() - 1.0).abs() < 1e-12);
    let out = waiter(&["ik", "--position", "0.35,0.1,0.5", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out);
    assert_eq!(v["q"].as_array().unwrap().len(), 7);
    assert!(v["residual"]["position_m"].as_f64().unwrap() < 1e-9);
    // Round trip: FK of the solution is the target.
    let q: Vec<String> = v["q"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.to_string())
        .collect();
    let fk = json(&waiter(&["fk", "--q", &q.join(","), "--json"]));
    let t = &fk["tray"]["position"];
    assert!((t[1].as_f64().unwrap() - 0.1).abs() < 1e-9);
    // Beyond the chain's reach: invalid input. Within it but not solvable
    // (1.2 m ahead, past the shoulder's 0.86 m): infeasible.
    let far = waiter(&["ik", "--position", "2,0,0.5"]);
    assert_eq!(far.status.code(), Some(2));
    let unsolved = waiter(&["ik", "--position", "1.2,0,0.4"]);
    assert_eq!(unsolved.status.code(), Some(3));
    let short = waiter(&["fk", "--q", "0,0,0"]);
    assert_eq!(short.status.code(), Some(2));
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/panda/panda.urdf");
    let custom = waiter(&[
        "fk",
        "--q",
        "0,-0.7853981633974483,0,-2.356194490192345,0,1.5707963267948966,0.7853981633974483",
        "--urdf",
        urdf,
        "--base",
        "panda_link0",
        "--tip",
        "panda_link8",
        "--json",
    ]);
    let v = json(&custom);
    assert!((v["tip"]["position"][0].as_f64().unwrap() - 0.307).abs() < 1e-3);
    let missing = waiter(&[
        "fk",
        "--q",
        "0",
        "--urdf",
        urdf,
        "--base",
        "panda_link0",
        "--tip",
        "hand",
    ]);
    assert_eq!(missing.status.code(), Some(2));
}

#[test]
fn plan_default_writes_every_format_and_failures_write_nothing() {
    let csv = temp("plan.csv");
    let out = waiter(&["plan", "--json", "--out", csv.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out);
    let ticks = v["ticks"].as_u64().unwrap() as usize;
    assert_eq!(v["verification"]["payload"], "stable");
    assert_eq!(v["fit_scale"], 1.0);
    assert_eq!(v["profile"]["method"], "minimum-time");
    for key in ["position", "velocity", "acceleration", "jerk"] {
        let usage = v["verification"]["joint_limit_usage"][key]
            .as_array()
            .unwrap();
        assert_eq!(usage.len(), 7);
        assert!(usage
            .iter()
            .all(|u| (0.0..1.0).contains(&u.as_f64().unwrap())));
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "t,q1,q2,q3,q4,q5,q6,q7,dq1,dq2,dq3,dq4,dq5,dq6,dq7"
    );
    assert_eq!(lines.len(), ticks + 1);
    for format in ["jsonl", "ros-json"] {
        let path = temp(&format!("plan.{format}"));
        let out = waiter(&["plan", "--format", format, "--out", path.to_str().unwrap()]);
        assert!(out.status.success());
        let text = std::fs::read_to_string(&path).unwrap();
        if format == "jsonl" {
            assert_eq!(text.lines().count(), ticks);
            let first: Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
            assert_eq!(first["dq"].as_array().unwrap().len(), 7);
        } else {
            let msg: Value = serde_json::from_str(&text).unwrap();
            assert_eq!(msg["joint_names"][3], "panda_joint4");
            assert_eq!(msg["points"].as_array().unwrap().len(), ticks);
            assert!(msg["points"][1]["time_from_start"]["nanosec"] == 1_000_000);
        }
    }
    // Failures: exit 3 (or 2), --json says why, no file.
    let never = temp("never-plan.csv");
    let never_s = never.to_str().unwrap();
    let cases: [(&[&str], i32, &str); 7] = [
        (&["--decel", "1.2"], 3, "payload tips over"),
        (&["--move", "0.4,0"], 3, "joint acceleration"),
        (
            // a start outside the joint limits is invalid input, named
            &["--start", "0,-0.785,0,-0.0698,0,1.57,0.785"],
            2,
            "--start is q4 = -0.0698",
        ),
        // an end (or via point) the arm cannot reach is infeasible, named
        (
            &["--move", "2,0"],
            3,
            "segment 1 cannot be reached: the target is",
        ),
        (&["--move", "0.9,0"], 3, "inverse kinematics"),
        (&["--velocity", "NaN"], 2, "--velocity"),
        (&["--jerk", "-9"], 2, "--jerk"),
    ];
    assert_plans_refused(&cases, "never-plan.csv");
    // The joint-acceleration case names joint 4; --fit slows it until it passes.
    let out = waiter(&["plan", "--json", "--move", "0.4,0"]);
    assert_eq!(json(&out)["check"]["joint"], 4);
    let out = waiter(&[
        "plan", "--json", "--move", "0.4,0", "--fit", "--out", never_s,
    ]);
    assert!(out.status.success());
    let scale = json(&out)["fit_scale"].as_f64().unwrap();
    assert!(scale > 0.5 && scale < 1.0, "{scale}");
    assert!(never.exists());
}

#[test]
fn tiny_payload_limits_are_refused() {
    let tiny = temp("needle.json");
    // A needle: 1 um square base (the smallest part accepted), 10 m tall:
    // limits 0.7 * 9.81 * 1e-7: the default 0.4 m move would take about
    // 1,500 s.
    std::fs::write(&tiny, r#"{"name": "needle", "parts": [{"box": {"size": [1e-6, 1e-6, 10.0]}, "mass": 0.01, "position": [0, 0, 5.0]}]}"#).unwrap();
    let out = waiter(&["plan", "--payload", tiny.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_closed_stdout_is_not_a_panic() {
    // `waiter reproduce | head -1`: the reader goes away early.
    let mut child = Command::new(env!("CARGO_BIN_EXE_waiter"))
        .arg("reproduce")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_ne!(
        out.status.code(),
        Some(101),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
}

/// A count option given a negative or fractional value names it (a negative
/// one was "unexpected argument '-1' found", as if it were another option),
/// exit 2, and nothing is planned.
#[test]
fn count_options_name_a_negative_or_fractional_value() {
    for (args, said) in [
        (&["simulate", "--drop-every", "-1"][..], "-1 is negative"),
        (&["simulate", "--push-joint", "-2"], "-2 is negative"),
        (&["plan", "--order", "-1"], "-1 is negative"),
        (
            &["simulate", "--drop-every", "1.5"],
            "1.5 is not a whole number",
        ),
        (&["simulate", "--drop-every", "x"], "`x` is not a number"),
        (
            &["simulate", "--drop-every", "99999999999999999999"],
            "is too large",
        ),
        // every cycle dropped: the arm would never move
        (&["simulate", "--drop-every", "1"], "drops every cycle"),
    ] {
        let out = waiter(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let message = String::from_utf8_lossy(&out.stderr);
        assert!(message.contains(said), "{args:?}: {message}");
    }
}
