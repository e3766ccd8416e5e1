//! `waiter plan --tray` (issue 26): every object carried and judged, the
//! binding object named, a failure naming its object, the mount, and the
//! refusals.

mod common;

use common::{json, stderr, success_json, temp, waiter, LIMITS, URDF};

const TRAY: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../robots/trays/two-glasses-and-block.json"
);
const STACK: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../robots/trays/cup-on-saucer.json"
);
const PAYLOADS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/payloads");

#[test]
fn plan_tray_judges_every_object_and_names_the_binding_one() {
    let v = success_json(&["plan", "--tray", TRAY, "--json"]);
    let objects = v["objects"].as_array().unwrap();
    let names: Vec<_> = objects
        .iter()
        .map(|o| o["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["block", "glass", "flute"]);
    let flute = &objects[2];
    assert_eq!(flute["binding"], serde_json::json!(["speed_up", "braking"]));
    assert_eq!(v["limits"], flute["limits"]);
    for o in objects {
        assert!(
            o["max_tipping_usage"].as_f64().unwrap()
                <= v["verification"]["balance"]["bound"].as_f64().unwrap()
        );
    }
    // the block gives no friction: the summary says whose sliding is not judged
    let judged = &v["verification"]["judged"];
    assert_eq!(judged["sliding"], false);
    assert!(judged["not_judged"][0].as_str().unwrap().contains("block"));
    // the text names the binding object
    let out = waiter(&["plan", "--tray", TRAY]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("binding: `flute`"), "{text}");
    // the stack: the cup binds
    let v = success_json(&["plan", "--tray", STACK, "--json"]);
    assert_eq!(v["objects"][1]["name"], "cup");
    assert_eq!(v["objects"][1]["binding"][0], "speed_up");
}

#[test]
fn a_failing_object_is_named_and_nothing_is_written() {
    let out_file = temp("tray-never.csv");
    let out = waiter(&[
        "plan",
        "--tray",
        TRAY,
        "--accel",
        "2.2",
        "--decel",
        "2.2",
        "--json",
        "--out",
        out_file.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["check"]["object"], "flute", "{v}");
    assert_eq!(v["check"]["name"], "payload tips over");
    assert!(!out_file.exists());
    let out = waiter(&["plan", "--tray", TRAY, "--accel", "2.2", "--decel", "2.2"]);
    assert!(
        stderr(&out).contains("(object `flute`)"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_mount_places_the_tray_on_a_urdf_tip() {
    // the built-in tray written as a mount on the URDF chain's flange: the
    // same plan as the Panda's built-in tray
    let file = temp("mounted-tray.json");
    std::fs::write(
        &file,
        format!(
            r#"{{"mount": {{"tip": "panda_link8", "xyz": [0, 0, 0.05], "rpy": [3.141592653589793, 0, -0.7853981633974483]}},
                "objects": [{{"name": "flute", "payload": "{PAYLOADS}/flute.json", "position": [0, 0]}}]}}"#
        ),
    )
    .unwrap();
    let file = file.to_str().unwrap();
    let urdf = [
        "--urdf",
        URDF,
        "--base",
        "panda_link0",
        "--tip",
        "panda_link8",
        "--limits",
        LIMITS,
        "--start",
        "0,-0.785398,0,-2.356194,0,1.570796,0.785398",
    ];
    let mut args = vec!["plan", "--tray", file, "--json"];
    args.extend(urdf);
    let on_urdf = success_json(&args);
    let panda = success_json(&["plan", "--tray", file, "--json"]);
    let flute = success_json(&[
        "plan",
        "--payload",
        &format!("{PAYLOADS}/flute.json"),
        "--json",
    ]);
    assert_eq!(on_urdf["ticks"], flute["ticks"]);
    assert_eq!(panda["ticks"], flute["ticks"]);
    // a chain whose tip is another link is refused, naming the mount
    let mut args = vec!["plan", "--tray", file];
    let mut other = urdf;
    other[5] = "panda_link7";
    args.extend(other);
    let out = waiter(&args);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("mount.tip"), "{}", stderr(&out));
}

#[test]
fn tray_refuses_what_it_replaces_and_the_tracker_takes_a_set() {
    for extra in [
        ["--payload", TRAY],
        ["--payload-yaw", "0.1"],
        ["--friction", "0.5"],
    ] {
        let mut args = vec!["plan", "--tray", TRAY];
        args.extend(extra);
        let out = waiter(&args);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(extra[0]), "{}", stderr(&out));
    }
    let out = waiter(&["plan", "--tray", "/no/such/tray.json"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    // every object judged in closed loop too: a bump on joint 4 is
    // corrected and the set stays
    let out = waiter(&[
        "simulate",
        "--tray",
        TRAY,
        "--push-at",
        "0.8",
        "--push",
        "0.02",
        "--push-joint",
        "4",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let closed = &summary["closed"];
    assert_eq!(closed["payload"]["stable"], true, "{closed}");
    assert!(closed["payload"]["max_tipping_usage"].as_f64().unwrap() <= 0.85);
    assert!(closed["back_within_1mm_after_s"].as_f64().unwrap() <= 0.5);
    // each object's own usage; the tray's is the largest of them
    let objects = closed["objects"].as_array().unwrap();
    let names: Vec<&str> = objects
        .iter()
        .map(|o| o["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["block", "glass", "flute"]);
    let most = objects
        .iter()
        .map(|o| o["max_tipping_usage"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert_eq!(
        most,
        closed["payload"]["max_tipping_usage"].as_f64().unwrap()
    );
    // the text names the most loaded object, and a lost one by name
    let out = waiter(&["simulate", "--tray", TRAY]);
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("most loaded      flute"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let out = waiter(&[
        "simulate",
        "--tray",
        TRAY,
        "--lag",
        "0",
        "--drop-every",
        "50",
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("the tray (`flute` going)"),
        "{}",
        stderr(&out)
    );
}

fn tray_file(name: &str, text: &str) -> String {
    let path = temp(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

const CUBE: &str = r#"{"name": "cube", "friction": 0.5, "parts": [{"box": {"size": [0.05, 0.05, 0.05]}, "mass": 0.2, "position": [0, 0, 0.025]}]}"#;

#[test]
fn the_summary_is_over_every_object_and_each_uncertain_one_reports_its_cost() {
    // two cubes, one sliding at 0.2: the summary's sliding usage is its,
    // not the one that tips most's
    let slip = tray_file(
        "slip-tray.json",
        &format!(
            r#"{{"objects": [{{"name": "a", "payload": {CUBE}, "position": [0.1, 0], "friction": 0.9}},
                {{"name": "slip", "payload": {CUBE}, "position": [-0.1, 0], "friction": 0.2}}]}}"#
        ),
    );
    let v = success_json(&[
        "plan",
        "--tray",
        &slip,
        "--velocity",
        "1",
        "--jerk",
        "30",
        "--json",
    ]);
    let objects = v["objects"].as_array().unwrap();
    let slide = |i: usize| objects[i]["max_sliding_usage"].as_f64().unwrap();
    let summary = v["verification"]["balance"]["max_sliding_usage"]
        .as_f64()
        .unwrap();
    assert_eq!(summary, slide(0).max(slide(1)), "{v}");
    assert!(slide(1) > 0.6, "{v}");
    // a vertical move: capped by the vertical limit, no object binds
    let v = success_json(&["plan", "--tray", TRAY, "--move", "0,0,0.2", "--json"]);
    for o in v["objects"].as_array().unwrap() {
        assert_eq!(o["binding"], serde_json::json!([]), "{v}");
    }
    // each uncertain object: its robust share, in JSON and text
    let uncertain = tray_file(
        "uncertain-tray.json",
        &format!(
            r#"{{"objects": [{{"name": "c", "payload": {CUBE}, "position": [-0.2, 0]}},
                {{"name": "u", "position": [0.1, 0], "payload": {{"name": "u", "friction": 1.0,
                  "parts": [{{"box": {{"size": [0.05, 0.05, 0.05]}}, "mass": 0.2, "position": [0, 0, 0.025]}}],
                  "uncertainty": {{"com": [0.01, 0.01, 0.01]}}}}}}]}}"#
        ),
    );
    let v = success_json(&["plan", "--tray", &uncertain, "--json"]);
    let u = &v["objects"][1];
    // tipping binds (friction 1): g (0.025 - 0.01) / (0.025 + 0.01)
    // against g 0.025 / 0.025, in any horizontal direction of the box
    let share = u["uncertainty"]["robust_share"]["speed_up"]
        .as_f64()
        .unwrap();
    assert!((share - 0.015 / 0.035).abs() < 1e-9, "{u}");
    assert!(v["objects"][0].get("uncertainty").is_none());
    let out = waiter(&["plan", "--tray", &uncertain]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("robust      `u`"));
}

#[test]
fn a_tray_names_its_entries_and_its_files_in_every_refusal() {
    // a missing payload file is I/O (exit 1), with the path looked at
    let missing = tray_file(
        "missing-payload-tray.json",
        r#"{"objects": [{"name": "g", "payload": "no-such-payload.json", "position": [0, 0]}]}"#,
    );
    let out = waiter(&["plan", "--tray", &missing]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("no-such-payload.json"),
        "{}",
        stderr(&out)
    );
    // a bad setting is the setting's, not an object's
    let out = waiter(&["plan", "--tray", TRAY, "--margin", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--margin is 0"), "{}", stderr(&out));
    let out = waiter(&["stability", "--tray", TRAY, "--direction", "0,0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--direction"), "{}", stderr(&out));
    // a position of three numbers
    let three = tray_file(
        "three-tray.json",
        &format!(r#"{{"objects": [{{"name": "c", "payload": {CUBE}, "position": [0, 0, 0.1]}}]}}"#),
    );
    let out = waiter(&["plan", "--tray", &three]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("needs 2 numbers"), "{}", stderr(&out));
    // an object of trials only, off its axis: the entry's yaw is the fix
    let trials = tray_file(
        "trials-tray.json",
        r#"{"objects": [{"name": "t", "position": [0.1, 0],
            "payload": {"name": "tri", "tipping_trials": {"backward": [0.09, 0.085], "forward": [0.06, 0.055]}}}]}"#,
    );
    let out = waiter(&["plan", "--tray", &trials]);
    assert_eq!(out.status.code(), Some(2));
    let message = stderr(&out);
    assert!(
        message.contains("--tray is `t`") && message.contains("entry's yaw"),
        "{message}"
    );
    assert!(!message.contains("--payload-yaw"), "{message}");
    // a mount on a link before the seventh joint
    let low = tray_file(
        "low-mount-tray.json",
        &format!(
            r#"{{"mount": {{"tip": "panda_link6"}}, "objects": [{{"name": "c", "payload": {CUBE}, "position": [0, 0]}}]}}"#
        ),
    );
    let out = waiter(&["plan", "--tray", &low]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("seventh joint"), "{}", stderr(&out));
}

#[test]
fn a_task_file_may_carry_a_tray() {
    // by path, relative to the task file
    let folder = temp("task-tray");
    std::fs::create_dir_all(&folder).unwrap();
    let text = std::fs::read_to_string(TRAY)
        .unwrap()
        .replace("../payloads/", &format!("{PAYLOADS}/"));
    std::fs::write(folder.join("set.json"), &text).unwrap();
    let task = folder.join("task.json");
    std::fs::write(&task, r#"{"tray": "set.json", "velocity": 0.3}"#).unwrap();
    let by_task = success_json(&["plan", "--task", task.to_str().unwrap(), "--json"]);
    let by_flag = success_json(&["plan", "--tray", TRAY, "--json"]);
    assert_eq!(by_task["objects"], by_flag["objects"]);
    assert_eq!(by_task["duration"], by_flag["duration"]);
    // inline, its payload paths relative to the task file
    let inline = folder.join("inline.json");
    std::fs::write(&inline, format!(r#"{{"tray": {text}}}"#)).unwrap();
    let by_inline = success_json(&["plan", "--task", inline.to_str().unwrap(), "--json"]);
    assert_eq!(by_inline["objects"], by_flag["objects"]);
    // with a payload field beside it: refused
    let both = folder.join("both.json");
    std::fs::write(&both, r#"{"tray": "set.json", "friction": 0.4}"#).unwrap();
    let out = waiter(&["plan", "--task", both.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("friction"), "{}", stderr(&out));
}
