//! Tilting the tray like a waiter: the issue's figures (at most 0.65x and
//! 0.75x of the level plan's duration), the tray's pose against the load
//! it compensates, the rotation terms in the payload's balance, and an
//! independent rigid-body engine (rapier3d): the plywood-equivalent block
//! and a tall glass stay up on the tilting tray and fall over when the
//! same centre-of-mass motion is carried on a level tray.

mod common;

use std::sync::OnceLock;

use common::rapier::{carry, plywood_equivalent, Body, Outcome, GRAVITY, SLID, TIPPED};
use nalgebra::{Matrix3, Vector3};
use waiter::error::WaiterError;
use waiter::plan::{plan, Plan, PlanRequest, PlanSettings};
use waiter::robot::Robot;
use waiter::tilt::{Tilt, JOINT_USAGE_TARGET};
use waiter_stability::{LimitSettings, Payload, TrayMotion};

fn robot() -> &'static Robot {
    static ROBOT: OnceLock<Robot> = OnceLock::new();
    ROBOT.get_or_init(|| Robot::panda().unwrap())
}

use common::rapier::payload;

/// The default move at V = 1 m/s and jerk `jerk`, with the tray tilting.
fn request(name: &str, jerk: f64) -> PlanRequest {
    PlanRequest {
        payload: payload(name),
        velocity: 1.0,
        jerk,
        order: 5,
        tilt: Some(Tilt::default()),
        ..PlanRequest::paper_default().unwrap()
    }
}

fn tilted(name: &str, jerk: f64) -> Plan {
    plan(robot(), &request(name, jerk), &PlanSettings::default()).unwrap()
}

fn plywood_30() -> &'static Plan {
    static PLAN: OnceLock<Plan> = OnceLock::new();
    PLAN.get_or_init(|| tilted("plywood-block", 30.0))
}

fn plywood_9() -> &'static Plan {
    static PLAN: OnceLock<Plan> = OnceLock::new();
    PLAN.get_or_init(|| tilted("plywood-block", 9.0))
}

fn flute_9() -> &'static Plan {
    static PLAN: OnceLock<Plan> = OnceLock::new();
    PLAN.get_or_init(|| tilted("flute", 9.0))
}

fn level_duration(name: &str, jerk: f64) -> f64 {
    let level = PlanRequest {
        tilt: None,
        order: 3,
        ..request(name, jerk)
    };
    plan(robot(), &level, &PlanSettings::default())
        .unwrap()
        .duration()
}

/// The durations (s) the grid search gave before issue 25 (every candidate
/// planned, streamed and verified; 211 plans for the default move at J =
/// 30): the screened search must be as fast or faster on every case.
/// Streams last whole ticks, so the comparison is exact.
const GRID_SEARCH: GridDurations = GridDurations {
    plywood_30: 1.108,
    plywood_9: 1.215,
    flute_9: 1.201,
    via_path: 1.408,
    directions: [0.955, 1.003, 0.905, 0.911, 1.041, 1.046],
};

struct GridDurations {
    plywood_30: f64,
    plywood_9: f64,
    flute_9: f64,
    via_path: f64,
    directions: [f64; 6],
}

/// `duration` no longer than the grid search's `grid` (to a tick's
/// rounding).
fn no_slower_than_the_grid(what: &str, duration: f64, grid: f64) {
    assert!(
        duration <= grid + 1e-9,
        "{what}: {duration} s against the grid search's {grid} s"
    );
}

#[test]
fn the_tilted_default_move_takes_at_most_065x_and_075x_of_the_level_plan() {
    for (jerk, plan, bound, grid) in [
        (30.0, plywood_30(), 0.65, GRID_SEARCH.plywood_30),
        (9.0, plywood_9(), 0.75, GRID_SEARCH.plywood_9),
    ] {
        no_slower_than_the_grid(&format!("plywood, J = {jerk}"), plan.duration(), grid);
        let level = level_duration("plywood-block", jerk);
        let report = plan.tilt.as_ref().unwrap();
        // the report's level duration is the level plan's
        assert_eq!(report.level_duration, Some(level));
        let ratio = plan.duration() / level;
        eprintln!(
            "J = {jerk}: tilted {:.3} s, level {level:.3} s, ratio {ratio:.3}; {:?}; compensation \
             {}, jerk {}, snap {:.1}, crackle {:.0}, tilt {:.4} rad, {} plans streamed, {} \
             screened",
            plan.duration(),
            report.binding,
            report.compensation,
            report.jerk,
            report.snap,
            report.crackle,
            report.max_rad,
            report.evaluations,
            report.screened
        );
        // a handful of full plans: the rest screened
        assert!(report.evaluations <= 4, "{report:?}");
        assert!(
            report.screened >= 10 && report.screened <= 120,
            "{report:?}"
        );
        assert!(ratio <= bound, "J = {jerk}: {ratio}");
        // verified with every joint inside its limits (and the search's
        // target), the tray within its tilt cap
        let usage = &plan.verification.joint_limit_usage;
        for values in [&usage.velocity, &usage.acceleration, &usage.jerk] {
            for &u in values.iter() {
                assert!(u <= JOINT_USAGE_TARGET, "{usage:?}");
            }
        }
        assert!(report.max_rad <= 0.35 + 1e-3 && report.max_rad > 0.1);
        assert!(report.binding.usage <= 1.0 && report.binding.usage > 0.9);
        assert!(plan.verification.balance.max_tipping_usage <= plan.verification.balance.bound);
        // the profile is order 5 within the user's caps
        assert_eq!(plan.solution.profile.order(), 5);
        assert!(report.jerk <= jerk);
        assert!(plan.solution.reached.velocity <= 1.0 + 1e-12);
    }
}

#[test]
fn a_tall_glass_is_carried_tilted_and_verified() {
    let plan = flute_9();
    let report = plan.tilt.as_ref().unwrap();
    let level = level_duration("flute", 9.0);
    eprintln!(
        "flute, J = 9: tilted {:.3} s, level {level:.3} s, ratio {:.3}; {:?}; compensation {}, \
         tilt {:.4} rad, tipping {:.3}, sliding {:?}",
        plan.duration(),
        plan.duration() / level,
        report.binding,
        report.compensation,
        report.max_rad,
        plan.verification.balance.max_tipping_usage,
        plan.verification.balance.max_sliding_usage,
    );
    // the glass's own limit is much higher than the plywood's (b / h = 0.2
    // against 0.088): the level plan is already fast, and the arm's
    // limits, not the glass, set the tilted plan's pace
    assert!(
        plan.duration() < level,
        "{} against {level}",
        plan.duration()
    );
    no_slower_than_the_grid("flute, J = 9", plan.duration(), GRID_SEARCH.flute_9);
    assert!(
        report.binding.constraint.starts_with("joint") || report.binding.constraint == "jerk cap"
    );
    let balance = &plan.verification.balance;
    assert!(balance.max_tipping_usage <= balance.bound);
    assert!(balance.max_sliding_usage.unwrap() <= balance.bound);
}

/// The path time of stream tick `k` (the reference starts at tick 1).
fn path_time(plan: &Plan, k: usize) -> f64 {
    (k.saturating_sub(1) as f64 * plan.period * plan.time_scale).min(plan.path.duration())
}

#[test]
fn the_tray_tilts_with_the_load_about_the_centre_of_mass() {
    for plan in [plywood_9(), flute_9()] {
        let chain = robot().working_chain();
        let tilt = plan.tilt_reference.unwrap();
        let report = plan.tilt.as_ref().unwrap();
        let c = tilt.centre_of_mass;
        let (mut worst_angle, mut worst_centre) = (0.0f64, 0.0f64);
        for k in 0..plan.ticks() {
            let t = path_time(plan, k);
            let tip = chain.tip_frame(plan.position(k)).unwrap();
            // the tray normal against the planned load's direction, turned
            // by the compensation's share of its angle, about the same axis
            let a = plan.path.state_at(t).acceleration;
            let load = Vector3::new(a.x, a.y, a.z + GRAVITY);
            let phi = load.xy().norm().atan2(load.z);
            let normal = tip.rotation.column(2).into_owned();
            let tilt_angle = normal.xy().norm().atan2(normal.z);
            worst_angle = worst_angle.max((tilt_angle - report.compensation * phi).abs());
            if phi > 0.01 {
                // the normal leans the same way as the load
                assert!(normal.xy().dot(&load.xy()) > 0.0, "tick {k}");
            }
            // the centre of mass stays on the path: the tray origin plus
            // the turned offset, less the offset at the start
            let centre = tip.translation + tip.rotation * c - plan.start_rotation * c;
            worst_centre = worst_centre.max((centre - plan.path.position(t)).norm());
        }
        eprintln!("tilt against the load: {worst_angle:.2e} rad; centre of mass off the path: {worst_centre:.2e} m");
        // within the verification's orientation and position tolerances
        assert!(worst_angle <= 0.1f64.to_radians(), "{worst_angle}");
        assert!(worst_centre <= 5e-4 + 1e-9, "{worst_centre}");
    }
}

/// The rotation increment's vector (world frame): `log(b a^T)`, from the
/// unit quaternion, `2 atan2(|v|, w) v / |v|` (accurate at small angles).
fn rotation_vector(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Vector3<f64> {
    let q = nalgebra::UnitQuaternion::from_matrix(&(b * a.transpose()));
    let (v, w) = (q.imag(), q.w);
    let s = v.norm();
    if s == 0.0 {
        Vector3::zeros()
    } else {
        v * (2.0 * s.atan2(w) / s)
    }
}

#[test]
fn the_rotation_terms_are_in_the_payload_check() {
    for (plan, name) in [(plywood_9(), "plywood-block"), (flute_9(), "flute")] {
        let chain = robot().working_chain();
        let poses: Vec<_> = (0..plan.ticks())
            .map(|k| chain.tip_frame(plan.position(k)).unwrap())
            .collect();
        let balance = payload(name).balance(&LimitSettings::default()).unwrap();
        let dt = plan.period;
        let trace = plan.load_trace(robot()).unwrap();
        let (mut with, mut without, mut worst) = (0.0f64, 0.0f64, 0.0f64);
        for k in 1..poses.len() - 1 {
            let a = (poses[k + 1].translation - 2.0 * poses[k].translation
                + poses[k - 1].translation)
                / (dt * dt);
            let ahead = rotation_vector(&poses[k].rotation, &poses[k + 1].rotation);
            let behind = rotation_vector(&poses[k - 1].rotation, &poses[k].rotation);
            let (w, al) = ((ahead + behind) / (2.0 * dt), (ahead - behind) / (dt * dt));
            let r = poses[k].rotation * plan.in_tray;
            let rows = [
                [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
                [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
                [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
            ];
            let rotating = TrayMotion::from_world(&rows, a.into(), w.into(), al.into(), GRAVITY);
            // the tray origin's acceleration with the rotation dropped:
            // the motion a rigid translation of the same frame would have
            let frozen = TrayMotion::from_world(&rows, a.into(), [0.0; 3], [0.0; 3], GRAVITY);
            let u = balance.evaluate(&rotating).unwrap().tipping_usage;
            worst = worst.max((u - trace[k].tipping_usage).abs());
            with = with.max(u);
            without = without.max(balance.evaluate(&frozen).unwrap().tipping_usage);
        }
        eprintln!("{name}: tipping usage with the rotation terms {with:.3}, without {without:.3}");
        // the plan's own trace is this computation
        assert!(worst < 1e-6, "{worst}");
        assert!(with <= plan.verification.balance.bound);
        // dropping them misjudges the payload: the tray origin's
        // acceleration alone differs from the centre of mass's by
        // al x c + w x (w x c), and the inertia's moment is gone
        assert!((with - without).abs() > 0.05, "{with} {without}");
    }
}

#[test]
fn bad_tilt_requests_get_typed_errors() {
    let settings = PlanSettings::default();
    let refused = |request: PlanRequest, name: &str| match plan(robot(), &request, &settings) {
        Err(WaiterError::InvalidArgument { name: got, .. }) => assert_eq!(got, name),
        other => panic!("{name}: {:?}", other.map(|p| p.duration())),
    };
    let with_tilt = |tilt: Tilt| PlanRequest {
        tilt: Some(tilt),
        ..request("plywood-block", 9.0)
    };
    refused(
        PlanRequest {
            order: 3,
            ..request("plywood-block", 9.0)
        },
        "order",
    );
    refused(
        PlanRequest {
            order: 4,
            ..request("plywood-block", 9.0)
        },
        "order",
    );
    for bad in [0.0, -0.1, f64::NAN, f64::INFINITY, 1.0, 1e300] {
        refused(
            with_tilt(Tilt {
                max_tilt: bad,
                ..Tilt::default()
            }),
            "max_tilt",
        );
    }
    for bad in [0.0, 1.5, f64::NAN] {
        refused(
            with_tilt(Tilt {
                compensation: Some(bad),
                ..Tilt::default()
            }),
            "compensation",
        );
    }
    refused(
        with_tilt(Tilt {
            snap: Some(-1.0),
            ..Tilt::default()
        }),
        "snap",
    );
    refused(
        with_tilt(Tilt {
            crackle: Some(f64::NAN),
            ..Tilt::default()
        }),
        "crackle",
    );
    refused(
        PlanRequest {
            method: waiter_mintime::Method::Optimize,
            ..request("plywood-block", 9.0)
        },
        "method",
    );
    // trials alone: no centre of mass to turn about, no rotation terms
    let trials_only = Payload::from_json(
        r#"{"name": "trials only", "tipping_trials": {"backward": [0.09], "forward": [0.06]}}"#,
    )
    .unwrap();
    refused(
        PlanRequest {
            payload: trials_only,
            ..request("plywood-block", 9.0)
        },
        "payload",
    );
}

#[test]
fn a_tilted_path_through_a_via_point_verifies() {
    let request = PlanRequest {
        points: vec![[0.0, 0.2, 0.0], [0.15, 0.2, 0.05]],
        velocity: 0.6,
        tilt: Some(Tilt {
            compensation: Some(1.0),
            ..Tilt::default()
        }),
        ..request("plywood-block", 9.0)
    };
    let plan = plan(robot(), &request, &PlanSettings::default()).unwrap();
    let report = plan.tilt.as_ref().unwrap();
    let level = report.level_duration.unwrap();
    eprintln!(
        "via path: tilted {:.3} s, level {level:.3} s, via deviation {:?}, {:?}",
        plan.duration(),
        plan.verification.via_deviation_m,
        report.binding
    );
    assert!(
        plan.duration() < 0.85 * level,
        "{} against {level}",
        plan.duration()
    );
    no_slower_than_the_grid("via path", plan.duration(), GRID_SEARCH.via_path);
    assert_eq!(plan.path.segments().len(), 2);
    assert!(plan.verification.via_deviation_m[0] <= 0.03 + 5e-4);
    // the blend overlaps the segments
    assert!(plan.path.duration() < plan.path.stop_and_go_duration());
}

#[test]
fn rapier_the_objects_stay_up_on_the_tilting_tray_and_fall_over_on_a_level_one() {
    let flute = Body::Cylinder {
        radius: 0.025,
        height: 0.25,
    };
    for (name, body, mu, plan) in [
        ("plywood", plywood_equivalent(), 1.5, plywood_9()),
        ("plywood (J = 30)", plywood_equivalent(), 1.5, plywood_30()),
        ("flute", flute, 0.5, flute_9()),
    ] {
        let duration = plan.path.duration();
        let tilting = carry(body, mu, &plan.in_tray, duration, |t| plan.tray_pose(t));
        // the same centre-of-mass path on a level tray: the tray origin is
        // the path itself
        let level = carry(body, mu, &plan.in_tray, duration, |t| {
            (plan.path.position(t), plan.start_rotation)
        });
        let peak = (0..=1000)
            .map(|k| {
                plan.path
                    .state_at(duration * k as f64 / 1000.0)
                    .acceleration
                    .norm()
            })
            .fold(0.0, f64::max);
        eprintln!(
            "{name}: peak acceleration {peak:.2} m/s^2; tilting tray: {:?} (largest turn {:.4} rad, slip {:.2e} m), level tray: {:?}",
            tilting.0, tilting.1, tilting.2, level.0
        );
        assert_eq!(tilting.0, Outcome::Stays, "{name}");
        assert_eq!(level.0, Outcome::Tips, "{name}");
        // well inside the thresholds on the tilting tray
        assert!(
            tilting.1 < 0.5 * TIPPED && tilting.2 < 0.5 * SLID,
            "{name}: {tilting:?}"
        );
    }
}

/// Random moves in every horizontal direction, rising or falling a few
/// centimetres (a fixed seed; the snap and crackle capped so that each
/// search is short): each verifies, ends at rest on its point with the tray
/// level, keeps the joints within the search's target and the tilt within
/// its cap, and leans the tray into the acceleration at every tick.
#[test]
fn tilted_moves_in_every_direction_verify_and_lean_into_the_acceleration() {
    let mut rng = waiter_testkit::Rng::new(waiter_testkit::DEFAULT_SEED);
    let chain = robot().working_chain();
    for case in 0..6 {
        let heading = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
        let length = rng.uniform(0.1, 0.25);
        let rise = rng.uniform(-0.05, 0.05);
        let point = [length * heading.cos(), length * heading.sin(), rise];
        let request = PlanRequest {
            points: vec![point],
            velocity: rng.uniform(0.5, 1.0),
            jerk: rng.uniform(9.0, 30.0),
            tilt: Some(Tilt {
                compensation: Some(1.0),
                snap: Some(100.0),
                crackle: Some(1e5),
                ..Tilt::default()
            }),
            ..request("plywood-block", 9.0)
        };
        let plan = plan(robot(), &request, &PlanSettings::default())
            .unwrap_or_else(|e| panic!("case {case} {point:?}: {e}"));
        let report = plan.tilt.as_ref().unwrap();
        assert!(report.max_rad <= 0.35 + 1e-3, "case {case}");
        assert!(
            report.joint_binding.usage <= JOINT_USAGE_TARGET,
            "case {case}"
        );
        // the end: at rest on the point, level
        let last = chain.tip_frame(plan.position(plan.ticks() - 1)).unwrap();
        let end = plan.path.points()[0] + Vector3::from(point);
        assert!((last.translation - end).norm() < 5e-4, "case {case}");
        let n = last.rotation.column(2);
        assert!(n.x.hypot(n.y).atan2(n.z) < 1e-3, "case {case}");
        // the lean, tick by tick
        let mut leaned = 0;
        for k in 0..plan.ticks() {
            let a = plan.path.state_at(path_time(&plan, k)).acceleration;
            if a.xy().norm() < 0.3 {
                continue;
            }
            let normal = chain
                .tip_frame(plan.position(k))
                .unwrap()
                .rotation
                .column(2)
                .into_owned();
            let cos = normal.xy().dot(&a.xy()) / (normal.xy().norm() * a.xy().norm());
            assert!(cos > 0.999, "case {case} tick {k}: {cos}");
            leaned += 1;
        }
        assert!(leaned > 100, "case {case}: {leaned}");
        eprintln!(
            "case {case}: {point:.3?}, {:.3} s against {:.3} s level, tilt {:.3} rad, {} ({:.3})",
            plan.duration(),
            report.level_duration.unwrap_or(f64::NAN),
            report.max_rad,
            report.binding.constraint,
            report.binding.usage
        );
        no_slower_than_the_grid(
            &format!("case {case}"),
            plan.duration(),
            GRID_SEARCH.directions[case],
        );
    }
}

/// Issue 25: `--tilt` is never slower than not tilting. The stock tall
/// glass at J = 9 is faster level (its level plan is returned); at J = 30
/// the level tray does not verify at full caps, and the fitted level plan
/// is the one to beat.
#[test]
fn a_tilting_request_is_never_slower_than_the_level_plan() {
    let settings = PlanSettings::default();
    for jerk in [9.0, 30.0] {
        let tilted_request = request("tall-glass", jerk);
        let level_request = PlanRequest {
            tilt: None,
            order: 3,
            ..tilted_request.clone()
        };
        let level = waiter::plan::plan_fit(robot(), &level_request, &settings, |_| {}).unwrap();
        let tilted = waiter::plan::plan_fit(robot(), &tilted_request, &settings, |_| {}).unwrap();
        eprintln!(
            "tall glass, J = {jerk}: --tilt {:.3} s ({}), level {:.3} s (fit scale {:.3})",
            tilted.duration(),
            if tilted.tilt_declined.is_some() {
                "the level plan"
            } else {
                "tilted"
            },
            level.duration(),
            level.fit_scale
        );
        assert!(
            tilted.duration() <= level.duration() + 1e-9,
            "J = {jerk}: {} against {}",
            tilted.duration(),
            level.duration()
        );
        match (&tilted.tilt, &tilted.tilt_declined) {
            (Some(report), None) => {
                // the level tray's duration is the fitted one's when it
                // needed fitting
                assert_eq!(report.level_duration, Some(level.duration()), "J = {jerk}");
            }
            (None, Some(declined)) => {
                assert_eq!(tilted.duration(), level.duration(), "J = {jerk}");
                assert!(declined.tilted_duration >= declined.level_duration);
            }
            other => panic!("J = {jerk}: {other:?}"),
        }
    }
    // at J = 30 the level tray needs fitting, and plain `plan` says so
    let report = plan(robot(), &request("tall-glass", 30.0), &settings)
        .unwrap()
        .tilt
        .unwrap();
    assert_eq!(report.level_duration, None);
}

/// A new user's findings on the screened search (issue 25): requests whose
/// level plan does not verify at full caps are searched, not refused; an
/// unreachable move says so; a larger tilt cap is never slower; a long path
/// is not declined for the search's budget.
#[test]
fn the_search_answers_where_the_level_tray_cannot() {
    let settings = PlanSettings::default();
    // straight up at V = 1, J = 30: the level tray exceeds a joint limit,
    // and the tilting candidates, pruned against it at first, are searched
    let up = PlanRequest {
        points: vec![[0.0, 0.0, 0.2]],
        ..request("plywood-block", 30.0)
    };
    let level_up = PlanRequest {
        tilt: None,
        order: 3,
        ..up.clone()
    };
    assert!(matches!(
        plan(robot(), &level_up, &settings),
        Err(WaiterError::Verification(_))
    ));
    let tilted = plan(robot(), &up, &settings).unwrap();
    let report = tilted.tilt.as_ref().unwrap();
    assert_eq!(report.level_duration, None, "{report:?}");
    // with --fit, the fitted level plan when it is faster
    let fitted = waiter::plan::plan_fit(robot(), &up, &settings, |_| {}).unwrap();
    assert!(fitted.duration() <= tilted.duration() + 1e-9);
    // out of reach: the level plan's reason, exit 3
    let far = PlanRequest {
        points: vec![[1.5, 0.0, 0.0]],
        ..request("plywood-block", 9.0)
    };
    match plan(robot(), &far, &settings) {
        Err(e @ WaiterError::Unreachable { .. }) => assert_eq!(e.exit_code(), 3),
        other => panic!("{:?}", other.map(|p| p.duration())),
    }
    // a larger tilt cap never makes the default move slower
    let mut last = f64::INFINITY;
    for max_tilt in [0.2, 0.26, 0.35, 0.45, 0.6, std::f64::consts::FRAC_PI_4] {
        let r = PlanRequest {
            tilt: Some(Tilt {
                max_tilt,
                ..Tilt::default()
            }),
            ..request("plywood-block", 30.0)
        };
        let d = plan(robot(), &r, &settings).unwrap().duration();
        assert!(d <= last + 1e-9, "max_tilt {max_tilt}: {d} after {last}");
        last = d;
    }
    // a 3 s path through two via points: screened past the budget's share of
    // streamed ticks, its winner still streamed and verified
    let long = PlanRequest {
        points: vec![[0.0, 0.2, 0.0], [0.15, 0.25, 0.05], [0.2, 0.05, 0.05]],
        velocity: 0.8,
        ..request("plywood-block", 20.0)
    };
    let p = plan(robot(), &long, &settings).unwrap();
    let report = p.tilt.as_ref().expect("tilted, not declined");
    let level = report.level_duration.unwrap();
    assert!(
        p.duration() < 0.8 * level,
        "{} against {level}",
        p.duration()
    );
}
