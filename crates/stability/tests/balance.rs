//! The general balance condition, tested the ways it could be wrong: its
//! special cases (eqs. 3-6), continuity in every direction, never above
//! the trials or the geometry, vertical and sideways acceleration, tilt,
//! sliding, and the rotation terms against an independent point-mass sum.

use waiter_stability::{
    Imbalance, LimitSettings, LimitSource, Payload, StabilityError, SupportLine, SupportRegion,
    TippingTrials, TrayMotion, PAPER_GRAVITY,
};

const G: f64 = PAPER_GRAVITY;

fn plywood() -> Payload {
    Payload::from_json(include_str!("../../../robots/payloads/plywood-block.json")).unwrap()
}

fn glass() -> Payload {
    Payload::from_json(include_str!("../../../robots/payloads/tall-glass.json")).unwrap()
}

fn weighted_box() -> Payload {
    Payload::from_json(include_str!(
        "../../../robots/payloads/box-with-weight.json"
    ))
    .unwrap()
}

fn static_settings() -> LimitSettings {
    LimitSettings {
        margin: 1.0,
        ..LimitSettings::default()
    }
}

fn unit(angle: f64) -> [f64; 2] {
    [angle.cos(), angle.sin()]
}

#[test]
fn a_level_tray_tips_exactly_at_the_limits_of_eqs_3_to_6() {
    for payload in [plywood(), glass(), weighted_box()] {
        let balance = payload.balance(&LimitSettings::default()).unwrap();
        for k in 0..16 {
            let u = unit(k as f64 * std::f64::consts::TAU / 16.0 + 0.1);
            let report = payload.limits(u, &static_settings()).unwrap();
            for (limit, sign) in [
                (report.speed_up.critical_acceleration, 1.0),
                (report.braking.critical_acceleration, -1.0),
            ] {
                let at = |a: f64| {
                    let motion = TrayMotion::level([sign * a * u[0], sign * a * u[1], 0.0], G);
                    balance.evaluate(&motion).unwrap()
                };
                // The gauge is a / limit: 1 at the limit, to rounding.
                assert!(
                    (at(limit).tipping_usage - 1.0).abs() < 1e-12,
                    "{}",
                    payload.name()
                );
                assert!(at(limit * (1.0 - 1e-9)).tipping_usage < 1.0);
                assert!(at(limit * (1.0 + 1e-9)).tipping_usage > 1.0);
                // The zero-moment point moves by h a / g (eq. 3 rearranged).
                let state = at(0.5 * limit);
                let c = balance.mass_distribution().unwrap().centre_of_mass;
                let p = state.zero_moment_point.unwrap();
                let moved = (p[0] - c[0]).hypot(p[1] - c[1]);
                assert!((moved - c[2] * 0.5 * limit / G).abs() < 1e-15);
            }
        }
    }
}

#[test]
fn the_trial_axis_gives_table_iii_exactly() {
    let p = plywood();
    let (back, front) = p.trials().unwrap().summarize(G).unwrap();
    let along = p.limits([1.0, 0.0], &LimitSettings::default()).unwrap();
    assert_eq!(along.speed_up.critical_acceleration, back.mean_acceleration);
    assert_eq!(along.braking.critical_acceleration, front.mean_acceleration);
    assert_eq!(along.speed_up.source, LimitSource::Trials);
    // Table III's averages, 0.8598 and 0.5603 m/s^2.
    assert!((along.speed_up.critical_acceleration - 0.8598).abs() < 3e-4);
    assert!((along.braking.critical_acceleration - 0.5603).abs() < 3e-4);
}

/// The largest relative change of any limit between directions `step`
/// apart, over `n` directions; and the limits' minimum.
fn sweep(payload: &Payload, n: usize, step: f64) -> (f64, f64) {
    let settings = LimitSettings::default();
    let mut worst = 0.0f64;
    let mut least = f64::INFINITY;
    for k in 0..n {
        let angle = k as f64 * std::f64::consts::TAU / n as f64;
        let a = payload.limits(unit(angle), &settings).unwrap().limits;
        let b = payload
            .limits(unit(angle + step), &settings)
            .unwrap()
            .limits;
        for (x, y) in [(a.speed_up, b.speed_up), (a.braking, b.braking)] {
            worst = worst.max((x - y).abs() / x);
            least = least.min(x);
        }
    }
    (worst, least)
}

#[test]
fn a_micro_radian_of_yaw_moves_no_limit_by_more_than_1e_5() {
    for payload in [plywood(), glass(), weighted_box()] {
        let (worst, least) = sweep(&payload, 7200, 1e-6);
        eprintln!(
            "{}: worst relative jump over 1e-6 rad {worst:.3e}",
            payload.name()
        );
        assert!(worst < 1e-5, "{}: {worst}", payload.name());
        assert!(least > 0.0);
    }
    // The issue's case: the plywood block 1e-6 rad off its trial axis keeps
    // the measured braking limit (0.392 at the default margin, not 0.858).
    let p = plywood();
    let on = p.limits([1.0, 0.0], &LimitSettings::default()).unwrap();
    let off = p
        .limits([1e-6f64.cos(), -1e-6f64.sin()], &LimitSettings::default())
        .unwrap();
    assert!((off.limits.braking - on.limits.braking).abs() < 1e-5 * on.limits.braking);
    assert!(
        (on.limits.braking - 0.3922).abs() < 1e-3,
        "{}",
        on.limits.braking
    );
}

#[test]
fn limits_are_continuous_over_the_whole_circle() {
    // Between directions 1e-3 rad apart the limits move by at most
    // tan(angle to the binding edge's normal) x 1e-3 plus a kink where the
    // binding edge changes: bounded, nothing jumps.
    let (worst, _) = sweep(&plywood(), 6283, 1e-3);
    eprintln!("plywood: worst relative change over 1e-3 rad {worst:.3e}");
    assert!(worst < 0.02, "{worst}");
    let (worst, _) = sweep(&glass(), 6283, 1e-3);
    assert!(worst < 2e-3, "{worst}");
}

#[test]
fn limits_never_exceed_what_the_trials_or_the_geometry_support() {
    let p = plywood();
    let trials_only = Payload::new("trials", None, p.trials().cloned(), None, Some(0.012)).unwrap();
    let geometry_only = Payload::new(
        "geometry",
        None,
        None,
        Some(p.geometry().unwrap().parts().to_vec()),
        None,
    )
    .unwrap();
    let settings = static_settings();
    for k in 0..3600 {
        let u = unit(k as f64 * std::f64::consts::TAU / 3600.0);
        let both = p.limits(u, &settings).unwrap().limits;
        let g = geometry_only.limits(u, &settings).unwrap().limits;
        assert!(both.speed_up <= g.speed_up && both.braking <= g.braking);
        // Trials alone know the x axis only: along it (to
        // KNOWN_AXIS_TOLERANCE) the trial edge limits the component across
        // it, the limit along x divided by cos (balance.md); any other
        // direction is not covered (a grazing edge would give 9e15 m/s^2).
        let along = trials_only.limits([1.0, 0.0], &settings).unwrap().limits;
        match trials_only.limits(u, &settings) {
            Ok(t) if u[1].abs() <= waiter_stability::KNOWN_AXIS_TOLERANCE => {
                let t = t.limits;
                assert!(both.speed_up <= t.speed_up && both.braking <= t.braking);
                let expected = if u[0] > 0.0 {
                    along.speed_up / u[0]
                } else {
                    along.braking / -u[0]
                };
                assert!((t.speed_up - expected).abs() < 1e-12 * expected);
            }
            Err(StabilityError::DirectionNotCovered { .. })
                if u[1].abs() > waiter_stability::KNOWN_AXIS_TOLERANCE => {}
            other => panic!("direction {u:?}: {other:?}"),
        }
    }
    // Within the tolerance the limits are the axis's to 1e-12; beyond it,
    // refused: the payload of the issue at 1.5708 rad from its axis.
    let t = trials_only.limits([1.0, 0.9e-6], &settings).unwrap().limits;
    let along = trials_only.limits([1.0, 0.0], &settings).unwrap().limits;
    assert!((t.speed_up - along.speed_up).abs() < 1e-12 * along.speed_up);
    assert!(trials_only.limits([1.0, 1.1e-6], &settings).is_err());
    let yaw = std::f64::consts::FRAC_PI_2 + 3.7e-6; // 1.5708 rad, as typed
    assert!(trials_only
        .limits([yaw.cos(), -yaw.sin()], &settings)
        .is_err());
    // A payload of trials alone does not cover a sideways move.
    assert!(trials_only.limits([0.0, 1.0], &settings).is_err());
}

#[test]
fn vertical_acceleration_scales_both_limits_and_free_fall_is_never_balanced() {
    let p = weighted_box();
    let balance = p.balance(&static_settings()).unwrap();
    let limit = p.limits([1.0, 0.0], &static_settings()).unwrap();
    for a_z in [-5.0, -1.0, 0.0, 2.0, 7.0] {
        let scale = (G + a_z) / G;
        for (a, sliding) in [
            (limit.speed_up.critical_acceleration, false),
            (limit.sliding_acceleration.unwrap(), true),
        ] {
            let state = balance
                .evaluate(&TrayMotion::level([a * scale, 0.0, a_z], G))
                .unwrap();
            let usage = if sliding {
                state.sliding_usage.unwrap()
            } else {
                state.tipping_usage
            };
            assert!((usage - 1.0).abs() < 1e-12, "a_z {a_z}: {usage}");
        }
    }
    for a_z in [-G, -G - 1e-9, -20.0] {
        let state = balance
            .evaluate(&TrayMotion::level([0.0, 0.0, a_z], G))
            .unwrap();
        assert_eq!(state.within(1.0), Err(Imbalance::LiftsOff), "{a_z}");
    }
}

#[test]
fn sliding_is_judged_with_the_friction_cone_in_every_direction() {
    let slippery = Payload::from_json(
        r#"{"name": "slippery", "friction": 0.05, "parts": [
            {"box": {"size": [0.1, 0.1, 0.05]}, "mass": 0.2, "position": [0, 0, 0.025]}]}"#,
    )
    .unwrap();
    let balance = slippery.balance(&LimitSettings::default()).unwrap();
    for k in 0..12 {
        let u = unit(k as f64 * 0.5);
        let limits = slippery.limits(u, &LimitSettings::default()).unwrap();
        // margin * g mu = 0.7 * 0.4905.
        assert!((limits.limits.speed_up - 0.7 * 0.05 * G).abs() < 1e-12);
        // The issue's override: 0.8 m/s^2 slides.
        let state = balance
            .evaluate(&TrayMotion::level([0.8 * u[0], 0.8 * u[1], 0.0], G))
            .unwrap();
        assert_eq!(state.within(1.0), Err(Imbalance::Slides));
        let state = balance
            .evaluate(&TrayMotion::level([0.3 * u[0], 0.3 * u[1], 0.0], G))
            .unwrap();
        assert_eq!(state.within(0.7), Ok(()));
    }
}

/// Gravity in a frame tilted by `angle` about the horizontal unit `axis`.
fn tilted(axis: [f64; 2], angle: f64) -> [[f64; 3]; 3] {
    let (s, c) = angle.sin_cos();
    let (x, y) = (axis[0], axis[1]);
    // Rodrigues' formula for a rotation about (x, y, 0).
    [
        [c + x * x * (1.0 - c), x * y * (1.0 - c), y * s],
        [x * y * (1.0 - c), c + y * y * (1.0 - c), -x * s],
        [-y * s, x * s, c],
    ]
}

#[test]
fn a_static_tilt_loads_the_payload_as_tan_of_the_tilt() {
    let p = plywood();
    let balance = p.balance(&static_settings()).unwrap();
    for k in 0..36 {
        let axis = unit(k as f64 * 10f64.to_radians());
        // The load of a tilt t is tan(t) downhill; the region's reach along
        // downhill is the critical acceleration / g there.
        let downhill = [axis[1], -axis[0]];
        let reach = balance
            .region()
            .reach([-downhill[0], -downhill[1]])
            .unwrap();
        let critical = (reach.critical / G).atan();
        let at = |angle: f64| {
            let motion =
                TrayMotion::from_world(&tilted(axis, angle), [0.0; 3], [0.0; 3], [0.0; 3], G);
            balance.evaluate(&motion).unwrap().tipping_usage
        };
        assert!((at(critical) - 1.0).abs() < 1e-9, "{k}: {}", at(critical));
        // Tiny perturbations of the tilt change the usage smoothly.
        assert!((at(critical + 1e-9) - at(critical)).abs() < 1e-6);
    }
}

/// An independent computation of the contact: the payload as a cloud of
/// point masses (each box cut into n^3 cells), the force and the moment
/// about the tray origin that the tray must supply for every point to move
/// with the tray, and the zero-moment point from them:
/// `p_x = -M_y / F_z`, `p_y = M_x / F_z`.
fn point_mass_zmp(payload: &Payload, motion: &TrayMotion, n: usize) -> [f64; 2] {
    let mut force = [0.0; 3];
    let mut moment = [0.0; 3];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    for part in payload.geometry().unwrap().parts() {
        let waiter_stability::Shape::Box { size } = part.shape else {
            panic!("boxes only")
        };
        let m = part.mass / (n * n * n) as f64;
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let offset = |idx: usize, axis: usize| {
                        (idx as f64 + 0.5) / n as f64 * size[axis] - 0.5 * size[axis]
                    };
                    let r = [
                        part.position[0] + offset(i, 0),
                        part.position[1] + offset(j, 1),
                        part.position[2] + offset(k, 2),
                    ];
                    let w = motion.angular_velocity;
                    let ww = cross(w, cross(w, r));
                    let ar = cross(motion.angular_acceleration, r);
                    let f: [f64; 3] = std::array::from_fn(|d| {
                        m * (motion.acceleration[d] + ar[d] + ww[d] - motion.gravity[d])
                    });
                    let tau = cross(r, f);
                    for d in 0..3 {
                        force[d] += f[d];
                        moment[d] += tau[d];
                    }
                }
            }
        }
    }
    [-moment[1] / force[2], moment[0] / force[2]]
}

#[test]
fn rotation_terms_match_an_independent_point_mass_sum() {
    let p = weighted_box();
    let balance = p.balance(&LimitSettings::default()).unwrap();
    let motions = [
        TrayMotion {
            angular_velocity: [0.4, -0.3, 1.2],
            angular_acceleration: [2.0, 3.0, -1.0],
            ..TrayMotion::level([0.3, -0.2, 0.5], G)
        },
        TrayMotion {
            angular_velocity: [0.0, 0.0, 3.0],
            ..TrayMotion::level([0.0; 3], G)
        },
        TrayMotion {
            angular_acceleration: [0.0, 8.0, 0.0],
            ..TrayMotion::from_world(
                &tilted([0.6, 0.8], 0.2),
                [1.0, 0.0, 0.0],
                [0.0; 3],
                [0.0; 3],
                G,
            )
        },
    ];
    for motion in &motions {
        let state = balance.evaluate(motion).unwrap();
        let ours = state.zero_moment_point.unwrap();
        // Cell-centred points carry (1 - 1/n^2) of a box's own inertia.
        let theirs = point_mass_zmp(&p, motion, 60);
        let error = (ours[0] - theirs[0]).hypot(ours[1] - theirs[1]);
        eprintln!("zmp {ours:?} vs point masses {theirs:?}: {error:.2e} m");
        assert!(error < 2e-6, "{ours:?} vs {theirs:?}");
    }
}

#[test]
fn a_payload_of_trials_alone_cannot_be_judged_on_a_rotating_tray() {
    let trials = TippingTrials {
        backward: vec![0.09],
        forward: vec![0.06],
    };
    let p = Payload::new("trials", None, Some(trials), None, Some(0.012)).unwrap();
    let balance = p.balance(&LimitSettings::default()).unwrap();
    assert!(balance
        .evaluate(&TrayMotion::level([0.1, 0.0, 0.0], G))
        .is_ok());
    let spinning = TrayMotion {
        angular_velocity: [0.0, 0.0, 0.1],
        ..TrayMotion::level([0.0; 3], G)
    };
    assert!(balance.evaluate(&spinning).is_err());
}

/// `level_step` against the balance state itself: the step it allows is
/// within the bound, a hair more is not (when it stopped short of 1), on
/// random bases and steps in 3D, with and without friction binding.
#[test]
fn level_step_is_the_exact_edge_of_the_admissible_set() {
    let mut rng = waiter_testkit::Rng::new(waiter_testkit::DEFAULT_SEED);
    let low_friction = {
        let mut json: serde_json::Value =
            serde_json::from_str(include_str!("../../../robots/payloads/tall-glass.json")).unwrap();
        json["friction"] = serde_json::json!(0.08);
        Payload::from_json(&json.to_string()).unwrap()
    };
    let mut short = [0usize; 2];
    for payload in [plywood(), glass(), weighted_box(), low_friction] {
        let balance = payload.balance(&static_settings()).unwrap();
        for _ in 0..2_000 {
            let bound = rng.uniform(0.3, 1.0);
            let base = [
                rng.uniform(-0.3, 0.3),
                rng.uniform(-0.3, 0.3),
                rng.uniform(-2.0, 2.0),
            ];
            let step = [
                rng.uniform(-3.0, 3.0),
                rng.uniform(-3.0, 3.0),
                rng.uniform(-12.0, 12.0),
            ];
            let at = |s: f64| {
                let a = [
                    base[0] + s * step[0],
                    base[1] + s * step[1],
                    base[2] + s * step[2],
                ];
                balance
                    .evaluate(&TrayMotion::level(a, G))
                    .unwrap()
                    .within(bound)
            };
            let s = balance.level_step(base, step, bound);
            if at(0.0).is_err() {
                assert_eq!(s, 0.0);
                continue;
            }
            assert!(at(s).is_ok(), "{s}");
            if s < 1.0 {
                assert!(at(s + 1e-9 * (1.0 + s)).is_err() || at((s * 1.000001).min(1.0)).is_err());
                short[usize::from(balance.friction().is_some())] += 1;
            }
            // every step shorter than s is admissible too (an interval)
            assert!(at(0.5 * s).is_ok() && at(0.9 * s).is_ok());
        }
    }
    assert!(short[0] > 100 && short[1] > 100, "{short:?}");
    // bad input: nothing
    let balance = plywood().balance(&static_settings()).unwrap();
    assert_eq!(
        balance.level_step([f64::NAN, 0.0, 0.0], [1.0, 0.0, 0.0], 1.0),
        0.0
    );
    assert_eq!(balance.level_step([0.0; 3], [1.0, 0.0, 0.0], 0.0), 0.0);
}

/// `step` (any tray motion: tilted, spinning, turning) against the balance
/// state itself, as `level_step` above: the step it allows is within the
/// bound, a hair more is not, shorter steps are within too; a payload
/// without parts refuses a rotating tray (0).
#[test]
fn step_is_the_exact_edge_on_a_tilted_rotating_tray() {
    let mut rng = waiter_testkit::Rng::new(waiter_testkit::DEFAULT_SEED ^ 0x57e9);
    let mut short = 0usize;
    for payload in [glass(), weighted_box()] {
        let balance = payload.balance(&static_settings()).unwrap();
        for _ in 0..3_000 {
            let bound = rng.uniform(0.3, 1.0);
            // gravity tilted by up to 0.15 rad
            let (tx, ty) = (rng.uniform(-0.15, 0.15), rng.uniform(-0.15, 0.15));
            let gravity = [
                G * ty.sin(),
                -G * tx.sin() * ty.cos(),
                -G * tx.cos() * ty.cos(),
            ];
            let mut v = |scale: f64| {
                [
                    rng.uniform(-scale, scale),
                    rng.uniform(-scale, scale),
                    rng.uniform(-scale, scale),
                ]
            };
            let base = TrayMotion {
                gravity,
                acceleration: v(0.4),
                angular_velocity: v(1.5),
                angular_acceleration: v(2.0),
            };
            let (da, dal) = (v(6.0), v(40.0));
            let at = |s: f64| {
                let mut m = base;
                for i in 0..3 {
                    m.acceleration[i] += s * da[i];
                    m.angular_acceleration[i] += s * dal[i];
                }
                balance.evaluate(&m).unwrap().within(bound)
            };
            let s = balance.step(&base, da, dal, bound);
            if at(0.0).is_err() {
                assert_eq!(s, 0.0);
                continue;
            }
            assert!(at(s).is_ok(), "{s}");
            if s < 1.0 {
                assert!(at(s + 1e-9 * (1.0 + s)).is_err() || at((s * 1.000001).min(1.0)).is_err());
                short += 1;
            }
            assert!(at(0.5 * s).is_ok() && at(0.9 * s).is_ok());
        }
    }
    assert!(short > 500, "{short}");
    // the level step is the special case
    let balance = glass().balance(&static_settings()).unwrap();
    let level = TrayMotion::level([0.5, -0.2, 0.3], G);
    assert_eq!(
        balance.step(&level, [4.0, 1.0, -2.0], [0.0; 3], 0.8),
        balance.level_step([0.5, -0.2, 0.3], [4.0, 1.0, -2.0], 0.8)
    );
    // without parts the rotation terms are unknown: nothing on a rotating tray
    let trials = plywood().balance(&static_settings()).unwrap();
    if trials.mass_distribution().is_none() {
        let spinning = TrayMotion {
            angular_velocity: [0.0, 0.0, 0.1],
            ..level
        };
        assert_eq!(trials.step(&spinning, [1.0, 0.0, 0.0], [0.0; 3], 0.8), 0.0);
        assert_eq!(
            trials.step(&level, [1.0, 0.0, 0.0], [0.0, 0.1, 0.0], 0.8),
            0.0
        );
    }
}

/// The gauge's binary search over the polar hull equals the scan of every
/// line (its definition) for the shipped payloads (4,096 lines for a
/// cylinder; the plywood's trial lines and box footprint), a region with a
/// line through the origin, and loads in every direction and magnitude,
/// to rounding (1e-12 relative: the two sums cancel differently).
#[test]
fn the_gauge_search_equals_the_scan_of_every_line() {
    let mut rng = waiter_testkit::Rng::new(waiter_testkit::DEFAULT_SEED);
    let settings = LimitSettings::default();
    let mut regions: Vec<SupportRegion> =
        ["plywood-block", "tall-glass", "flute", "box-with-weight"]
            .iter()
            .map(|name| {
                let path = format!(
                    "{}/../../robots/payloads/{name}.json",
                    env!("CARGO_MANIFEST_DIR")
                );
                let payload = Payload::from_json(&std::fs::read_to_string(path).unwrap()).unwrap();
                payload.balance(&settings).unwrap().region().clone()
            })
            .collect();
    regions.push(
        SupportRegion::new(
            vec![
                SupportLine {
                    normal: [1.0, 0.0],
                    critical: 0.0,
                    source: LimitSource::Trials,
                },
                SupportLine {
                    normal: [-1.0, 0.5],
                    critical: 2.0,
                    source: LimitSource::Geometry,
                },
            ],
            9.81,
        )
        .unwrap(),
    );
    let mut worst = 0.0f64;
    for region in &regions {
        for _ in 0..4_000 {
            let angle = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
            let size = rng.log_uniform(1e-6, 10.0);
            let sigma = [size * angle.cos(), size * angle.sin()];
            let (fast, scan) = (region.gauge(sigma), region.gauge_by_scan(sigma));
            if scan.is_infinite() {
                assert_eq!(fast, scan, "{sigma:?}");
            } else {
                let error = (fast - scan).abs() / scan.max(1e-300);
                worst = worst.max(error);
                assert!(error <= 1e-12, "{sigma:?}: {fast} against {scan}");
            }
        }
        // the axes and the exact directions of lines
        for line in region.lines() {
            let sigma = [0.01 * line.normal[0], 0.01 * line.normal[1]];
            let (fast, scan) = (region.gauge(sigma), region.gauge_by_scan(sigma));
            assert!(
                fast == scan || (fast - scan).abs() <= 1e-14 * scan,
                "{sigma:?}"
            );
        }
    }
    eprintln!("worst relative difference {worst:e}");
}
