//! `waiter plan --tray` (issue 26): every object carried and judged, the
//! binding object named, a failure naming its object, the mount, and the
//! refusals.

mod common;

use common::{json, success_json, temp, waiter};

const TRAY: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../robots/trays/two-glasses-and-block.json"
);
const STACK: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../robots/trays/cup-on-saucer.json"
);
const PAYLOADS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/payloads");
const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/panda/panda.urdf");
const LIMITS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../robots/panda/limits.json"
);

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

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
fn tray_refuses_what_it_replaces_and_the_tracker_refuses_a_set() {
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
    let out = waiter(&["simulate", "--tray", TRAY]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("not tracked yet"), "{}", stderr(&out));
}
