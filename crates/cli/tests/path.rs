//! `waiter plan` for paths: `--via`, `--move DX,DY,DZ`, `--blend`, `--task`,
//! the summary's `path` and `stop_and_go_duration`, and the refusals.

mod common;

use common::{assert_plans_refused, json, success_json, temp, waiter};

/// A corner with a rise: 0.2 m along +y, then 0.15 m along +x rising 5 cm.
const CORNER: [&str; 4] = ["--via", "0,0.2", "--move", "0.15,0.2,0.05"];

#[test]
fn a_corner_reports_its_path_and_both_durations() {
    let corner = |blend: &'static str| {
        let mut args = vec!["plan", "--json", "--blend", blend];
        args.extend(CORNER);
        success_json(&args)
    };
    let v = corner("0.03");
    let path = &v["path"];
    let points = path["points"].as_array().unwrap();
    assert_eq!(points.len(), 3, "{path}");
    // absolute tray positions: the via point is 0.2 m along +y of the start
    let (start, via) = (&points[0], &points[1]);
    assert!((via[1].as_f64().unwrap() - start[1].as_f64().unwrap() - 0.2).abs() < 1e-12);
    assert!((points[2][2].as_f64().unwrap() - start[2].as_f64().unwrap() - 0.05).abs() < 1e-12);
    assert_eq!(path["blend"], 0.03);
    let length = path["length"].as_f64().unwrap();
    assert!((length - (0.2 + (0.15f64 * 0.15 + 0.05 * 0.05).sqrt())).abs() < 1e-12);
    let deviation = path["via_deviation_m"][0].as_f64().unwrap();
    assert!(deviation > 0.0 && deviation <= 0.03 + 5e-4, "{deviation}");
    let (duration, stop_and_go) = (
        v["duration"].as_f64().unwrap(),
        v["stop_and_go_duration"].as_f64().unwrap(),
    );
    assert!(duration < stop_and_go, "{duration} vs {stop_and_go}");
    // stopping at the via point: the sum of the two rest-to-rest times
    let v0 = corner("0");
    let segments = v0["path"]["segments"].as_array().unwrap();
    let sum: f64 = segments
        .iter()
        .map(|s| s["duration"].as_f64().unwrap())
        .sum();
    assert!((v0["stop_and_go_duration"].as_f64().unwrap() - sum).abs() < 1e-12);
    assert!(v0["path"]["via_deviation_m"][0].as_f64().unwrap() < 5e-4);
    assert_eq!(v0["stop_and_go_duration"], v["stop_and_go_duration"]);
}

#[test]
fn a_task_file_gives_the_same_plan_and_options_override_it() {
    let task = temp("corner-task.json");
    std::fs::write(
        &task,
        r#"{"points": [[0, 0.2], [0.15, 0.2, 0.05]], "blend": 0.03, "velocity": 0.25}"#,
    )
    .unwrap();
    let task_s = task.to_str().unwrap();
    let from_file = success_json(&["plan", "--json", "--task", task_s]);
    let mut flags = vec!["plan", "--json", "--blend", "0.03", "--velocity", "0.25"];
    flags.extend(CORNER);
    let from_flags = success_json(&flags);
    assert_eq!(from_file, from_flags);
    // a flag beats the file
    let faster = success_json(&["plan", "--json", "--task", task_s, "--velocity", "0.3"]);
    assert!(faster["duration"].as_f64().unwrap() < from_file["duration"].as_f64().unwrap());
    // unknown fields and bad points are refused (exit 2) naming them
    for (text, what) in [
        (r#"{"points": [[0, 0.2]], "colour": "red"}"#, "colour"),
        (r#"{"points": [[0, 0.2, 0, 1]]}"#, "DX,DY or DX,DY,DZ"),
        (r#"{"points": [[0, 0.2]"#, "task file"),
    ] {
        std::fs::write(&task, text).unwrap();
        let out = waiter(&["plan", "--json", "--task", task_s]);
        assert_eq!(out.status.code(), Some(2), "{text}");
        let v = json(&out);
        assert!(v["error"].as_str().unwrap().contains(what), "{text}: {v}");
    }
}

#[test]
fn unreachable_points_and_bad_paths_are_refused() {
    let cases: [(&[&str], i32, &str); 5] = [
        // a via point beyond the arm: infeasible, the segment named
        (
            &["--via", "1.5,0,0", "--move", "0,0.2"],
            3,
            "segment 1 cannot be reached",
        ),
        (
            &["--via", "0,0.2", "--move", "0,0.2,1.5"],
            3,
            "segment 2 cannot be reached",
        ),
        (&["--via", "0,0.2", "--move", "0,0.2"], 2, "at least"),
        (&["--via", "0,0.2,0,0"], 2, "--via"),
        (&["--blend", "-0.01", "--via", "0,0.2"], 2, "--blend"),
    ];
    assert_plans_refused(&cases, "never-path.csv");
}

#[test]
fn a_path_beyond_the_joint_limits_names_its_segment_and_fits() {
    // along +x from the ready pose joint 4 runs out of acceleration in the
    // second segment (as the straight 0.4 m move does)
    let args = ["plan", "--json", "--via", "0.2,0", "--move", "0.4,0"];
    let out = waiter(&args);
    assert_eq!(out.status.code(), Some(3));
    let v = json(&out);
    assert_eq!(v["check"]["name"], "joint acceleration", "{v}");
    assert_eq!(v["check"]["segment"], 2, "{v}");
    assert!(v["error"].as_str().unwrap().contains("(segment 2)"), "{v}");
    // --fit slows the whole path until it passes
    let mut fit = args.to_vec();
    fit.push("--fit");
    let v = success_json(&fit);
    let scale = v["fit_scale"].as_f64().unwrap();
    assert!(scale > 0.5 && scale < 1.0, "{scale}");
    // the collinear via point is passed on the line, not stopped at
    assert!(v["path"]["via_deviation_m"][0].as_f64().unwrap() < 1e-3);
    assert!(v["duration"].as_f64().unwrap() < v["stop_and_go_duration"].as_f64().unwrap());
}
