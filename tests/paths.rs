//! Tray paths through via points (issue 14): the single segment is the
//! straight planner's stream, stop-and-go is the composition of rest-to-rest
//! profiles, blends stay within their radius with an admissible
//! acceleration at every tick, and a blended corner is faster.

use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use waiter::carried::Carried;
use waiter::path::{plan_path, profile_request, PathLimits, PathObject, TrayPath};
use waiter::plan::{plan, PlanRequest, PlanSettings};
use waiter::profile::plan_profile;
use waiter::robot::Robot;
use waiter_mintime::Method;
use waiter_stability::{LimitSettings, TrayLimits, TrayMotion};

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");

/// Every row of a reference stream (`t, q1..q7, dq1..dq7`) against the plan.
fn assert_stream_matches(plan: &waiter::plan::Plan, file: &str) {
    let text = std::fs::read_to_string(format!("{DATA}/{file}")).unwrap();
    let mut rows = 0;
    for line in text.lines().skip(1) {
        let values: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        let tick = (values[0] * 1000.0).round() as usize;
        let (q, dq) = (plan.position(tick), plan.velocity(tick));
        for i in 0..7 {
            assert!(
                (q[i] - values[1 + i]).abs() <= 1e-12 && (dq[i] - values[8 + i]).abs() <= 1e-12,
                "{file}, tick {tick}, joint {}: {} {} vs {} {}",
                i + 1,
                q[i],
                dq[i],
                values[1 + i],
                values[8 + i]
            );
        }
        rows += 1;
    }
    assert!(rows > 200, "{file}: {rows} rows");
    let last: f64 = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(plan.ticks(), (last * 1000.0).round() as usize + 1, "{file}");
}

#[test]
fn a_single_segment_path_is_the_straight_planners_stream() {
    let robot = Robot::panda().unwrap();
    let mut request = PlanRequest::paper_default().unwrap();
    let settings = PlanSettings::default();
    assert_stream_matches(
        &plan(&robot, &request, &settings).unwrap(),
        "straight_default.csv",
    );
    request.points = vec![[0.25, 0.15, 0.0]];
    assert_stream_matches(
        &plan(&robot, &request, &settings).unwrap(),
        "straight_diag.csv",
    );
}

struct Setup {
    carried: Carried,
    settings: LimitSettings,
}

impl Setup {
    fn plywood() -> Self {
        let payload = waiter::stability::load_payload(None).unwrap();
        let settings = LimitSettings::default();
        Self {
            carried: Carried::payload(&payload, 0.0, &settings).unwrap(),
            settings,
        }
    }

    /// The payload's +x along the base-frame heading `heading` (rad): the
    /// first segment's horizontal direction.
    fn object(&self, heading: f64) -> PathObject<'_> {
        let (sin, cos) = heading.sin_cos();
        PathObject {
            carried: &self.carried,
            base_to_payload: [[cos, sin, 0.0], [-sin, cos, 0.0], [0.0, 0.0, 1.0]],
            first_direction: [1.0, 0.0],
        }
    }

    /// The limits of `objects` (the payload's +x along base +x for
    /// `[self.object(0.0)]`, the first leg of the tests' corners).
    fn limits<'a>(&'a self, objects: &'a [PathObject<'a>], velocity: f64) -> PathLimits<'a> {
        PathLimits {
            objects,
            margin: self.settings.margin,
            gravity: self.settings.gravity,
            overrides: (None, None),
            settings: &self.settings,
            velocity,
            jerk: 9.0,
            order: 3,
            method: Method::MinimumTime,
            effort_weight: None,
            scale: 1.0,
            tilt: None,
            higher: &[],
        }
    }
}

fn corner(blend: f64, velocity: f64) -> (TrayPath, f64) {
    let setup = Setup::plywood();
    let objects = [setup.object(0.0)];
    let limits = setup.limits(&objects, velocity);
    let points = [Vector3::new(0.25, 0.0, 0.0), Vector3::new(0.25, 0.25, 0.0)];
    let path = plan_path(Vector3::zeros(), &points, blend, &limits).unwrap();
    let saving = 1.0 - path.duration() / path.stop_and_go_duration();
    (path, saving)
}

/// The smallest distance of the planned path from `via`, sampled at 10 kHz.
fn deviation(path: &TrayPath, via: Vector3<f64>) -> f64 {
    let n = (path.duration() * 1e4).ceil() as usize;
    (0..=n)
        .map(|k| (path.position(path.duration() * k as f64 / n as f64) - via).norm())
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn a_blended_right_angle_beats_stop_and_go() {
    for (velocity, blend, target) in [(0.3, 0.03, 0.15), (0.6, 0.05, 0.30)] {
        let (path, saving) = corner(blend, velocity);
        let via = path.points()[1];
        let d = deviation(&path, via);
        println!(
            "V = {velocity}, R = {blend}: blended {:.4} s, stop-and-go {:.4} s, {:.1}% shorter, passes {:.4} m from the via point",
            path.duration(),
            path.stop_and_go_duration(),
            100.0 * saving,
            d
        );
        assert!(saving >= target, "V = {velocity}: {saving}");
        assert!(d <= blend * (1.0 + 1e-6), "{d}");
    }
}

#[test]
fn stop_and_go_is_the_composition_of_rest_to_rest_profiles() {
    let setup = Setup::plywood();
    let objects = [setup.object(0.0)];
    let limits = setup.limits(&objects, 0.3);
    let points = [
        Vector3::new(0.2, 0.0, 0.0),
        Vector3::new(0.2, 0.2, 0.05),
        Vector3::new(0.0, 0.3, 0.05),
    ];
    let path = plan_path(Vector3::new(0.3, 0.0, 0.5), &points, 0.0, &limits).unwrap();
    let mut start = 0.0;
    let mut from = Vector3::zeros();
    for (i, (segment, to)) in path.segments().iter().zip(points).enumerate() {
        // each segment: the rest-to-rest minimum time along its own
        // direction, at its own caps, starting when the previous one stops
        let d = to - from;
        assert!((segment.direction - d / d.norm()).norm() < 1e-15, "{i}");
        assert!((segment.length - d.norm()).abs() < 1e-15, "{i}");
        let caps = limits.along(&segment.direction, i == 0).unwrap();
        assert_eq!(segment.limits, caps, "{i}");
        let own = plan_profile(
            &profile_request(3, segment.length, 0.3, 9.0, caps),
            Method::MinimumTime,
            None,
        )
        .unwrap();
        assert_eq!(
            segment.solution.profile.durations(),
            own.profile.durations()
        );
        assert_eq!(segment.start_time, start, "{i}");
        start += own.duration();
        from = to;
    }
    assert!((path.duration() - start).abs() < 1e-15);
    assert_eq!(path.duration(), path.stop_and_go_duration());
    // the tray rests at each via point
    for (k, via) in path.points()[1..].iter().enumerate() {
        let t = path.segments()[k].end_time();
        let s = path.state_at(t);
        assert!((s.position - via).norm() < 1e-12, "{k}");
        assert!(
            s.velocity.norm() < 1e-12 && s.acceleration.norm() < 1e-12,
            "{k}"
        );
    }
}

#[test]
fn a_vertical_component_scales_the_limits_with_effective_gravity() {
    let setup = Setup::plywood();
    let objects = [setup.object(0.0)];
    let limits = setup.limits(&objects, 0.3);
    let g = setup.settings.gravity;
    let level = limits.along(&Vector3::x(), true).unwrap();
    for dz in [-0.3, -0.1, 0.1, 0.3] {
        let u = Vector3::new(1.0, 0.0, dz).normalize();
        let caps = limits.along(&u, true).unwrap();
        // at the speed-up and braking caps the payload is exactly at its
        // margin: the tipping usage of a = A u (resp. -B u) is 0.7
        for (a, name) in [
            (u * caps.speed_up, "speed-up"),
            (-u * caps.braking, "braking"),
        ] {
            let state = setup
                .carried
                .balance
                .evaluate(&TrayMotion::level(a.into(), g))
                .unwrap();
            let usage = state.tipping_usage.max(state.sliding_usage.unwrap_or(0.0));
            assert!((usage - 0.7).abs() < 1e-12, "dz {dz} {name}: {usage}");
        }
        // rising, speeding up presses the payload down: its horizontal part
        // may exceed the level limit; braking lifts it: below. Falling the
        // other way round.
        let h = u.x.hypot(u.y);
        let (up, down) = (caps.speed_up * h, caps.braking * h);
        if dz > 0.0 {
            assert!(up > level.speed_up && down < level.braking, "dz {dz}");
        } else {
            assert!(up < level.speed_up && down > level.braking, "dz {dz}");
        }
    }
    // straight down: only the vertical cap, margin * g
    let caps = limits.along(&-Vector3::z(), true).unwrap();
    assert_eq!(
        caps,
        TrayLimits {
            speed_up: 0.7 * g,
            braking: 0.7 * g
        }
    );
}

/// Random paths (fixed seed): every blend within its radius, the
/// acceleration admissible and the speed within the cap at every tick,
/// every layer below the jerk continuous.
#[test]
fn random_paths_keep_their_blends_and_the_payload() {
    let setup = Setup::plywood();
    let balance = setup.carried.balance.clone();
    let config = Config {
        cases: 48,
        failure_persistence: None,
        ..Config::default()
    };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[14; 32]);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let leg = (
        0.05f64..0.3,
        -std::f64::consts::PI..std::f64::consts::PI,
        -0.05f64..0.05,
    );
    let strategy = (
        proptest::collection::vec(leg, 2..5),
        0.0f64..0.05,
        0.1f64..0.5,
    );
    runner
        .run(&strategy, |(legs, blend, velocity)| {
            let objects = [setup.object(legs[0].1)];
            let limits = setup.limits(&objects, velocity);
            let mut points = Vec::new();
            let mut at = Vector3::zeros();
            for (length, heading, dz) in legs {
                at += Vector3::new(length * heading.cos(), length * heading.sin(), dz);
                points.push(at);
            }
            let path = plan_path(Vector3::zeros(), &points, blend, &limits).unwrap();
            prop_assert!(path.duration() <= path.stop_and_go_duration() + 1e-12);
            for via in &path.points()[1..path.points().len() - 1] {
                let d = deviation(&path, *via);
                // sampled at 10 kHz here, at 1 kHz and the knots by the
                // search: a micrometre apart at most
                prop_assert!(d <= blend + 1e-6, "deviation {} > {}", d, blend);
            }
            let largest_cap = path
                .segments()
                .iter()
                .map(|s| s.limits.speed_up.max(s.limits.braking))
                .fold(0.0, f64::max);
            let dt = 1e-3;
            let ticks = (path.duration() / dt).ceil() as usize;
            let mut previous = path.state_at(0.0);
            for k in 0..=ticks {
                let t = (k as f64 * dt).min(path.duration());
                let s = path.state_at(t);
                prop_assert!(s.velocity.norm() <= velocity * (1.0 + 1e-6));
                let r = &limits.objects[0].base_to_payload;
                let a = s.acceleration;
                let local = [
                    r[0][0] * a.x + r[0][1] * a.y,
                    r[1][0] * a.x + r[1][1] * a.y,
                    a.z,
                ];
                let state = balance.evaluate(&TrayMotion::level(local, 9.81)).unwrap();
                // exact for order 3: the search checks every knot, and the
                // admissible set is convex
                prop_assert!(
                    state.within(0.7 * (1.0 + 1e-9)).is_ok(),
                    "t {}: {:?}",
                    t,
                    state
                );
                // continuity: over one tick each layer moves by at most its
                // derivative's bound (the jerk of two segments is 2 J)
                let step = (t - previous_time(k, dt, path.duration())).abs();
                prop_assert!(
                    (s.acceleration - previous.acceleration).norm() <= 2.0 * 9.0 * step + 1e-9
                );
                prop_assert!(
                    (s.velocity - previous.velocity).norm() <= 2.0 * largest_cap * step + 1e-9
                );
                previous = s;
            }
            // at rest at the end, on the last point
            let end = path.state_at(path.duration());
            prop_assert!((end.position - path.points()[path.points().len() - 1]).norm() < 1e-12);
            prop_assert!(end.velocity.norm() < 1e-12);
            Ok(())
        })
        .unwrap();
}

fn previous_time(k: usize, dt: f64, duration: f64) -> f64 {
    (k.saturating_sub(1) as f64 * dt).min(duration)
}

#[test]
fn a_blended_corner_with_a_rise_plans_streams_and_verifies() {
    let robot = Robot::panda().unwrap();
    let mut request = PlanRequest::paper_default().unwrap();
    request.points = vec![[0.0, 0.2, 0.0], [0.15, 0.2, 0.05]];
    request.blend = 0.03;
    let blended = plan(&robot, &request, &PlanSettings::default()).unwrap();
    request.blend = 0.0;
    let stopping = plan(&robot, &request, &PlanSettings::default()).unwrap();
    let (b, s) = (
        blended.verification.via_deviation_m[0],
        stopping.verification.via_deviation_m[0],
    );
    println!(
        "blended {:.3} s (passes {b:.4} m from the via point), stop-and-go {:.3} s ({s:.2e} m)",
        blended.duration(),
        stopping.duration()
    );
    assert!(blended.duration() < stopping.duration());
    assert!(b <= 0.03 + 5e-4 && s <= 5e-4);
    assert!(blended.verification.balance.max_tipping_usage <= blended.verification.balance.bound);
    assert_eq!(blended.path.segments().len(), 2);
    assert!((stopping.path.stop_and_go_duration() - stopping.path.duration()).abs() < 1e-15);
}
