//! Tray files (issue 26): several objects judged one by one, the tightest
//! limit and the object that sets it, and every malformed tray refused with
//! the object named.

use std::path::{Path, PathBuf};

use waiter::error::WaiterError;
use waiter::tray::Tray;
use waiter_stability::{LimitSettings, Payload};

fn payloads() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/payloads")
}

fn payload(name: &str) -> Payload {
    Payload::from_json(&std::fs::read_to_string(payloads().join(format!("{name}.json"))).unwrap())
        .unwrap()
}

fn tray(text: &str) -> waiter::error::Result<Tray> {
    Tray::from_json(text, &payloads())
}

fn directions() -> Vec<[f64; 2]> {
    (0..12)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 12.0 + 0.1;
            [a.cos(), a.sin()]
        })
        .collect()
}

#[test]
fn one_object_at_the_origin_has_its_own_limits() {
    let t = tray(
        r#"{"objects": [{"name": "glass", "payload": "tall-glass.json", "position": [0, 0]}]}"#,
    )
    .unwrap();
    let glass = payload("tall-glass");
    let settings = LimitSettings::default();
    for d in directions() {
        let report = t.limits(d, &settings).unwrap();
        let own = glass.limits(d, &settings).unwrap();
        assert_eq!(report.limits, own.limits, "{d:?}");
        assert_eq!(report.binding_speed_up, "glass");
    }
}

#[test]
fn each_object_is_judged_in_its_own_frame_and_the_tightest_binds() {
    let yaw = 0.7f64;
    let t = tray(&format!(
        r#"{{"objects": [
            {{"name": "block", "payload": "plywood-block.json", "position": [0, 0], "yaw": {yaw}}},
            {{"name": "glass", "payload": "tall-glass.json", "position": [0.1, 0.0]}},
            {{"name": "box", "payload": "box-with-weight.json", "position": [-0.15, 0.05], "yaw": -2.0}}]}}"#
    ))
    .unwrap();
    let settings = LimitSettings::default();
    let (block, glass, weighted) = (
        payload("plywood-block"),
        payload("tall-glass"),
        payload("box-with-weight"),
    );
    let turned = |d: [f64; 2], yaw: f64| {
        let (s, c) = yaw.sin_cos();
        [c * d[0] + s * d[1], -s * d[0] + c * d[1]]
    };
    let mut bindings = std::collections::BTreeSet::new();
    for d in directions() {
        let report = t.limits(d, &settings).unwrap();
        let own = [
            (
                "block",
                block.limits(turned(d, yaw), &settings).unwrap().limits,
            ),
            ("glass", glass.limits(d, &settings).unwrap().limits),
            (
                "box",
                weighted.limits(turned(d, -2.0), &settings).unwrap().limits,
            ),
        ];
        for ((name, limits), judged) in own.iter().zip(&report.objects) {
            assert_eq!(&judged.name, name);
            assert!(
                (judged.report.limits.speed_up - limits.speed_up).abs() < 1e-12,
                "{name} {d:?}"
            );
            assert!(
                (judged.report.limits.braking - limits.braking).abs() < 1e-12,
                "{name} {d:?}"
            );
        }
        let (up, up_name) = own
            .iter()
            .map(|(n, l)| (l.speed_up, *n))
            .fold((f64::INFINITY, ""), |m, x| if x.0 < m.0 { x } else { m });
        let (down, down_name) = own
            .iter()
            .map(|(n, l)| (l.braking, *n))
            .fold((f64::INFINITY, ""), |m, x| if x.0 < m.0 { x } else { m });
        assert_eq!(report.limits.speed_up, up);
        assert_eq!(report.limits.braking, down);
        assert_eq!(report.binding_speed_up, up_name);
        assert_eq!(report.binding_braking, down_name);
        bindings.insert(up_name);
    }
    // the binding object changes with the direction
    assert!(bindings.len() >= 2, "{bindings:?}");
}

#[test]
fn the_shipped_tray_loads_and_names_its_binding_object() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/trays/two-glasses-and-block.json");
    let t = Tray::load(&path).unwrap();
    assert_eq!(t.objects.len(), 3);
    assert!(t.mount.is_none());
    let along = t.limits([1.0, 0.0], &LimitSettings::default()).unwrap();
    assert_eq!(along.binding_speed_up, "block");
    assert_eq!(
        along.limits.speed_up,
        payload("plywood-block")
            .limits([1.0, 0.0], &LimitSettings::default())
            .unwrap()
            .limits
            .speed_up
    );
}

#[test]
fn malformed_trays_are_refused_naming_the_object() {
    let reason = |text: &str| match tray(text) {
        Err(WaiterError::InvalidArgument {
            name: "tray",
            value,
            reason,
        }) => format!("{value}: {reason}"),
        other => panic!("{text}: {:?}", other.map(|t| t.objects.len())),
    };
    let glass = r#"{"name": "glass", "payload": "tall-glass.json", "position": [0, 0]}"#;
    let block = |x: f64| {
        format!(r#"{{"name": "block", "payload": "plywood-block.json", "position": [{x}, 0]}}"#)
    };
    for (text, contains) in [
        (r#"{"objects": []}"#.to_string(), "no objects"),
        (format!(r#"{{"objects": [{glass}], "tilt": 1}}"#), "unknown field"),
        (r#"{"objects": [{"name": "g", "payload": "tall-glass.json", "position": [0, 0], "colour": "red"}]}"#.into(), "unknown field"),
        (format!(r#"{{"objects": [{glass}, {glass}]}}"#), "unique"),
        // the glass (radius 0.03) and the block (0.006 x 0.0255 half-sizes)
        (format!(r#"{{"objects": [{glass}, {}]}}"#, block(0.03)), "overlap"),
        (r#"{"objects": [{"name": "g", "payload": "tall-glass.json", "position": [1e300, 0]}]}"#.into(), "position"),
        (r#"{"objects": [{"name": "g", "payload": "tall-glass.json", "position": [0, 0], "yaw": 7}]}"#.into(), "yaw"),
        (r#"{"objects": [{"name": "g", "payload": "tall-glass.json", "position": [0, 0], "on": "saucer"}]}"#.into(), "another object"),
        (r#"{"objects": [{"name": "g", "payload": "tall-glass.json", "position": [0, 0], "on": "g"}]}"#.into(), "another object"),
        (r#"{"objects": [{"name": "a", "payload": "tall-glass.json", "position": [0, 0], "on": "b"}, {"name": "b", "payload": "flute.json", "position": [0, 0], "on": "a"}]}"#.into(), "circle"),
        (r#"{"objects": [{"name": "g", "payload": "no-such.json", "position": [0, 0]}]}"#.into(), "no-such.json"),
        (r#"{"objects": [{"name": "g", "payload": "tall-glass.json", "position": [0, 0], "friction": -1}]}"#.into(), "friction"),
        (format!(r#"{{"mount": {{"tip": "panda_link8", "xyz": [0, 0, 1e300]}}, "objects": [{glass}]}}"#), "mount.xyz"),
        (format!(r#"{{"mount": {{"tip": " "}}, "objects": [{glass}]}}"#), "mount.tip"),
    ] {
        let got = reason(&text);
        assert!(got.contains(contains), "{text}: {got}");
    }
    // touching footprints are fine: the block 0.036 m from the glass's centre
    assert!(tray(&format!(r#"{{"objects": [{glass}, {}]}}"#, block(0.0361))).is_ok());
    // a stack is read, and refused where it is not judged yet
    let stack = tray(
        r#"{"objects": [{"name": "saucer", "payload": "box-with-weight.json", "position": [0, 0]},
                        {"name": "cup", "payload": "tall-glass.json", "position": [0, 0], "on": "saucer"}]}"#,
    )
    .unwrap();
    match stack.limits([1.0, 0.0], &LimitSettings::default()) {
        Err(WaiterError::InvalidArgument { value, .. }) => {
            assert!(value.contains("cup"), "{value}")
        }
        other => panic!("{other:?}"),
    }
}
