//! Uncertain payloads (issue 26): the verdict holds for every centre of
//! mass in a box, every mass and friction in their ranges. Closed forms for
//! a box whose centre of mass may sit anywhere in `c +- [dx, dy, dz]`:
//! `g (b - d) / (h + dz)` along each axis, the worst vertex; the trials'
//! payloads refuse a centre of mass they do not have.

use waiter_stability::{
    LimitSettings, Payload, StabilityError, TrayMotion, Uncertainty, PAPER_GRAVITY,
};

const G: f64 = PAPER_GRAVITY;

/// A uniform box 2b x 2w x 2h_c on the tray, its centre of mass at height
/// h_c.
fn cube(b: f64, w: f64, h: f64, friction: Option<f64>) -> Payload {
    let friction = friction.map_or(String::new(), |mu| format!(r#""friction": {mu},"#));
    Payload::from_json(&format!(
        r#"{{"name": "box", {friction} "parts": [{{"box": {{"size": [{}, {}, {}]}}, "mass": 2.0, "position": [0, 0, {h}]}}]}}"#,
        2.0 * b,
        2.0 * w,
        2.0 * h
    ))
    .unwrap()
}

fn exact() -> LimitSettings {
    LimitSettings {
        margin: 1.0,
        gravity: G,
        ..LimitSettings::default()
    }
}

#[test]
fn a_box_of_centres_of_mass_gives_the_closed_form_limits() {
    let (b, w, h) = (0.05, 0.03, 0.1);
    let (dx, dy, dz) = (0.01, 0.004, 0.02);
    let nominal = cube(b, w, h, None);
    let uncertain = nominal
        .with_uncertainty(Uncertainty {
            com: [dx, dy, dz],
            ..Uncertainty::default()
        })
        .unwrap();
    for (direction, lever, d) in [
        ([1.0, 0.0], b, dx),
        ([-1.0, 0.0], b, dx),
        ([0.0, 1.0], w, dy),
        ([0.0, -1.0], w, dy),
    ] {
        let r = uncertain.limits(direction, &exact()).unwrap();
        let closed = G * (lever - d) / (h + dz);
        for tipping in [
            r.speed_up.critical_acceleration,
            r.braking.critical_acceleration,
        ] {
            assert!(
                (tipping - closed).abs() < 1e-9 * closed,
                "{direction:?}: {tipping} against {closed}"
            );
        }
        let n = nominal.limits(direction, &exact()).unwrap();
        assert!((n.speed_up.critical_acceleration - G * lever / h).abs() < 1e-9);
        // the margin scales the robust limits as it does the nominal ones
        let settings = LimitSettings {
            gravity: G,
            ..LimitSettings::default()
        };
        let with_margin = uncertain.limits(direction, &settings).unwrap();
        assert!((with_margin.limits.speed_up - settings.margin * closed).abs() < 1e-9 * closed);
    }
    // a diagonal: the box's reach along the edge normal is the worst vertex
    // (|n_x| dx + |n_y| dy), so every direction is within the nominal's
    let diagonal = [1.0f64, 1.0];
    let r = uncertain.limits(diagonal, &exact()).unwrap();
    let n = nominal.limits(diagonal, &exact()).unwrap();
    assert!(r.speed_up.critical_acceleration < n.speed_up.critical_acceleration);
    // the worst of the box's eight vertices, speeding up along +x (tipping
    // about the rear edge x = -b: the lever b + c_x over the height h + c_z)
    let mut worst = f64::INFINITY;
    for sx in [-1.0, 1.0] {
        for sz in [-1.0, 1.0] {
            worst = worst.min(G * (b + sx * dx) / (h + sz * dz));
        }
    }
    let r = uncertain.limits([1.0, 0.0], &exact()).unwrap();
    assert!((r.speed_up.critical_acceleration - worst).abs() < 1e-9 * worst);
}

#[test]
fn sliding_and_drag_are_judged_at_the_ranges_worst() {
    let nominal = cube(0.05, 0.05, 0.05, Some(0.5));
    let uncertain = nominal
        .with_uncertainty(Uncertainty {
            friction: Some([0.3, 0.6]),
            mass: Some([1.5, 2.5]),
            ..Uncertainty::default()
        })
        .unwrap();
    let r = uncertain.limits([1.0, 0.0], &exact()).unwrap();
    assert!((r.sliding_acceleration.unwrap() - 0.3 * G).abs() < 1e-12);
    assert_eq!(uncertain.friction(), Some(0.3));
    // the 3D condition slides at the lowest friction too
    let balance = uncertain.balance(&exact()).unwrap();
    let motion = TrayMotion::level([0.35 * G, 0.0, 0.0], G);
    let state = balance.evaluate(&motion).unwrap();
    assert!(
        (state.sliding_usage.unwrap() - 0.35 / 0.3).abs() < 1e-9,
        "{state:?}"
    );
    assert_eq!(uncertain.nominal(), nominal);
    assert_eq!(uncertain.uncertainty().unwrap().mass, Some([1.5, 2.5]));
}

#[test]
fn what_cannot_be_judged_is_refused() {
    let nominal = cube(0.05, 0.05, 0.05, Some(0.5));
    let field = |r: Result<Payload, StabilityError>| match r {
        Err(StabilityError::InvalidValue { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    let with = |u: Uncertainty| nominal.with_uncertainty(u);
    for bad in [-0.01, f64::NAN, f64::INFINITY, 1e300] {
        assert_eq!(
            field(with(Uncertainty {
                com: [bad, 0.0, 0.0],
                ..Uncertainty::default()
            })),
            "uncertainty.com"
        );
    }
    // the box must stay inside the footprint (half-length 0.05 m)
    for com in [[0.05, 0.0, 0.0], [0.06, 0.0, 0.0], [0.0, 0.05, 0.0]] {
        assert_eq!(
            field(with(Uncertainty {
                com,
                ..Uncertainty::default()
            })),
            "uncertainty.com",
            "{com:?}"
        );
    }
    assert!(with(Uncertainty {
        com: [0.049, 0.0, 0.0],
        ..Uncertainty::default()
    })
    .is_ok());
    // the centre of mass may not reach the tray
    assert_eq!(
        field(with(Uncertainty {
            com: [0.0, 0.0, 0.05],
            ..Uncertainty::default()
        })),
        "uncertainty.com"
    );
    for mass in [
        [0.0, 3.0],
        [2.5, 1.5],
        [2.1, 3.0],
        [f64::NAN, 3.0],
        [1.0, 1e300],
        [1e300, 1e301],
    ] {
        assert_eq!(
            field(with(Uncertainty {
                mass: Some(mass),
                ..Uncertainty::default()
            })),
            "uncertainty.mass"
        );
    }
    for friction in [[0.6, 0.3], [0.6, 0.9], [0.0, 0.5], [0.3, 1e9]] {
        assert_eq!(
            field(with(Uncertainty {
                friction: Some(friction),
                ..Uncertainty::default()
            })),
            "uncertainty.friction"
        );
    }
    // a payload of trials has no centre of mass to move
    let trials =
        Payload::from_json(include_str!("../../../robots/payloads/plywood-block.json")).unwrap();
    let trials_only =
        Payload::new("trials", None, trials.trials().cloned(), None, Some(0.1)).unwrap();
    assert_eq!(
        field(trials_only.with_uncertainty(Uncertainty {
            com: [0.001, 0.0, 0.0],
            ..Uncertainty::default()
        })),
        "uncertainty.com"
    );
    // and from JSON: unknown fields refused, the ranges checked
    let json = |u: &str| {
        Payload::from_json(&format!(
            r#"{{"name": "b", "parts": [{{"box": {{"size": [0.1, 0.1, 0.1]}}, "mass": 2.0, "position": [0, 0, 0.05]}}], "uncertainty": {u}}}"#
        ))
    };
    assert!(
        json(r#"{"com": [0.01, 0.01, 0.01], "mass": [1.9, 2.1], "friction": [0.3, 0.5]}"#).is_ok()
    );
    assert!(matches!(
        json(r#"{"centre": [0.01, 0, 0]}"#),
        Err(StabilityError::Json { .. })
    ));
    assert_eq!(field(json(r#"{"mass": [2.5, 3]}"#)), "uncertainty.mass");
}

#[test]
fn the_rocking_block_rocks_the_worst_vertex() {
    let (b, w, h) = (0.05, 0.03, 0.1);
    let nominal = cube(b, w, h, None);
    let uncertain = nominal
        .with_uncertainty(Uncertainty {
            com: [0.01, 0.004, 0.02],
            ..Uncertainty::default()
        })
        .unwrap();
    for (direction, reach) in [
        ([1.0, 0.0], 0.01),
        ([0.0, 1.0], 0.004),
        ([0.6, 0.8], 0.6 * 0.01 + 0.8 * 0.004),
    ] {
        let n = nominal.rocking_block(direction, G).unwrap();
        let r = uncertain.rocking_block(direction, G).unwrap();
        assert!(
            (r.height - (n.height + 0.02)).abs() < 1e-12,
            "{direction:?}"
        );
        assert!((r.rear - (n.rear - reach)).abs() < 1e-12, "{direction:?}");
        assert!((r.front - (n.front - reach)).abs() < 1e-12, "{direction:?}");
        // its static tipping acceleration is the support region's
        let limits = uncertain.limits(direction, &exact()).unwrap();
        assert!(
            (G * r.rear / r.height - limits.speed_up.critical_acceleration).abs() < 1e-9
                || direction == [0.6, 0.8]
        );
    }
}
