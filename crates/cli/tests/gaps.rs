//! No silent gaps in the offline verdict (issue 24): every command of the
//! issue, with what it does now. Each of these failed before the change.

mod common;

use std::process::Command;
use std::time::Duration;

use common::{json, run_with_deadline, stderr, success_json, temp, track, waiter, LIMITS, URDF};

const READY: &str = "0,-0.785398,0,-2.356194,0,1.570796,0.785398";

/// Exit `code`, and standard error containing every one of `texts`.
fn refused(args: &[&str], code: i32, texts: &[&str]) -> String {
    let out = waiter(args);
    let message = stderr(&out);
    assert_eq!(out.status.code(), Some(code), "{args:?}: {message}");
    for text in texts {
        assert!(
            message.contains(text),
            "{args:?}: {message:?} lacks {text:?}"
        );
    }
    message
}

#[test]
fn a_urdf_without_acceleration_limits_is_refused_and_a_limits_file_checks_them() {
    // 1. --urdf used to turn the acceleration and jerk checks off: this
    // move passed with usage 0.0, replayed joint 4 at 1.166x its limit.
    let urdf = ["--urdf", URDF, "--base", "panda_link0", "--tip", "tray"];
    let mut args = vec!["plan", "--start", READY, "--move", "0.4,0"];
    args.extend(urdf);
    refused(&args, 2, &["--limits", "acceleration limit", "limits file"]);
    // with the limits file: refused as the built-in Panda refuses it
    args.extend(["--limits", LIMITS]);
    refused(&args, 3, &["joint acceleration", "joint 4"]);
    // and --fit finds the same scale as the built-in Panda, every limit used
    args.extend(["--fit", "--json"]);
    let custom = success_json(&args);
    let panda = success_json(&["plan", "--move", "0.4,0", "--fit", "--json"]);
    assert_eq!(custom["fit_scale"], panda["fit_scale"]);
    for kind in ["acceleration", "jerk"] {
        let usage = custom["verification"]["joint_limit_usage"][kind]
            .as_array()
            .unwrap();
        assert!(
            usage.iter().all(|u| u.as_f64().unwrap() > 0.0),
            "{kind}: {usage:?}"
        );
    }
    assert_eq!(
        custom["verification"]["judged"]["joint_limits"],
        serde_json::json!(["position", "velocity", "acceleration", "jerk"])
    );
    // no --start: the default is what docs/cli.md says, and the message
    // says it was the default rather than blaming a --start never given
    let mut args = vec!["plan"];
    args.extend(urdf);
    args.extend(["--limits", LIMITS]);
    refused(
        &args,
        2,
        &[
            "the default start (the middle of every joint's range)",
            "give a start configuration",
        ],
    );
    // a limits file without the URDF is refused by the parser
    let out = waiter(&["plan", "--limits", LIMITS]);
    assert_eq!(out.status.code(), Some(2));
    // FK and IK need no acceleration limits
    let mut fk = vec!["fk", "--q", READY, "--json"];
    fk.extend(urdf);
    assert!(success_json(&fk)["tip"]["position"].is_array());
}

fn one_axis_payload() -> std::path::PathBuf {
    let path = temp("one-axis.json");
    std::fs::write(
        &path,
        r#"{"name": "one-axis", "footprint_length": 0.012, "tipping_trials": {"backward": [0.09, 0.085], "forward": [0.058, 0.055]}}"#,
    )
    .unwrap();
    path
}

#[test]
fn a_payload_known_along_one_axis_is_planned_along_it_only() {
    // 2. sideways it got limits of 9e15 m/s^2 and "stable"
    let payload = one_axis_payload();
    let p = payload.to_str().unwrap();
    for yaw in ["1.5708", "-1.5708", "0.7854", "1e-5"] {
        let args = [
            "plan",
            "--payload",
            p,
            "--payload-yaw",
            yaw,
            "--move",
            "0,0.3",
            "--fit",
        ];
        refused(&args, 2, &["--payload", "one-axis", "segment 1", "x axis"]);
    }
    // a path whose second segment runs sideways names segment 2
    let args = [
        "plan",
        "--payload",
        p,
        "--via",
        "0,0.15",
        "--move",
        "0.1,0.15",
        "--blend",
        "0.02",
    ];
    refused(&args, 2, &["one-axis", "segment 2"]);
    // along its axis (either way) it plans, at its trials' limits
    for (yaw, moved) in [
        ("0", "0,0.3"),
        ("3.141592653589793", "0,0.3"),
        ("0", "0,-0.3"),
    ] {
        let v = success_json(&[
            "plan",
            "--payload",
            p,
            "--payload-yaw",
            yaw,
            "--move",
            moved,
            "--json",
        ]);
        let speed_up = v["limits"]["speed_up"].as_f64().unwrap();
        assert!(speed_up > 0.3 && speed_up < 1.0, "{speed_up}");
    }
    // the stability command agrees: off the axis by more than
    // KNOWN_AXIS_TOLERANCE is refused, within it is the axis's limit
    refused(
        &["stability", "--payload", p, "--direction", "1,1.1e-6"],
        2,
        &["direction"],
    );
    let along = success_json(&["stability", "--payload", p, "--json"]);
    let near = success_json(&[
        "stability",
        "--payload",
        p,
        "--direction",
        "1,0.9e-6",
        "--json",
    ]);
    for side in ["speed_up", "braking"] {
        let (a, b) = (
            along["limits"][side].as_f64().unwrap(),
            near["limits"][side].as_f64().unwrap(),
        );
        // the limit across the edge: divided by cos(0.9e-6) = 1 - 4e-13
        assert!((a - b).abs() <= 1e-12 * a, "{side}: {a} {b}");
    }
}

#[test]
fn sliding_is_judged_with_a_friction_coefficient_and_said_when_not() {
    // 3. the plywood block has no friction: sliding is not judged, and the
    // summary says so in both forms
    let v = success_json(&["plan", "--json"]);
    let judged = &v["verification"]["judged"];
    assert_eq!(judged["sliding"], false);
    assert!(judged["not_judged"][0]
        .as_str()
        .unwrap()
        .contains("--friction"));
    let out = waiter(&["plan"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("NOT sliding"), "{text}");
    // --friction: judged, and the plan slows to keep it within the margin
    let v = success_json(&["plan", "--friction", "0.3", "--json"]);
    assert_eq!(v["verification"]["judged"]["sliding"], true);
    let sliding = v["verification"]["balance"]["max_sliding_usage"]
        .as_f64()
        .unwrap();
    assert!(sliding > 0.0 && sliding <= 0.7 * 1.01, "{sliding}");
    // mu = 0.03 caps the acceleration at 0.7 * 0.03 * g = 0.206 m/s^2
    let v = success_json(&["plan", "--friction", "0.03", "--json"]);
    let limit = 0.7 * 0.03 * waiter_stability::PAPER_GRAVITY;
    assert!((v["limits"]["speed_up"].as_f64().unwrap() - limit).abs() < 1e-12);
    assert!((v["limits"]["braking"].as_f64().unwrap() - limit).abs() < 1e-12);
    // the override beats the payload's own (tall glass: 0.5)
    let glass = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/payloads/tall-glass.json"
    );
    let v = success_json(&["plan", "--payload", glass, "--friction", "0.03", "--json"]);
    assert!((v["limits"]["speed_up"].as_f64().unwrap() - limit).abs() < 1e-12);
    for bad in ["-0.1", "NaN", "inf", "1e300"] {
        refused(&["plan", "--friction", bad], 2, &["--friction"]);
    }
}

/// Run with a deadline; the output, or a panic naming the command.
fn within(args: &[&str], seconds: u64) -> std::process::Output {
    let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
    run_with_deadline(&args, Duration::from_secs(seconds))
        .unwrap_or_else(|| panic!("{args:?} still running after {seconds} s"))
}

#[test]
fn huge_payloads_and_tiny_tilt_caps_answer_at_once() {
    // 4. a 1e200 m box recursed for ever in the projected area
    for size in ["1e200", "1e160", "1e300"] {
        let path = temp(&format!("huge-{size}.json"));
        std::fs::write(
            &path,
            format!(r#"{{"name": "huge", "parts": [{{"box": {{"size": [{size}, {size}, 0.1]}}, "mass": 1, "position": [0, 0, 0.05]}}]}}"#),
        )
        .unwrap();
        let p = path.to_str().unwrap();
        for command in ["stability", "plan"] {
            let out = within(&[command, "--payload", p], 2);
            assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
            assert!(
                stderr(&out).contains("parts[0].box.size[0] is 1e"),
                "{}",
                stderr(&out)
            );
        }
    }
    // a tilt cap that allows no useful acceleration: the level plan, said
    for cap in ["1e-6", "0.001"] {
        let out = within(
            &[
                "plan",
                "--tilt",
                "--velocity",
                "1",
                "--jerk",
                "30",
                "--max-tilt",
                cap,
                "--json",
            ],
            2,
        );
        assert!(out.status.success(), "{}", stderr(&out));
        let v = json(&out);
        assert_eq!(v["tilt"]["declined"], "the level tray is faster");
        let level = v["tilt"]["level_duration"].as_f64().unwrap();
        assert!(v["tilt"]["tilted_duration"].as_f64().unwrap() > level);
        assert!(v["verification"]["max_tray_tilt_rad"].as_f64().unwrap() < 1e-3);
    }
}

fn read(path: &std::path::Path) -> String {
    std::fs::read_to_string(path).unwrap()
}

#[test]
fn output_goes_through_links_to_fifos_devices_and_standard_output() {
    // 5. --out onto a symlink replaced the link by a regular file
    let target = temp("target.csv");
    let link = temp("link.csv");
    std::fs::write(&target, "old").unwrap();
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let out = waiter(&["plan", "--out", link.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    let written = read(&target);
    assert!(
        written.starts_with("t,q1,"),
        "{}",
        &written[..20.min(written.len())]
    );
    // a relative link through a chain of two
    let second = temp("second.csv");
    let _ = std::fs::remove_file(&second);
    std::os::unix::fs::symlink("link.csv", &second).unwrap();
    std::fs::write(&target, "old").unwrap();
    assert!(waiter(&["plan", "--out", second.to_str().unwrap()])
        .status
        .success());
    assert_eq!(read(&target), written);
    // a FIFO: the reader gets the whole stream
    let fifo = temp("stream.fifo");
    let _ = std::fs::remove_file(&fifo);
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    assert!(waiter(&["plan", "--out", fifo.to_str().unwrap()])
        .status
        .success());
    assert_eq!(reader.join().unwrap(), written);
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    // a device is written, never replaced: /dev/full fails with exit 1
    let out = waiter(&["plan", "--out", "/dev/full"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("/dev/full"));
    assert!(std::fs::metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
    assert!(waiter(&["plan", "--out", "/dev/null"]).status.success());
    assert!(std::fs::metadata("/dev/null")
        .unwrap()
        .file_type()
        .is_char_device());
    // `-`: the stream on standard output, the summary on standard error
    let out = waiter(&["plan", "--out", "-"]);
    assert!(out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stdout), written);
    assert!(stderr(&out).contains("stream      standard output"));
    let out = waiter(&["plan", "--out", "-", "--json"]);
    assert_eq!(String::from_utf8_lossy(&out.stdout), written);
    let summary: serde_json::Value = serde_json::from_slice(&out.stderr).unwrap();
    assert_eq!(summary["ticks"], 2024);
    // a directory is refused, naming it
    let dir = std::env::temp_dir();
    let out = waiter(&["plan", "--out", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
}

use std::os::unix::fs::FileTypeExt;

#[test]
fn the_jerk_norm_is_the_streams_and_rest_has_no_jerk() {
    // 6. a right-angle zigzag reported 2 sqrt2 J: segments that had ended
    // (or not begun) added their last (first) jerk
    let v = success_json(&[
        "plan",
        "--via",
        "0.05,0.05",
        "--via",
        "0,0.1",
        "--via",
        "0.05,0.15",
        "--move",
        "0,0.2",
        "--velocity",
        "1",
        "--jerk",
        "30",
        "--json",
    ]);
    let norm = v["path"]["max_jerk_norm"].as_f64().unwrap();
    // two perpendicular segments overlap, each within J: at most sqrt2 J
    assert!(norm <= 30.0 * 2f64.sqrt() * (1.0 + 1e-12), "{norm}");
    assert!(norm > 30.0, "{norm}");
    // a straight move: exactly J
    let v = success_json(&["plan", "--json"]);
    assert!((v["path"]["max_jerk_norm"].as_f64().unwrap() - 9.0).abs() < 1e-9);
    // 9. the samples at rest show no top derivative
    let samples = temp("samples.csv");
    let out = waiter(&[
        "profile",
        "--distance",
        "0.4",
        "--velocity",
        "0.3",
        "--accel",
        "0.6",
        "--decel",
        "0.4",
        "--jerk",
        "9",
        "--samples",
        samples.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let text = read(&samples);
    let last = text.lines().last().unwrap();
    let values: Vec<f64> = last.split(',').map(|x| x.parse().unwrap()).collect();
    assert_eq!(&values[2..], &[0.0, 0.0, 0.0], "{last}");
    assert!((values[1] - 0.4).abs() < 1e-12);
}

#[test]
fn invalid_input_is_exit_2_with_short_numbers_naming_the_option() {
    // 7. these were exit 3 (or planned the default move)
    refused(
        &["plan", "--payload-yaw=1e300"],
        2,
        &["--payload-yaw is 1e300"],
    );
    refused(
        &["plan", "--start", "0,-0.785,0,-0.0698,0,1.57,0.785"],
        2,
        &["--start is q4 = -0.0698", "joint 4"],
    );
    refused(
        &["plan", "--method", "optimize", "--effort-weight", "1e300"],
        2,
        &["--effort-weight", "1e300"],
    );
    let task = temp("empty-points.json");
    std::fs::write(&task, r#"{"points": []}"#).unwrap();
    refused(&["plan", "--task", task.to_str().unwrap()], 2, &["points"]);
    // 8. short numbers, each message naming its option
    for (args, text) in [
        (
            &["plan", "--blend=1e300"][..],
            "--blend is 1e300: must be in [0, 1e3] m",
        ),
        (&["plan", "--margin=1e300"][..], "--margin is 1e300"),
        (
            &["plan", "--velocity", "1e-300"][..],
            "--velocity is 1e-300",
        ),
        (
            &["plan", "--velocity", "5e-324"][..],
            "--velocity is 5e-324",
        ),
        (&["plan", "--max-start-tilt=5e-324"][..], "5e-324 rad"),
        (&["plan", "--jerk", "1e300"][..], "--jerk is 1e300"),
        (
            &[
                "profile",
                "--order",
                "8",
                "--distance",
                "1",
                "--velocity",
                "1",
                "--accel",
                "1",
                "--decel",
                "1",
                "--jerk",
                "1",
            ][..],
            "--order is 8",
        ),
        (
            &[
                "plan",
                "--tilt",
                "--urdf",
                URDF,
                "--base",
                "panda_link0",
                "--tip",
                "tray",
                "--start",
                READY,
            ][..],
            "--limits",
        ),
    ] {
        let out = waiter(args);
        let message = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {message}");
        assert!(message.contains(text), "{args:?}: {message}");
        assert!(message.len() < 400, "{args:?}: {message}");
        // no run of 20 digits (a number printed in full)
        let longest = message
            .split(|c: char| !c.is_ascii_digit())
            .map(str::len)
            .max()
            .unwrap_or(0);
        assert!(longest < 20, "{args:?}: {message}");
    }
    // track: the JSON field is named, with the count it takes
    let (answers, _) = track(&format!(
        "{{\"t\": 0, \"q\": [{READY}], \"target\": [0]}}\n"
    ));
    let answer = &answers[0];
    let error = answer["error"].as_str().unwrap();
    assert!(
        error.contains("target") && error.contains("2 or 3 numbers"),
        "{error}"
    );
}

#[test]
fn every_payload_field_survives_absurd_values() {
    // The extremes test for the payload file: each number of each field of
    // a trials + parts payload, a cylinder, and a one-axis payload, set to
    // each absurd value, for `stability` and `plan`: exit 0-3 within 5 s,
    // never a panic, no file on a refusal. (JSON holds no NaN or inf: 1e999
    // is refused by the parser, named.)
    const ABSURD: [&str; 7] = ["0", "-0", "5e-324", "1e-300", "1e300", "-1e300", "1e999"];
    let templates = [
        r#"{"name": "b", "friction": F0, "tipping_trials": {"backward": [F1], "forward": [F2]}, "parts": [{"box": {"size": [F3, F4, F5]}, "mass": F6, "position": [F7, F8, F9]}]}"#,
        r#"{"name": "c", "parts": [{"cylinder": {"radius": F0, "height": F1}, "mass": F2, "position": [F3, F4, F5]}]}"#,
        r#"{"name": "t", "footprint_length": F0, "tipping_trials": {"backward": [F1], "forward": [F2]}}"#,
    ];
    let valid = [
        [
            "0.4", "0.09", "0.06", "0.012", "0.051", "0.096", "0.043", "0", "0", "0.048",
        ],
        ["0.03", "0.15", "0.25", "0", "0", "0.075", "", "", "", ""],
        ["0.012", "0.09", "0.06", "", "", "", "", "", "", ""],
    ];
    let mut runs = 0;
    let mut failures = Vec::new();
    for (template, base) in templates.iter().zip(&valid) {
        let fields = base.iter().filter(|v| !v.is_empty()).count();
        for field in 0..fields {
            for value in ABSURD {
                let mut text = template.to_string();
                for (k, v) in base.iter().enumerate().take(fields) {
                    let v = if k == field { value } else { v };
                    text = text.replace(&format!("F{k}"), v);
                }
                let path = temp(&format!("absurd-{runs}.json"));
                std::fs::write(&path, &text).unwrap();
                let out_file = temp(&format!("absurd-{runs}.csv"));
                for args in [
                    vec!["stability", "--payload", path.to_str().unwrap()],
                    vec![
                        "plan",
                        "--payload",
                        path.to_str().unwrap(),
                        "--out",
                        out_file.to_str().unwrap(),
                    ],
                ] {
                    runs += 1;
                    let out = within(&args, 5);
                    let code = out.status.code();
                    let message = stderr(&out);
                    if !matches!(code, Some(0..=3)) || message.contains("panicked") {
                        failures.push(format!("{text} {args:?}: {code:?} {message}"));
                    } else if code != Some(0) && out_file.exists() {
                        failures.push(format!("{text}: exit {code:?} left a file"));
                    }
                    let _ = std::fs::remove_file(&out_file);
                }
            }
        }
    }
    eprintln!("{runs} runs");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_findings_of_a_new_users_trial_are_fixed() {
    // a summary that cannot be written is a failure, not exit 0
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_waiter"))
        .args(["plan", "--json"])
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("standard output"));
    // --start of the wrong length, named
    refused(
        &["plan", "--start", "0,0,0,0,0,0"],
        2,
        &["--start is 6 numbers", "7 joints"],
    );
    refused(
        &["plan", "--start", "0,-0.785,0,-2.356,0,1.571,NaN"],
        2,
        &["--start is q7 = NaN"],
    );
    // absurdly small caps are refused, naming the option
    refused(
        &["plan", "--tilt", "--max-tilt=5e-324"],
        2,
        &["--max-tilt is 5e-324"],
    );
    refused(
        &["plan", "--tilt", "--snap=5e-324"],
        2,
        &["--snap is 5e-324"],
    );
    refused(&["plan", "--margin=5e-324"], 2, &["--margin is 5e-324"]);
    refused(&["plan", "--friction=0"], 2, &["--friction is 0"]);
    refused(&["plan", "--friction=5e-324"], 2, &["--friction is 5e-324"]);
    // stability names the direction and the payload
    let payload = one_axis_payload();
    let p = payload.to_str().unwrap();
    refused(
        &["stability", "--payload", p, "--direction", "0,1"],
        2,
        &["--direction", "one-axis"],
    );
    // a tilted plan off the one-axis payload's axis names it too
    refused(
        &["plan", "--tilt", "--payload", p, "--payload-yaw", "1.5708"],
        2,
        &["one-axis", "degrees off that axis"],
    );
    // ik: a seed outside the joint limits and a huge rpy are invalid
    refused(
        &[
            "ik",
            "--position",
            "0.35,0.1,0.5",
            "--seed",
            "5,5,5,5,5,5,5",
        ],
        2,
        &["--seed is q1 = 5"],
    );
    refused(
        &["ik", "--position", "0.35,0.1,0.5", "--rpy", "1e300,0,0"],
        2,
        &["--rpy is 1e300"],
    );
    // profile: the top-layer cap once, each layer once
    let profile = [
        "profile",
        "--distance",
        "0.4",
        "--velocity",
        "0.3",
        "--accel",
        "1",
        "--decel",
        "1",
        "--jerk",
        "9",
    ];
    let mut args = profile.to_vec();
    args.extend(["--top", "5"]);
    refused(&args, 2, &["--jerk", "not both"]);
    let mut args = profile.to_vec();
    args.extend(["--layer", "2=1,1"]);
    refused(&args, 2, &["--layer", "twice"]);
    // a limits file: a joint twice, or a limit that turns the check off
    let panda = std::fs::read_to_string(LIMITS).unwrap();
    for (name, text, expected) in [
        (
            "dup.json",
            panda.replacen(
                r#"{"name": "panda_joint1", "acceleration": 15, "jerk": 7500},"#,
                r#"{"name": "panda_joint1", "acceleration": 15, "jerk": 7500}, {"name": "panda_joint1", "acceleration": 1, "jerk": 1},"#,
                1,
            ),
            "two entries",
        ),
        (
            "huge.json",
            panda.replacen(r#""acceleration": 15,"#, r#""acceleration": 1e300,"#, 1),
            "1e300",
        ),
    ] {
        assert_ne!(text, panda);
        let path = temp(name);
        std::fs::write(&path, text).unwrap();
        refused(
            &[
                "plan", "--urdf", URDF, "--base", "panda_link0", "--tip", "tray", "--limits",
                path.to_str().unwrap(), "--start", READY,
            ],
            2,
            &[expected],
        );
    }
    // a file replaced through a link keeps its permissions
    use std::os::unix::fs::PermissionsExt;
    let target = temp("mode.csv");
    std::fs::write(&target, "old").unwrap();
    std::fs::set_permissions(&target, std::fs::Permissions::from_mode(0o640)).unwrap();
    assert!(waiter(&["plan", "--out", target.to_str().unwrap()])
        .status
        .success());
    let mode = std::fs::metadata(&target).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o640);
}

#[test]
fn the_tilting_search_answers_within_its_budget() {
    // a snap cap of 1e-6 m/s^4 made every candidate minutes long (16 s);
    // a round payload on a two-segment path ran past 30 s
    let flute = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/payloads/flute.json"
    );
    for args in [
        vec!["plan", "--tilt", "--snap", "1e-6", "--json"],
        vec![
            "plan",
            "--tilt",
            "--payload",
            flute,
            "--via",
            "0,0.2",
            "--move",
            "0,0.4",
            "--json",
        ],
    ] {
        let out = within(&args, 30);
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        let v = json(&out);
        let tilt = &v["tilt"];
        assert!(
            tilt["search_ticks"].as_u64().unwrap() <= waiter::tilt::TILT_SEARCH_TICKS as u64,
            "{tilt}"
        );
        // the level plan, faster than what the search found
        assert_eq!(tilt["declined"], "the level tray is faster", "{tilt}");
    }
}

/// `waiter stability --tray`: every object, the tightest, the binding one;
/// a tray with `--payload` is refused.
#[test]
fn stability_judges_every_object_of_a_tray() {
    let tray = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/trays/two-glasses-and-block.json"
    );
    let out = within(&["stability", "--tray", tray, "--json"], 30);
    assert!(out.status.success(), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["objects"].as_array().unwrap().len(), 3);
    assert_eq!(v["binding"]["speed_up"], "block");
    let tightest = v["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["limits"]["speed_up"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(v["limits"]["speed_up"].as_f64().unwrap(), tightest);
    let out = within(&["stability", "--tray", tray, "--direction", "0,1"], 30);
    assert!(String::from_utf8_lossy(&out.stdout).contains("(flute)"));
    refused(
        &["stability", "--tray", tray, "--payload", tray],
        2,
        &["--payload"],
    );
}
