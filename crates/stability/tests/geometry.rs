//! Geometric payloads: closed-form tipping levers, footprints, errors.

use std::f64::consts::PI;

use waiter_stability::{Geometry, LimitSettings, Part, Payload, StabilityError, PAPER_GRAVITY};

fn cuboid(size: [f64; 3], mass: f64, position: [f64; 3]) -> Part {
    Part::cuboid(size, mass, position)
}

#[test]
fn uniform_box_tan_is_half_length_over_half_height() {
    let g = Geometry::new("box", vec![cuboid([0.04, 0.1, 0.2], 1.0, [0.0, 0.0, 0.1])]).unwrap();
    for (u, half) in [([1.0, 0.0], 0.02), ([0.0, 1.0], 0.05), ([-1.0, 0.0], 0.02)] {
        let s = g.support(u).unwrap();
        assert!((s.rear - half).abs() < 1e-15 && (s.front - half).abs() < 1e-15);
        assert!((s.height - 0.1).abs() < 1e-15);
    }
    let p = Payload::new("box", None, None, Some(g.parts().to_vec()), None).unwrap();
    let r = p.limits([1.0, 0.0], &LimitSettings::default()).unwrap();
    assert!((r.speed_up.tipping_angle - (0.02f64 / 0.1).atan()).abs() < 1e-15);
    assert!((r.braking.critical_acceleration - PAPER_GRAVITY * 0.2).abs() < 1e-15);
}

#[test]
fn off_centre_weight_shifts_the_two_limits_as_by_hand() {
    let p = Payload::from_json(include_str!(
        "../../../robots/payloads/box-with-weight.json"
    ))
    .unwrap();
    let g = p.geometry().unwrap();
    // By hand: x_c = 0.3 * 0.03 / 0.5 = 0.018, z_c = (0.2 * 0.025 + 0.3 * 0.065) / 0.5 = 0.049.
    let com = g.centre_of_mass();
    assert!((com[0] - 0.018).abs() < 1e-15 && (com[2] - 0.049).abs() < 1e-15);
    let r = p.limits([1.0, 0.0], &LimitSettings::default()).unwrap();
    let speed_up = PAPER_GRAVITY * (0.05 + 0.018) / 0.049;
    let braking = PAPER_GRAVITY * (0.05 - 0.018) / 0.049;
    assert!((r.speed_up.critical_acceleration - speed_up).abs() < 1e-12);
    assert!((r.braking.critical_acceleration - braking).abs() < 1e-12);
    // The weight leans forward: braking along +x is the weaker direction,
    // and moving along -x swaps the two.
    let back = p.limits([-1.0, 0.0], &LimitSettings::default()).unwrap();
    assert!((back.speed_up.critical_acceleration - braking).abs() < 1e-12);
    // Sliding at 0.9 g = 8.829 caps the speed-up side (13.61) but not braking (6.41).
    assert!((r.limits.speed_up - 0.7 * 0.9 * PAPER_GRAVITY).abs() < 1e-12);
    assert!((r.limits.braking - 0.7 * braking).abs() < 1e-12);
}

#[test]
fn rotated_directions_use_the_footprint_edge_they_cross() {
    // Square (half-side 0.05) and rectangle (0.08 x 0.03 half-sizes).
    for (hx, hy) in [(0.05, 0.05), (0.08, 0.03)] {
        let g = Geometry::new(
            "slab",
            vec![cuboid([2.0 * hx, 2.0 * hy, 0.1], 1.0, [0.0, 0.0, 0.05])],
        )
        .unwrap();
        for degrees in [0.0, 10.0, 30.0, 45.0, 60.0, 90.0, 135.0, 200.0, 290.0] {
            let a: f64 = f64::to_radians(degrees);
            let (c, s) = (a.cos().abs(), a.sin().abs());
            let exact = (if c > 1e-12 { hx / c } else { f64::INFINITY }).min(if s > 1e-12 {
                hy / s
            } else {
                f64::INFINITY
            });
            let support = g.support([a.cos(), a.sin()]).unwrap();
            assert!((support.rear - exact).abs() < 1e-14, "{hx} {degrees}");
            assert!((support.front - exact).abs() < 1e-14, "{hx} {degrees}");
        }
    }
}

#[test]
fn tall_glass_and_the_stability_index() {
    let p = Payload::from_json(include_str!("../../../robots/payloads/tall-glass.json")).unwrap();
    let g = p.geometry().unwrap();
    for degrees in [0.0, 17.0, 45.0, 123.0] {
        let a = f64::to_radians(degrees);
        let s = g.support([a.cos(), a.sin()]).unwrap();
        // Inscribed 4096-gon: conservative by at most 2.9e-7 of r = 0.03.
        assert!(
            s.rear <= 0.03 + 1e-15 && s.rear > 0.03 * (1.0 - 3e-7),
            "{}",
            s.rear
        );
    }
    assert!((g.contact_area() - PI * 0.03 * 0.03).abs() < 1e-15);
    assert!((g.stability_index() - 1f64.tanh()).abs() < 1e-9);
    // A mushroom: a wide cap on a thin stem has k = tanh(A_stem / A_cap).
    let stem = Part::cylinder(0.01, 0.05, 0.05, [0.0, 0.0, 0.025]);
    let cap = Part::cylinder(0.04, 0.01, 0.05, [0.0, 0.0, 0.055]);
    let mushroom = Geometry::new("mushroom", vec![stem, cap]).unwrap();
    let k = mushroom.stability_index();
    assert!((k - (1.0f64 / 16.0).tanh()).abs() < 1e-9, "{k}");
}

#[test]
fn bad_payloads_are_typed_errors_naming_the_field() {
    let err = |json: &str| Payload::from_json(json).unwrap_err();
    let e = err("{");
    assert!(matches!(e, StabilityError::Json { .. }), "{e}");
    // serde_json's error is the source, with its position
    let source = std::error::Error::source(&e).and_then(|s| s.downcast_ref::<serde_json::Error>());
    assert_eq!(source.map(|s| (s.line(), s.column())), Some((1, 1)));
    assert!(matches!(
        err(r#"{"name": "x", "colour": "red", "parts": []}"#),
        StabilityError::Json { ref source } if source.to_string().contains("colour")
    ));
    assert!(matches!(
        err(r#"{"name": "x"}"#),
        StabilityError::NoDescription { .. }
    ));
    let e = err(
        r#"{"name": "x", "parts": [{"box": {"size": [0.1, -0.1, 0.1]}, "mass": 1, "position": [0, 0, 0.05]}]}"#,
    );
    assert!(
        matches!(e, StabilityError::InvalidValue { ref field, .. } if field == "parts[0].box.size[1]"),
        "{e}"
    );
    let e = err(
        r#"{"name": "x", "parts": [{"box": {"size": [0.1, 0.1, 0.1]}, "mass": 1, "position": [0, 0, 0.5]}]}"#,
    );
    assert!(matches!(e, StabilityError::NoSupport { .. }), "{e}");
    let e = err(r#"{"name": "x", "parts": [
        {"box": {"size": [0.1, 0.1, 0.1]}, "mass": 1, "position": [0, 0, 0.05]},
        {"cylinder": {"radius": 0.02, "height": 0.1}, "mass": 1, "position": [0.05, 0, 0.05]}]}"#);
    assert!(
        matches!(
            e,
            StabilityError::PartsOverlap {
                first: 0,
                second: 1
            }
        ),
        "{e}"
    );
    let e = err(r#"{"name": "x", "parts": [{"mass": 1, "position": [0, 0, 0.05]}]}"#);
    assert!(matches!(e, StabilityError::PartShape { .. }), "{e}");
    let e = err(r#"{"name": "x", "tipping_trials": {"backward": [], "forward": [0.1]}}"#);
    assert!(matches!(e, StabilityError::NoTrials { .. }), "{e}");
    let e = err(r#"{"name": "x", "tipping_trials": {"backward": [0.1], "forward": [2.0]}}"#);
    assert!(
        matches!(e, StabilityError::InvalidValue { ref field, .. } if field == "tipping_trials.forward[0]"),
        "{e}"
    );
    // A heavy weight hanging beyond the footprint: falls over at rest.
    let e = err(r#"{"name": "x", "parts": [
        {"box": {"size": [0.1, 0.1, 0.01]}, "mass": 0.1, "position": [0, 0, 0.005]},
        {"box": {"size": [0.1, 0.1, 0.01]}, "mass": 1.0, "position": [0.2, 0, 0.015]}]}"#);
    assert!(
        matches!(e, StabilityError::CentreOfMassOutsideSupport { .. }),
        "{e}"
    );
    // Trials only: no limits off the x axis, no drag without a mass.
    let trials_only = Payload::from_json(
        r#"{"name": "t", "tipping_trials": {"backward": [0.1], "forward": [0.05]}}"#,
    )
    .unwrap();
    assert!(matches!(
        trials_only.limits([0.0, 1.0], &LimitSettings::default()),
        Err(StabilityError::DirectionNotCovered { .. })
    ));
    // a diagonal move has a sideways part the trials know nothing of
    assert!(matches!(
        trials_only.limits([1.0, 1.0], &LimitSettings::default()),
        Err(StabilityError::DirectionNotCovered { .. })
    ));
    let drag = LimitSettings {
        drag: waiter_stability::Drag::Force(0.01),
        ..Default::default()
    };
    assert!(matches!(
        trials_only.limits([1.0, 0.0], &drag),
        Err(StabilityError::MassUnknown { .. })
    ));
    assert!(matches!(
        trials_only.rocking_block([1.0, 0.0], PAPER_GRAVITY),
        Err(StabilityError::FootprintUnknown)
    ));
    let bad_margin = LimitSettings {
        margin: 1.5,
        ..Default::default()
    };
    assert!(matches!(
        trials_only.limits([1.0, 0.0], &bad_margin),
        Err(StabilityError::InvalidValue { ref field, .. }) if field == "margin"
    ));
    assert!(trials_only
        .limits([0.0, 0.0], &LimitSettings::default())
        .is_err());
    assert!(trials_only
        .limits([f64::NAN, 0.0], &LimitSettings::default())
        .is_err());
}

#[test]
fn drag_lowers_the_tipping_limit_by_force_over_mass() {
    let p = Payload::from_json(include_str!("../../../robots/payloads/tall-glass.json")).unwrap();
    let plain = p.limits([1.0, 0.0], &LimitSettings::default()).unwrap();
    let drag = waiter_stability::Drag::Aerodynamic {
        air_density: waiter_stability::AIR_DENSITY,
        drag_coefficient: 1.0,
        frontal_area: 0.06 * 0.15,
        peak_speed: 2.0,
    };
    let force = 0.5 * 1.225 * 1.0 * 0.009 * 4.0;
    assert!((drag.force().unwrap() - force).abs() < 1e-15);
    let dragged = p
        .limits(
            [1.0, 0.0],
            &LimitSettings {
                drag,
                ..Default::default()
            },
        )
        .unwrap();
    assert!((dragged.drag_deceleration - force / 0.25).abs() < 1e-15);
    let tipping = plain.speed_up.critical_acceleration;
    // Glass: tipping 9.81 * 0.03 / 0.075 = 3.924 m/s^2, sliding 0.5 g = 4.905.
    let expected = 0.7 * (tipping - force / 0.25).min(0.5 * PAPER_GRAVITY);
    assert!((dragged.limits.speed_up - expected).abs() < 1e-12);
    assert!(dragged.limits.speed_up < plain.limits.speed_up);
}
