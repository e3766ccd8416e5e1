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
    // and for good (a tray that comes back and leaves again settles later)
    let settled = f(&closed["settled_within_1mm_after_s"]);
    assert!(
        settled >= f(&closed["back_within_1mm_after_s"]) && settled <= 0.2,
        "{closed}"
    );
    assert!(open["settled_within_1mm_after_s"].is_null());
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
        (vec!["--stop-at", "inf"], "--stop-at is inf"),
        (vec!["--out", "x.csv"], "--out is given"),
        (vec!["--format", "jsonl"], "--format is given"),
        (
            vec!["--retarget-at", "99", "--to", "0,0.3"],
            "--retarget-at is 99",
        ),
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
    input.push_str("{\"t\": 1, \"q\": \"abc\"}\n");
    // a repeated field (serde_json keeps the last one) is refused too
    input.push_str("{\"t\": 1, \"t\": 2, \"q\": [0,0,0,0,0,0,0]}\n");
    // after the end, at the end pose: done
    let (t_end, q_end, _) = rows.last().unwrap();
    input.push_str(&serde_json::json!({"t": t_end + 0.1, "q": q_end}).to_string());
    input.push('\n');
    let (answers, code) = track(&input);
    assert_eq!(code, 0);
    assert_eq!(answers.len(), rows.len() + 8);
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
        (
            rows.len() + 5,
            "q must be an array of joint positions (rad), got \"abc\"",
        ),
        (rows.len() + 6, "field \"t\" given twice"),
    ] {
        let e = answers[k]["error"].as_str().unwrap_or_default();
        assert!(e.contains(text), "{k}: {}", answers[k]);
    }
    // the line numbers count the blank one
    assert_eq!(answers[rows.len() + 1]["line"], rows.len() as u64 + 3);
    assert_eq!(answers.last().unwrap()["done"], true);
}

/// `track` refuses `waiter plan`'s output options (it writes no file and
/// answers on standard output), and says so when its input ends while the
/// arm moves.
#[test]
fn track_refuses_output_options_and_warns_when_input_ends_mid_motion() {
    for flag in [
        vec!["--out", "x.csv"],
        vec!["--json"],
        vec!["--format", "jsonl"],
    ] {
        let mut args = vec!["track"];
        args.extend(&flag);
        let out = waiter(&args);
        assert_eq!(out.status.code(), Some(2), "{flag:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("is given"),
            "{flag:?}"
        );
    }
    let rows = planned_rows();
    let input: String = rows
        .iter()
        .take(900)
        .map(|(t, q, _)| serde_json::json!({"t": t, "q": q}).to_string() + "\n")
        .collect();
    use std::io::Write;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_waiter"))
        .arg("track")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("ended while the last command was moving"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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

/// `waiter track` driven line by line by an ideal velocity-controlled arm
/// (each answer's `dq` integrated over the period): what a bridge does.
struct Bridge {
    child: std::process::Child,
    /// (`None` once closed)
    input: Option<std::process::ChildStdin>,
    output: std::io::BufReader<std::process::ChildStdout>,
}

impl Bridge {
    fn new() -> Self {
        use std::process::{Command, Stdio};
        let mut child = Command::new(env!("CARGO_BIN_EXE_waiter"))
            .arg("track")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let input = Some(child.stdin.take().unwrap());
        let output = std::io::BufReader::new(child.stdout.take().unwrap());
        Self {
            child,
            input,
            output,
        }
    }

    fn send(&mut self, line: &str) -> Value {
        use std::io::{BufRead, Write};
        let input = self.input.as_mut().unwrap();
        writeln!(input, "{line}").unwrap();
        input.flush().unwrap();
        let mut answer = String::new();
        self.output.read_line(&mut answer).unwrap();
        serde_json::from_str(&answer).unwrap()
    }
}

impl Bridge {
    /// End the input; what `track` said on standard error, and whether it
    /// exited 0.
    fn finish(&mut self) -> (String, bool) {
        use std::io::Read;
        self.input = None;
        let mut stderr = String::new();
        self.child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut stderr)
            .unwrap();
        (stderr, self.child.wait().unwrap().success())
    }
}

impl Drop for Bridge {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn dq_of(answer: &Value) -> Vec<f64> {
    let dq: Vec<f64> = answer["dq"]
        .as_array()
        .unwrap_or_else(|| panic!("no dq: {answer}"))
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(dq.len(), 7, "{answer}");
    assert!(dq.iter().all(|v| v.is_finite()), "{answer}");
    dq
}

/// Every implausible line at full speed (t = 0.8 s) is answered with an
/// error and a `dq` a bridge can send: integrated by the arm, the tray
/// brakes to rest with the payload within 0.85 of its limits (the balance
/// condition on the tray's motion) and every joint within 95% of its
/// limits; an unreachable target is refused and the motion goes on to its
/// end.
#[test]
fn track_answers_implausible_lines_with_a_braking_command() {
    let robot = waiter::robot::Robot::panda().unwrap();
    let plan = waiter::plan::plan(
        &robot,
        &waiter::plan::PlanRequest::paper_default().unwrap(),
        &waiter::plan::PlanSettings::default(),
    )
    .unwrap();
    let chain = robot.working_chain();
    let dt = plan.period;
    type Line = Box<dyn Fn(f64, &[f64]) -> String>;
    let bad_lines: [(&str, Line); 8] = [
        (
            "t behind",
            Box::new(|t, q| serde_json::json!({"t": t - 0.3, "q": q}).to_string()),
        ),
        (
            "t ahead",
            Box::new(|t, q| serde_json::json!({"t": t + 1.0, "q": q}).to_string()),
        ),
        (
            "q outside",
            Box::new(|t, q| {
                let mut q = q.to_vec();
                q[3] = 0.5; // joint 4's upper limit is -0.0698
                serde_json::json!({"t": t, "q": q}).to_string()
            }),
        ),
        (
            "q 1e300",
            Box::new(|t, q| {
                let mut q = q.to_vec();
                q[0] = 1e300;
                serde_json::json!({"t": t, "q": q}).to_string()
            }),
        ),
        (
            "q jumps",
            Box::new(|t, q| {
                let mut q = q.to_vec();
                q[1] += 0.3;
                serde_json::json!({"t": t, "q": q}).to_string()
            }),
        ),
        (
            "not JSON",
            Box::new(|_, _| "{\"t\": 0.8, \"q\": [".to_string()),
        ),
        (
            "no q",
            Box::new(|t, _| serde_json::json!({"t": t}).to_string()),
        ),
        (
            "unreachable",
            Box::new(|t, q| serde_json::json!({"t": t, "q": q, "target": [0.0, 0.75]}).to_string()),
        ),
    ];
    let in_tray = plan.in_tray;
    for (name, bad) in &bad_lines {
        let mut bridge = Bridge::new();
        let mut q = plan.position(0).to_vec();
        let mut poses = Vec::new();
        let mut commands: Vec<Vec<f64>> = Vec::new();
        let mut answered_bad = None;
        let ticks = plan.ticks() + 1500;
        let mut t = 0.0;
        for k in 0..ticks {
            let line = if k == 800 {
                bad(t, &q)
            } else {
                serde_json::json!({"t": t, "q": q}).to_string()
            };
            let answer = bridge.send(&line);
            if k == 800 {
                assert!(answer["error"].is_string(), "{name}: {answer}");
                answered_bad = Some(answer.clone());
            } else {
                assert!(answer["error"].is_null(), "{name} at tick {k}: {answer}");
            }
            let dq = dq_of(&answer);
            let frame = chain.tip_frame(&q).unwrap();
            poses.push((frame.translation, frame.rotation));
            q.iter_mut().zip(&dq).for_each(|(q, v)| *q += v * dt);
            commands.push(dq);
            t += dt;
        }
        let answer = answered_bad.unwrap();
        // the payload under the tray's motion
        let (positions, rotations): (Vec<_>, Vec<_>) = poses.into_iter().unzip();
        let mut worst = 0.0f64;
        waiter::verify::for_each_balance_state(
            &positions,
            &rotations,
            dt,
            &plan.balance,
            &in_tray,
            plan.balance.region().gravity(),
            |_, state| {
                assert!(state.contact_force[2] > 0.0);
                worst = worst.max(state.tipping_usage);
                Ok(())
            },
        )
        .unwrap();
        assert!(worst <= 0.85, "{name}: tipping usage {worst}");
        // the joints as the robot differentiates the commands
        let mut previous = (vec![0.0; 7], vec![0.0; 7]);
        for dq in &commands {
            for (i, joint) in chain.joints().iter().enumerate() {
                let a = (dq[i] - previous.0[i]) / dt;
                let j = (a - previous.1[i]) / dt;
                let l = joint.limits;
                assert!(dq[i].abs() <= 0.95 * l.velocity * (1.0 + 1e-9), "{name}");
                assert!(
                    a.abs() <= 0.95 * l.acceleration * (1.0 + 1e-9),
                    "{name}: joint {} acc {a}",
                    i + 1
                );
                assert!(
                    j.abs() <= 0.95 * l.jerk * (1.0 + 1e-9),
                    "{name}: joint {} jerk {j}",
                    i + 1
                );
                previous.0[i] = dq[i];
                previous.1[i] = a;
            }
        }
        let last = commands.last().unwrap();
        let moving = last.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(moving < 1e-6, "{name}: still moving {moving}");
        let end = positions.last().unwrap();
        let planned_end = plan.path.points().last().copied().unwrap();
        if *name == "unreachable" {
            // refused: the motion went on to the plan's end
            assert_eq!(answer["refused"], true, "{answer}");
            // (named as asked, from the start tray position)
            assert!(
                answer["error"]
                    .as_str()
                    .unwrap()
                    .starts_with("target [0, 0.75, 0] refused: "),
                "{answer}"
            );
            // the filter's verdict in full, as Python's status has it
            for key in ["joint_usage", "sliding_usage", "tipping_usage"] {
                assert!(answer["filter"].get(key).is_some(), "{answer}");
            }
            assert!(
                (end - planned_end).norm() < 1e-3,
                "{}",
                (end - planned_end).norm()
            );
        } else {
            // braked: at rest short of the plan's end
            assert_eq!(answer["braking"], true, "{name}: {answer}");
            assert!(
                (end - planned_end).norm() > 0.02,
                "{name}: {}",
                (end - planned_end).norm()
            );
        }
    }
}

/// `simulate` exits 3 when a loop loses the payload: a bump of 0.3 rad on
/// joint 4 tilts the tray beyond what the block takes (the tracker refuses
/// the measurement and brakes); 0 for the default bump.
#[test]
fn simulate_exits_3_when_a_loop_loses_the_payload() {
    let lost = waiter(&[
        "simulate",
        "--push-at",
        "1.0",
        "--push",
        "0.3",
        "--push-joint",
        "4",
    ]);
    assert_eq!(lost.status.code(), Some(3), "{lost:?}");
    let text = String::from_utf8_lossy(&lost.stderr);
    assert!(
        text.contains("loop: the payload") && text.contains("tipping usage"),
        "{text}"
    );
    let fine = waiter(&[
        "simulate",
        "--push-at",
        "1.0",
        "--push",
        "0.02",
        "--push-joint",
        "4",
    ]);
    assert_eq!(fine.status.code(), Some(0), "{fine:?}");
}

/// A plan for the closed loop is held within 90% of every joint limit
/// (verified so, fitted so): a 0.4 m move whose fitted plan uses a joint's
/// whole acceleration ran the tracker (95%) off its path by 410 mm and
/// lost the payload. Fitted, that move ends near the stretched elbow (the
/// Jacobian's smallest singular value 0.017): the closed loop refuses it,
/// naming the value (a bump there lost the payload), and so does 0.39 m,
/// whose tray a bump near the end runs 14 mm past it, out of reach
/// (`END_OVERSHOOT`); 0.37 m is tracked.
#[test]
fn simulate_plans_within_the_trackers_share_of_the_joint_limits() {
    let out = waiter(&["simulate", "--fit", "--move", "0.4,0", "--json"]);
    assert_eq!(out.status.code(), Some(3), "{out:?}");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let error = v["error"].as_str().unwrap();
    assert!(
        error.contains("0.0167 of a singularity") && error.contains("min_singular_value"),
        "{v}"
    );
    let out = waiter(&["simulate", "--fit", "--move", "0.39,0"]);
    assert_eq!(out.status.code(), Some(3), "{out:?}");
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(message.contains("20 mm past its end"), "{message}");
    let v = success_json(&["simulate", "--fit", "--move", "0.37,0", "--json"]);
    let (open, closed) = (&v["open"], &v["closed"]);
    let f = |x: &Value| x.as_f64().unwrap();
    // the commands the plan streams: within 90% (the open loop plays them)
    assert!(f(&open["joint_acceleration_usage"]) <= 0.9 + 1e-9, "{open}");
    assert!(f(&open["joint_velocity_usage"]) <= 0.9 + 1e-9, "{open}");
    // the tracker follows it: on its path, the payload within its bound,
    // the commands within 95%
    assert!(f(&closed["max_path_error_m"]) < 1e-3, "{closed}");
    assert!(f(&closed["final_path_error_m"]) < 1e-3, "{closed}");
    assert_eq!(closed["payload"]["stable"], true);
    assert!(
        f(&closed["payload"]["max_tipping_usage"]) <= 0.85,
        "{closed}"
    );
    for usage in [
        "joint_velocity_usage",
        "joint_acceleration_usage",
        "joint_jerk_usage",
    ] {
        assert!(f(&closed[usage]) <= 0.95 + 1e-9, "{usage}: {closed}");
    }
    // without --fit the move exceeds the share: refused, exit 3
    let out = waiter(&["simulate", "--move", "0.4,0"]);
    assert_eq!(out.status.code(), Some(3));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(message.contains("joint acceleration"), "{message}");
    // the refusal says the limit is the closed loop's share of the joint's
    assert!(message.contains("90% of the joint's"), "{message}");
    // with --json the refusal is a JSON answer too, naming the share
    let out = waiter(&["simulate", "--move", "0.4,0", "--json"]);
    assert_eq!(out.status.code(), Some(3));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["exit_status"], 3, "{v}");
    assert!(v["error"].as_str().unwrap().contains("90%"), "{v}");
    assert_eq!(v["check"]["name"], "joint acceleration", "{v}");
    // and so is invalid input
    let out = waiter(&["simulate", "--velocity", "-1", "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["error"].as_str().unwrap().contains("--velocity"), "{v}");
}

/// A run the closed loop keeps, but above the 0.85 it was shown to keep
/// through its tested disturbances, says so (it was silent): the fast
/// tilting plan through a 0.03 s lag not told to the tracker, whose tilt
/// lags its acceleration (0.96), with the filter's prediction beside it.
/// (Through the default 0.02 s it reached 0.98; with the correction
/// braking at a quarter of the payload's deceleration, 0.81.)
#[test]
fn simulate_says_when_the_payload_goes_above_what_the_tracker_keeps() {
    let out = waiter(&[
        "simulate",
        "--tilt",
        "--velocity",
        "1",
        "--jerk",
        "30",
        "--lag",
        "0.03",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("above the 0.85 the tracker keeps to") && text.contains("filter predicted"),
        "{text}"
    );
    // and a run within it does not
    let out = waiter(&["simulate"]);
    assert!(!String::from_utf8_lossy(&out.stdout).contains("above the 0.85"));
}

/// `simulate` of a 0.37 m move fitted to the closed loop's share of the
/// joints, bumped by `push` rad on `joint` (1-based) at 1 s (0.38 m and
/// more end too near a singularity to be tracked).
fn fitted_bump<'a>(push: &'a str, joint: &'a str) -> [&'a str; 10] {
    [
        "simulate",
        "--fit",
        "--move",
        "0.37,0",
        "--push-at",
        "1",
        "--push",
        push,
        "--push-joint",
        joint,
    ]
}

/// A 0.12 rad bump is more than a tracker believes of a measurement: the
/// line is refused, answered with the braking command, and the tray comes
/// to rest short of the target with the payload kept. `simulate` says the
/// tracker stopped on its own, how far from the target it ends, and exits
/// 3 (it once said 0 mm from the stop's end and exited 0).
#[test]
fn a_stop_the_tracker_makes_itself_is_reported_and_exits_3() {
    for joint in ["1", "5"] {
        let args = fitted_bump("-0.12", joint);
        let mut json_args = args.to_vec();
        json_args.push("--json");
        let out = waiter(&json_args);
        assert_eq!(out.status.code(), Some(3), "joint {joint}");
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        let closed = &v["closed"];
        let why = closed["stopped_itself"].as_str().unwrap();
        assert!(why.contains("refused"), "{why}");
        assert!(v["error"].as_str().unwrap().contains(why), "{v}");
        // (34 and 49 mm short)
        let off = closed["final_target_error_m"].as_f64().unwrap();
        assert!(off > 0.03, "joint {joint}: {off}");
        let usage = closed["payload"]["max_tipping_usage"].as_f64().unwrap();
        assert!(usage <= 0.85, "joint {joint}: {usage}");
        let text = waiter(&args);
        assert_eq!(text.status.code(), Some(3));
        let stdout = String::from_utf8_lossy(&text.stdout);
        assert!(
            stdout.contains("stopped on its own") && stdout.contains("from the target"),
            "{stdout}"
        );
    }
}

/// A tilting plan's stop slows along its own path: when the tracker stops
/// on its own near the end (a joint of the fast cup on its saucer held at
/// its speed limit after a -0.04 rad joint-4 bump), the stop reaches the
/// target, and `simulate` says so without failing (it exited 3 with "ends
/// 0.000 mm from its target").
#[test]
fn a_stop_the_tracker_makes_on_its_own_that_reaches_the_target_passes() {
    // (a -0.04 rad joint-4 bump late in the move, the lag told: a joint is
    // held at its speed limit, and the tilting stop, no warp fitting, is
    // the plan to its end; the -0.02 rad joint-2 bump this test used
    // before no longer stops the tracker, the correction braking at a
    // quarter of the payload's deceleration)
    let v = success_json(&[
        "simulate",
        "--tray",
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/trays/cup-on-saucer.json"
        ),
        "--tilt",
        "--velocity",
        "1.5",
        "--jerk",
        "30",
        "--move",
        "0,0.6",
        "--push-at",
        "1.0",
        "--push",
        "-0.04",
        "--push-joint",
        "4",
        "--lag",
        "0.01",
        "--arm-lag",
        "0.01",
        "--json",
    ]);
    let closed = &v["closed"];
    assert!(
        closed["stopped_itself"]
            .as_str()
            .unwrap()
            .contains("speed limit"),
        "{closed}"
    );
    assert!(
        closed["final_target_error_m"].as_f64().unwrap() <= 1e-3,
        "{closed}"
    );
    assert_eq!(closed["done"], true, "{closed}");
}

/// A 0.08 rad bump on joint 1 of a move fitted to the closed loop's 90% of
/// the joints: the correction needs more than the joints give, and chasing
/// the path once ran 111 mm off and lost the payload (tipping 7.37). The
/// filter holds the correction within the joints and the payload; the
/// tracker is joint-limited for fewer than `JOINT_LIMITED_TICKS`, so it
/// does not stop itself and ends on the plan's target.
#[test]
fn a_large_joint_1_bump_is_corrected_within_the_joints_and_the_payload() {
    for push in ["0.08", "-0.08"] {
        let mut args = fitted_bump(push, "1").to_vec();
        args.push("--json");
        let v = success_json(&args);
        let closed = &v["closed"];
        assert_eq!(closed["done"], true, "{push}: {closed}");
        assert!(
            closed["final_reference_error_m"].as_f64().unwrap() <= 1e-3,
            "{push}: {closed}"
        );
        assert!(
            closed["final_target_error_m"].as_f64().unwrap() <= 1e-3,
            "{push}: {closed}"
        );
        assert!(closed["stopped_itself"].is_null(), "{push}: {closed}");
        let usage = closed["payload"]["max_tipping_usage"].as_f64().unwrap();
        assert!(usage <= 0.85, "{push}: {usage}");
    }
}

/// A bridge that stops sending at the first `done` (an ideal arm, each
/// command integrated) is not warned that the arm was still moving: the
/// commands then settle the last micrometres (2.3e-4 rad/s at the first
/// `done`), which the warning counted as motion.
#[test]
fn track_does_not_warn_a_bridge_that_stops_at_done() {
    let rows = planned_rows();
    let mut bridge = Bridge::new();
    let mut q = rows[0].1.clone();
    let done = (0..rows.len() + 1000).any(|k| {
        let answer = bridge.send(&serde_json::json!({"t": k as f64 * 1e-3, "q": q}).to_string());
        let dq = dq_of(&answer);
        q.iter_mut().zip(&dq).for_each(|(x, v)| *x += v * 1e-3);
        answer["done"] == true
    });
    assert!(done, "never done");
    let (stderr, success) = bridge.finish();
    assert!(success);
    assert!(!stderr.contains("ended while"), "{stderr}");
}

/// A lag model much longer than the simulated lag over-leads: `simulate`
/// says so on standard error (it ran silently: `--lag 0.02 --arm-lag 0.5`
/// on the tilted plan once reached 1.002); a model at the lag does not.
#[test]
fn simulate_warns_of_a_lag_model_longer_than_the_lag() {
    let out = waiter(&["simulate", "--lag", "0.02", "--arm-lag", "0.1"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--arm-lag 0.1 s is more than 2 times the simulated --lag 0.02 s"),
        "{err}"
    );
    let out = waiter(&["simulate", "--lag", "0.02", "--arm-lag", "0.02"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(!String::from_utf8_lossy(&out.stderr).contains("warning"));
}
