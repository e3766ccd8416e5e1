//! The holes a new user found (issue 12): unsafe plans that printed
//! "Stable", options that refused a leading minus, absurd magnitudes that
//! hung or aborted, and exit statuses that said "invalid input" for an I/O
//! failure. Each case here failed before the fix.

use std::time::{Duration, Instant};

mod common;
use common::{json, run, run_with_deadline, success_json, temp, waiter};

#[test]
fn a_micro_radian_payload_yaw_keeps_the_measured_limits() {
    let level = success_json(&["plan", "--json"]);
    let yawed = success_json(&["plan", "--json", "--payload-yaw", "0.000001"]);
    for side in ["speed_up", "braking"] {
        let a = level["limits"][side].as_f64().unwrap();
        let b = yawed["limits"][side].as_f64().unwrap();
        assert!((a - b).abs() <= 1e-5 * a, "{side}: {a} vs {b}");
    }
    // 0.392, the trials' braking limit at the default margin, not 0.858.
    assert!((yawed["limits"]["braking"].as_f64().unwrap() - 0.3922).abs() < 1e-3);
    // `stability` agrees with `plan` in the same direction.
    let s = json(&waiter(&[
        "stability",
        "--json",
        "--direction",
        &format!("{},{}", 1e-6f64.cos(), -1e-6f64.sin()),
    ]));
    assert_eq!(s["limits"]["braking"], yawed["limits"]["braking"]);
    assert_eq!(s["limits"]["speed_up"], yawed["limits"]["speed_up"]);
}

#[test]
fn a_sliding_payload_is_refused_with_exit_3_and_no_file() {
    let slippery = temp("slippery.json");
    std::fs::write(
        &slippery,
        r#"{"name": "slippery", "friction": 0.05, "parts": [
            {"box": {"size": [0.1, 0.1, 0.05]}, "mass": 0.2, "position": [0, 0, 0.025]}]}"#,
    )
    .unwrap();
    let out_file = temp("slides.csv");
    let out = run(&format!(
        "plan --json --payload {} --accel 0.8 --decel 0.8 --out {}",
        slippery.display(),
        out_file.display()
    ));
    assert_eq!(out.status.code(), Some(3));
    let v = json(&out);
    assert_eq!(v["check"]["name"], "payload slides", "{v}");
    assert!(!out_file.exists());
    // Within its limits the same payload plans, and sliding is reported.
    let ok = json(&run(&format!(
        "plan --json --payload {}",
        slippery.display()
    )));
    let sliding = ok["verification"]["balance"]["max_sliding_usage"]
        .as_f64()
        .unwrap();
    assert!(sliding > 0.6 && sliding <= 0.7 * 1.01, "{sliding}");
}

#[test]
fn a_tray_off_level_at_the_start_is_refused_naming_the_tilt() {
    let out = run("plan --json --start 0,-0.785398,0,-2.356194,0,2.5,0.785398");
    assert_eq!(out.status.code(), Some(2));
    let message = json(&out)["error"].as_str().unwrap().to_string();
    assert!(
        message.contains("53.") && message.contains("degrees"),
        "{message}"
    );
    // Asking for that tilt lets the balance check judge it: the block tips.
    let out =
        run("plan --json --start 0,-0.785398,0,-2.356194,0,2.5,0.785398 --max-start-tilt 1.0");
    assert_eq!(out.status.code(), Some(3));
    assert_eq!(json(&out)["check"]["name"], "payload tips over");
}

#[test]
fn the_default_plan_reports_the_balance_at_the_margin() {
    let v = json(&waiter(&["plan", "--json"]));
    let b = &v["verification"]["balance"];
    let tipping = b["max_tipping_usage"].as_f64().unwrap();
    // Planned at 0.7 of the static limits; the realised motion within 1%.
    assert!(tipping > 0.69 && tipping <= 0.707, "{tipping}");
    assert!(b["max_sliding_usage"].is_null());
    let normal = b["min_normal_load"].as_f64().unwrap();
    assert!((normal - 9.81).abs() < 0.05, "{normal}");
}

#[test]
fn braking_beyond_the_margin_tips_the_payload() {
    let out = waiter(&["plan", "--json", "--decel", "1.2"]);
    assert_eq!(out.status.code(), Some(3));
    let v = json(&out);
    assert_eq!(v["check"]["name"], "payload tips over");
    // Reported at the first tick past the margin (0.7 x 1.01).
    let (value, limit) = (
        v["check"]["value"].as_f64().unwrap(),
        v["check"]["limit"].as_f64().unwrap(),
    );
    assert!(
        value > limit && (limit - 0.707).abs() < 1e-12,
        "{value} {limit}"
    );
    // Within the static limits, with the margin raised to 1, the paper's
    // Table V caps (0.7 / 0.4) plan and verify.
    let ok = waiter(&[
        "plan", "--json", "--accel", "0.7", "--decel", "0.4", "--margin", "1",
    ]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stdout)
    );
}

#[test]
fn list_options_take_a_leading_minus() {
    let fk = run("fk --json --q -0.3,-0.785398,0,-2.356194,0,1.570796,0.785398");
    assert!(
        fk.status.success(),
        "{}",
        String::from_utf8_lossy(&fk.stderr)
    );
    let s = waiter(&["stability", "--json", "--direction", "-1,0"]);
    assert!(s.status.success(), "{}", String::from_utf8_lossy(&s.stderr));
    // Along -x the speed-up and braking limits swap.
    let back = json(&s);
    let ahead = json(&waiter(&["stability", "--json"]));
    assert_eq!(back["limits"]["speed_up"], ahead["limits"]["braking"]);
    let ik = run("ik --json --position 0.35,-0.1,0.5 --rpy -3.1,0,0");
    assert_ne!(
        ik.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&ik.stderr)
    );
    assert!(!String::from_utf8_lossy(&ik.stderr).contains("unexpected argument"));
    let v = success_json(&["plan", "--json", "--move", "-0.2,0.1"]);
    assert!(v["duration"].as_f64().unwrap() > 1.0);
}

#[test]
fn unreachable_targets_are_refused_naming_the_reach() {
    // An absurd magnitude is invalid input (2); a path point beyond the
    // arm's reach is infeasible (3), naming the segment and the reach; an
    // IK target beyond it is invalid input.
    for (args, code, what) in [
        (
            &["plan", "--json", "--move", "1e300,0"][..],
            2,
            "within 1 km",
        ),
        (
            &["plan", "--json", "--move", "2,0"][..],
            3,
            "segment 1 cannot be reached",
        ),
        (
            &["ik", "--json", "--position", "1e300,0,0.5"][..],
            2,
            "out of reach",
        ),
    ] {
        let out = waiter(args);
        assert_eq!(out.status.code(), Some(code), "{args:?}");
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(text.contains(what), "{text}");
        if code != 2 || args[0] == "ik" {
            assert!(text.contains("reaches at most"), "{text}");
        }
    }
}

#[test]
fn a_failed_write_exits_1_naming_the_target_file() {
    let target = "/nonexistent-waiter-dir/stream.csv";
    let out = waiter(&["plan", "--out", target]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(target), "{stderr}");
    assert!(!stderr.contains(".tmp"), "{stderr}");
}

#[test]
fn profile_magnitudes_are_capped_with_exit_2() {
    let samples = temp("huge.csv");
    let base = "profile --velocity 0.3 --accel 0.7 --decel 0.4 --jerk 9 --samples";
    for extra in [
        "--distance 1e300",
        "--distance 1e9",
        "--distance 0.4 --rate 1e12",
    ] {
        let start = Instant::now();
        let out = run(&format!("{base} {} {extra}", samples.display()));
        assert!(start.elapsed() < Duration::from_secs(5), "{extra}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra}: {stderr}");
        assert!(!samples.exists(), "{extra}");
    }
    let out = run("profile --distance 0.4 --velocity 1e-300 --accel 0.7 --decel 0.4 --jerk 9");
    assert_eq!(out.status.code(), Some(2));
    // The order-4 message names the option and the order.
    let out = run("profile --order 4 --distance 0.4 --velocity 0.3 --accel 0.7");
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--accel is 0.7") && stderr.contains("the order is 4"),
        "{stderr}"
    );
}

#[test]
fn every_numeric_option_survives_extreme_values() {
    const EXTREMES: [&str; 9] = [
        "0", "-0", "1e-300", "5e-324", "1e300", "-1e300", "NaN", "inf", "-inf",
    ];
    // (subcommand and base arguments, the numeric options, how many
    // numbers each takes). Each option gets each extreme in turn (in every
    // position of a list), the others keep their base values.
    let profile = "profile --distance 0.4 --velocity 0.3 --accel 0.7 --decel 0.4 --jerk 9";
    let cases: Vec<(&str, Vec<(&str, usize)>)> = vec![
        (
            profile,
            vec![
                ("--distance", 1),
                ("--velocity", 1),
                ("--accel", 1),
                ("--decel", 1),
                ("--jerk", 1),
                ("--rate", 1),
            ],
        ),
        (
            "profile --order 4 --distance 0.4 --velocity 0.3 --layer 2=0.7,0.4 --layer 3=9,9 --top 200",
            vec![("--top", 1)],
        ),
        (
            "profile --method optimize --distance 0.4 --velocity 0.3 --accel 0.7 --decel 0.4 --jerk 9",
            vec![("--effort-weight", 1)],
        ),
        (
            "stability",
            vec![("--direction", 2), ("--margin", 1)],
        ),
        ("fk --q 0,-0.785398,0,-2.356194,0,1.570796,0.785398", vec![("--q", 7)]),
        ("ik --position 0.35,0.1,0.5", vec![("--position", 3), ("--rpy", 3), ("--seed", 7)]),
        (
            "plan",
            vec![
                ("--payload-yaw", 1),
                ("--max-start-tilt", 1),
                ("--move", 2),
                ("--velocity", 1),
                ("--jerk", 1),
                ("--accel", 1),
                ("--decel", 1),
                ("--margin", 1),
                ("--start", 7),
                ("--friction", 1),
                ("--blend", 1),
            ],
        ),
        ("plan --method optimize", vec![("--effort-weight", 1)]),
        (
            "plan --via 0.1,0.1 --move 0.1,0.25",
            vec![("--blend", 1), ("--friction", 1)],
        ),
        (
            "simulate --push-at 1 --push 0.02",
            vec![
                ("--lag", 1),
                ("--push-at", 1),
                ("--push", 1),
                ("--settle", 1),
                ("--stop-at", 1),
            ],
        ),
        ("simulate --retarget-at 1 --to 0,0.3", vec![("--to", 2)]),
        (
            // (the snap and crackle capped, so each valid case is a short
            // search)
            "plan --tilt --snap 100 --crackle 1e5 --compensation 1",
            vec![
                ("--max-tilt", 1),
                ("--snap", 1),
                ("--crackle", 1),
                ("--compensation", 1),
            ],
        ),
    ];
    let base_list = |option: &str, n: usize| -> Vec<&'static str> {
        match option {
            "--direction" => vec!["1", "0"],
            "--move" => vec!["0", "0.4"],
            "--to" => vec!["0", "0.3"],
            "--position" => vec!["0.35", "0.1", "0.5"],
            "--rpy" => vec!["3.14159", "0", "0"],
            "--q" | "--start" | "--seed" => {
                vec![
                    "0",
                    "-0.785398",
                    "0",
                    "-2.356194",
                    "0",
                    "1.570796",
                    "0.785398",
                ]
            }
            _ => vec!["1"; n],
        }
    };
    let mut runs = Vec::new();
    for (base, options) in &cases {
        for &(option, n) in options {
            for position in 0..n {
                for extreme in EXTREMES {
                    let mut values = base_list(option, n);
                    values[position] = extreme;
                    let file = temp(&format!("extreme-{}.out", runs.len()));
                    let mut args: Vec<String> = base.split(' ').map(String::from).collect();
                    // Drop the base value of the option under test.
                    if let Some(i) = args.iter().position(|a| a == option) {
                        args.drain(i..i + 2);
                    }
                    args.push(option.to_string());
                    args.push(values.join(","));
                    match args[0].as_str() {
                        "profile" => args.extend(["--samples".into(), file.display().to_string()]),
                        "plan" => args.extend(["--out".into(), file.display().to_string()]),
                        _ => {}
                    }
                    runs.push((args, file));
                }
            }
        }
    }
    // Two at a time (the CI machine has two cores).
    let failures: Vec<String> = std::thread::scope(|scope| {
        let chunks: Vec<_> = runs.chunks(runs.len().div_ceil(2)).collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                scope.spawn(move || {
                    let mut failures = Vec::new();
                    for (args, file) in chunk {
                        match run_with_deadline(args, Duration::from_secs(5)) {
                            None => failures.push(format!("{args:?}: still running after 5 s")),
                            Some(out) => {
                                let code = out.status.code();
                                let stderr = String::from_utf8_lossy(&out.stderr);
                                if !matches!(code, Some(0..=3)) || stderr.contains("panicked") {
                                    failures.push(format!("{args:?}: exit {code:?}: {stderr}"));
                                } else if code != Some(0) && file.exists() {
                                    failures.push(format!("{args:?}: exit {code:?} left a file"));
                                }
                                let _ = std::fs::remove_file(file);
                            }
                        }
                    }
                    failures
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    eprintln!("{} runs", runs.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn an_order_2_profile_plans_and_verifies() {
    // Its acceleration starts at the cap: the reference waits for the rest
    // command (tick 0) instead of running ahead of the robot.
    let v = success_json(&["plan", "--json", "--order", "2"]);
    assert_eq!(v["profile"]["order"], 2);
    let error = v["verification"]["max_position_error_m"].as_f64().unwrap();
    assert!(error < 1e-6, "{error}");
    let tipping = v["verification"]["balance"]["max_tipping_usage"]
        .as_f64()
        .unwrap();
    assert!(tipping <= 0.707, "{tipping}");
    // Every order the planner offers, 2..=7, plans the default move.
    for order in 3..=7 {
        let v = success_json(&["plan", "--json", "--order", &order.to_string()]);
        assert_eq!(v["profile"]["order"], order);
    }
}
