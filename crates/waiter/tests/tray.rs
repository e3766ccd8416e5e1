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
    // the cup on its saucer slides on it first (friction 0.3 between them)
    let stack = Tray::load(&path.with_file_name("cup-on-saucer.json")).unwrap();
    let settings = LimitSettings::default();
    let report = stack.limits([1.0, 0.0], &settings).unwrap();
    assert_eq!(report.binding_speed_up, "cup");
    assert!((report.limits.speed_up - settings.margin * 0.3 * settings.gravity).abs() < 1e-12);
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
        (r#"{"objects": [{"name": "g", "payload": "tall-glass.json", "position": [0, 0], "friction": -1}]}"#.into(), "friction"),
        (format!(r#"{{"mount": {{"tip": "panda_link8", "xyz": [0, 0, 1e300]}}, "objects": [{glass}]}}"#), "mount.xyz"),
        (format!(r#"{{"mount": {{"tip": " "}}, "objects": [{glass}]}}"#), "mount.tip"),
    ] {
        let got = reason(&text);
        assert!(got.contains(contains), "{text}: {got}");
    }
    // a payload file that is not there is I/O, at the path looked for
    match tray(r#"{"objects": [{"name": "g", "payload": "no-such.json", "position": [0, 0]}]}"#) {
        Err(WaiterError::Io { path, .. }) => assert!(path.ends_with("no-such.json"), "{path}"),
        other => panic!("{:?}", other.map(|t| t.objects.len())),
    }
    // touching footprints are fine: the block 0.036 m from the glass's centre
    assert!(tray(&format!(r#"{{"objects": [{glass}, {}]}}"#, block(0.0361))).is_ok());
    // a stack: the upper footprint must stand on the lower's top face
    let off = tray(
        r#"{"objects": [{"name": "saucer", "payload": "box-with-weight.json", "position": [0, 0]},
                        {"name": "cup", "payload": "tall-glass.json", "position": [0.5, 0], "on": "saucer"}]}"#,
    );
    assert!(
        matches!(off, Err(WaiterError::InvalidArgument { ref reason, .. }) if reason.contains("top face")),
        "{off:?}"
    );
}

/// A cup on a saucer, in closed form: the cup on its own footprint with the
/// friction between them; the saucer carrying the stack as one body, its
/// centre of mass `(m_s h_s + m_c (t + h_c)) / (m_s + m_c)` high and offset
/// by the cup's `m_c x_c / (m_s + m_c)`: `g (b -+ x) / h` to 1e-9.
#[test]
fn a_cup_on_a_saucer_gives_the_closed_form_limits() {
    let dir = std::env::temp_dir().join(format!("waiter-tray-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // the saucer: 0.04 x 0.04 x 0.02 m, 0.3 kg, no friction given (tipping
    // binds); the cup: 0.03 x 0.03 x 0.1 m, 0.2 kg
    std::fs::write(
        dir.join("saucer.json"),
        r#"{"name": "saucer", "parts": [{"box": {"size": [0.04, 0.04, 0.02]}, "mass": 0.3, "position": [0, 0, 0.01]}]}"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("cup.json"),
        r#"{"name": "cup", "parts": [{"box": {"size": [0.03, 0.03, 0.1]}, "mass": 0.2, "position": [0, 0, 0.05]}]}"#,
    )
    .unwrap();
    let x_cup = 0.004;
    let t = Tray::from_json(
        &format!(
            r#"{{"objects": [{{"name": "saucer", "payload": "saucer.json", "position": [0.1, 0]}},
                {{"name": "cup", "payload": "cup.json", "position": [{x_cup}, 0], "on": "saucer", "friction": 0.25}}]}}"#
        ),
        &dir,
    )
    .unwrap();
    let settings = LimitSettings {
        margin: 1.0,
        ..LimitSettings::default()
    };
    let g = settings.gravity;
    let report = t.limits([1.0, 0.0], &settings).unwrap();
    let (saucer, cup) = (&report.objects[0], &report.objects[1]);
    let (m_s, m_c) = (0.3, 0.2);
    let h = (m_s * 0.01 + m_c * (0.02 + 0.05)) / (m_s + m_c);
    let x = m_c * x_cup / (m_s + m_c);
    // speeding up along +x tips the stack backward, about x = -0.02
    let up = g * (0.02 + x) / h;
    let down = g * (0.02 - x) / h;
    assert!(
        (saucer.report.speed_up.critical_acceleration - up).abs() < 1e-9 * up,
        "{saucer:?}"
    );
    assert!(
        (saucer.report.braking.critical_acceleration - down).abs() < 1e-9 * down,
        "{saucer:?}"
    );
    assert_eq!(
        saucer.report.limits.speed_up,
        saucer.report.speed_up.critical_acceleration
    );
    // the cup: its own tipping g 0.015 / 0.05, sliding at the 0.25 between them
    assert!((cup.report.speed_up.critical_acceleration - g * 0.015 / 0.05).abs() < 1e-9);
    assert!((cup.report.limits.speed_up - 0.25 * g).abs() < 1e-12);
    // the tray: the cup slides first (0.25 g), the saucer tips next
    assert_eq!(report.binding_speed_up, "cup");
    assert!((report.limits.speed_up - 0.25 * g).abs() < 1e-12);
    // sideways (along y) the offset does not matter: g 0.02 / h both ways
    let side = t.limits([0.0, 1.0], &settings).unwrap();
    let s = &side.objects[0].report;
    assert!((s.speed_up.critical_acceleration - g * 0.02 / h).abs() < 1e-9);
    assert!((s.braking.critical_acceleration - g * 0.02 / h).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_stack_of_an_uncertain_object_is_refused_naming_it() {
    // a stack is judged at its objects' nominal centres of mass: an
    // uncertain cup on the saucer would not be covered
    let folder = std::env::temp_dir().join(format!("waiter-tray-uncertain-{}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    let mut cup: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(payloads().join("cup.json")).unwrap())
            .unwrap();
    cup["uncertainty"] = serde_json::json!({"com": [0.002, 0.002, 0.005]});
    std::fs::write(folder.join("cup.json"), cup.to_string()).unwrap();
    std::fs::copy(payloads().join("saucer.json"), folder.join("saucer.json")).unwrap();
    let text = r#"{"objects": [{"name": "saucer", "payload": "saucer.json", "position": [0, 0]},
        {"name": "cup", "payload": "cup.json", "on": "saucer", "position": [0, 0]}]}"#;
    match Tray::from_json(text, &folder) {
        Err(WaiterError::InvalidArgument { reason, .. }) => {
            assert!(reason.contains("`cup` is uncertain"), "{reason}")
        }
        other => panic!("{:?}", other.map(|t| t.objects.len())),
    }
    // alone on the tray the uncertain cup is fine
    let alone = r#"{"objects": [{"name": "cup", "payload": "cup.json", "position": [0, 0]}]}"#;
    assert!(Tray::from_json(alone, &folder).is_ok());
    std::fs::remove_dir_all(&folder).unwrap();
}
