//! Issue 26 against rapier3d, on a level tray speeding up at 0.9x and 1.1x
//! of the model's limits: an uncertain payload's robust limit (the box
//! whose centre of mass may sit anywhere in `c +- [dx, dy, dz]`, carried at
//! its worst vertex: it stays, then tips; the nominal box stays at 1.1x),
//! and every object of the shipped tray at the limit the tray judges it by
//! (each stays at 0.9x and tips or slides at 1.1x).

mod common;

use common::rapier::{carry, carry_set, scaled, Body, Outcome, Placed, GRAVITY};
use nalgebra::{Matrix3, Vector3};
use rapier3d::prelude::CoefficientCombineRule;
use waiter_stability::{LimitSettings, Payload, Uncertainty};

/// A shipped tray file by name.
fn shipped(file: &str) -> waiter::tray::Tray {
    let path = format!("{}/robots/trays/{file}", env!("CARGO_MANIFEST_DIR"));
    waiter::tray::Tray::load(std::path::Path::new(&path)).unwrap()
}

/// The limit settings of the static limits themselves (margin 1) at
/// rapier's gravity.
fn exact() -> LimitSettings {
    LimitSettings {
        margin: 1.0,
        gravity: GRAVITY,
        ..LimitSettings::default()
    }
}

/// A level tray along +x: the acceleration `a` ramped up smoothly over
/// 0.1 s and held to 0.5 s, then ramped to a gentle braking (0.3 a, far
/// within the front edge's limit) until the tray is at rest; position (m)
/// and orientation at time `t`, integrated at 0.1 ms.
fn speeding_up(a: f64) -> impl Fn(f64) -> (Vector3<f64>, Matrix3<f64>) {
    let step = 1e-4;
    let smooth = |u: f64| {
        let u = u.clamp(0.0, 1.0);
        u * u * (3.0 - 2.0 * u)
    };
    let (mut x, mut v) = (0.0, 0.0);
    let mut positions = vec![0.0];
    for k in 0..30_000 {
        let t = k as f64 * step;
        let acceleration = if t < 0.5 {
            a * smooth(t / 0.1)
        } else if v > 0.0 {
            a - 1.3 * a * smooth((t - 0.5) / 0.1)
        } else {
            0.0
        };
        v = (v + acceleration * step).max(0.0);
        x += v * step;
        positions.push(x);
    }
    move |t: f64| {
        let k = ((t / step) as usize).min(positions.len() - 1);
        (Vector3::new(positions[k], 0.0, 0.0), Matrix3::identity())
    }
}

#[test]
fn rapier_tips_the_worst_vertex_where_the_robust_limit_says() {
    let (b, w, h) = (0.05, 0.03, 0.1);
    let (dx, dz) = (0.01, 0.02);
    let boxed = Payload::from_json(&format!(
        r#"{{"name": "box", "parts": [{{"box": {{"size": [{}, {}, {}]}}, "mass": 1.0, "position": [0, 0, {h}]}}]}}"#,
        2.0 * b,
        2.0 * w,
        2.0 * h
    ))
    .unwrap();
    let uncertain = boxed
        .with_uncertainty(Uncertainty {
            com: [dx, 0.0, dz],
            ..Uncertainty::default()
        })
        .unwrap();
    let exact = exact();
    let robust = uncertain
        .limits([1.0, 0.0], &exact)
        .unwrap()
        .limits
        .speed_up;
    assert!((robust - GRAVITY * (b - dx) / (h + dz)).abs() < 1e-9);
    // speeding up along +x tips the box backward, about its rear edge: the
    // worst centre of mass sits dx towards it and dz higher
    let worst = Body::Block {
        rear: b - dx,
        front: b + dx,
        side: w,
        height: h + dz,
    };
    let nominal = Body::Block {
        rear: b,
        front: b,
        side: w,
        height: h,
    };
    let run = |body: Body, share: f64| {
        carry(
            body,
            1.5,
            &Matrix3::identity(),
            2.5,
            speeding_up(share * robust),
        )
        .0
    };
    assert_eq!(run(worst, 0.9), Outcome::Stays);
    assert_eq!(run(worst, 1.1), Outcome::Tips);
    assert_eq!(run(nominal, 1.1), Outcome::Stays);
}

#[test]
fn rapier_agrees_with_every_object_of_the_shipped_tray() {
    let tray = shipped("two-glasses-and-block.json");
    let exact = exact();
    // along the tray's x: each object at its own static limit there
    let report = tray.limits([1.0, 0.0], &exact).unwrap();
    for (object, judged) in tray.objects.iter().zip(&report.objects) {
        let limit = judged.report.limits.speed_up;
        let mu = object.payload.friction().unwrap_or(1.5);
        let body = match object.payload.geometry().map(|g| g.parts()[0].shape) {
            // the plywood block as its balance condition sees it, at 3x
            // (rapier resolves a 21 mm footprint, not a 7 mm one; the same
            // static limits)
            _ if object.name == "block" => scaled(3.0),
            Some(waiter_stability::Shape::Cylinder { radius, height }) => {
                Body::Cylinder { radius, height }
            }
            other => panic!("{}: {other:?}", object.name),
        };
        let run = |share: f64| {
            carry(
                body,
                mu,
                &Matrix3::identity(),
                2.5,
                speeding_up(share * limit),
            )
            .0
        };
        assert_eq!(run(0.9), Outcome::Stays, "{} at 0.9x {limit}", object.name);
        assert_ne!(run(1.1), Outcome::Stays, "{} at 1.1x {limit}", object.name);
    }
}

/// rapier's body of a shipped object (the plywood block at `block_scale`
/// of its balance-equivalent block).
fn body_of(payload: &Payload, block_scale: f64) -> Body {
    match payload.geometry().map(|g| g.parts()[0].shape) {
        _ if payload.name() == "plywood block" || payload.name().contains("plywood") => {
            scaled(block_scale)
        }
        Some(waiter_stability::Shape::Cylinder { radius, height }) => {
            Body::Cylinder { radius, height }
        }
        Some(waiter_stability::Shape::Box { size }) => Body::Block {
            rear: 0.5 * size[0],
            front: 0.5 * size[0],
            side: 0.5 * size[1],
            height: 0.5 * size[2],
        },
        None => panic!("{}: no parts", payload.name()),
    }
}

/// Every object of `tray` as rapier carries it.
fn placed_set(tray: &waiter::tray::Tray, block_scale: f64) -> Vec<Placed> {
    tray.carried(&LimitSettings::default())
        .unwrap()
        .iter()
        .map(|c| Placed {
            body: body_of(&c.payload, block_scale),
            mass: c.payload.geometry().unwrap().mass(),
            mu: c.payload.friction().unwrap_or(1.5),
            at: c.offset,
            heading: c.heading,
        })
        .collect()
}

/// A tray of stacks in the payload folder `folder`, judged along the
/// tray's +x and carried by rapier speeding up at 0.9x and 1.1x of the
/// tightest static limit: everything stays, then the binding object (and
/// whatever stands on it) does not, and the others stay.
fn stack_agrees(text: &str, folder: &std::path::Path, rule: CoefficientCombineRule, binding: &str) {
    let tray = waiter::tray::Tray::from_json(text, folder).unwrap();
    let exact = exact();
    let report = tray.limits([1.0, 0.0], &exact).unwrap();
    assert_eq!(report.binding_speed_up, binding, "{report:?}");
    let limit = report.limits.speed_up;
    let set = placed_set(&tray, 3.0);
    let run = |share: f64| carry_set(&set, rule, 2.5, speeding_up(share * limit));
    let slow = run(0.9);
    let fast = run(1.1);
    eprintln!("{binding} at {limit}: 0.9x {slow:?}, 1.1x {fast:?}");
    for (i, o) in tray.objects.iter().enumerate() {
        assert_eq!(slow[i].0, Outcome::Stays, "{} at 0.9x {limit}", o.name);
        // the binding object goes, with what stands on it
        let carried_off = o.name == binding || o.on.as_deref() == Some(binding);
        assert_eq!(
            fast[i].0 != Outcome::Stays,
            carried_off,
            "{} at 1.1x {limit}: {:?}",
            o.name,
            fast[i]
        );
    }
}

#[test]
fn rapier_agrees_with_the_stacks() {
    let payloads = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/payloads"));
    // the shipped cup on its saucer: the cup slides on the saucer (0.3)
    // first, the saucer with the cup on it (0.5) later
    stack_agrees(
        r#"{"objects": [{"name": "saucer", "payload": "saucer.json", "position": [0, 0]},
            {"name": "cup", "payload": "cup.json", "on": "saucer", "position": [0, 0], "friction": 0.3}]}"#,
        payloads,
        CoefficientCombineRule::Min,
        "cup",
    );
    // a cup that holds (1.0): the saucer slides first, carrying the
    // cup's load too (its friction bounds the stack's mass, not its own)
    stack_agrees(
        r#"{"objects": [{"name": "saucer", "payload": "saucer.json", "position": [0, 0]},
            {"name": "cup", "payload": "cup.json", "on": "saucer", "position": [0, 0], "friction": 1.0}]}"#,
        payloads,
        CoefficientCombineRule::Max,
        "saucer",
    );
    // a heavy cap on a slender pedestal: the pedestal tips as the stack
    // (g 0.02 / 0.1825 = 1.075 m/s^2), far below its own 1.96 m/s^2
    let folder = std::env::temp_dir().join(format!("waiter-stack-rapier-{}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    std::fs::write(
        folder.join("pedestal.json"),
        r#"{"name": "pedestal", "friction": 1.5, "parts": [{"box": {"size": [0.04, 0.04, 0.2]}, "mass": 0.1, "position": [0, 0, 0.1]}]}"#,
    )
    .unwrap();
    std::fs::write(
        folder.join("cap.json"),
        r#"{"name": "cap", "friction": 1.5, "parts": [{"cylinder": {"radius": 0.02, "height": 0.02}, "mass": 0.3, "position": [0, 0, 0.01]}]}"#,
    )
    .unwrap();
    let text = r#"{"objects": [{"name": "pedestal", "payload": "pedestal.json", "position": [0, 0]},
        {"name": "cap", "payload": "cap.json", "on": "pedestal", "position": [0, 0]}]}"#;
    let tray = waiter::tray::Tray::from_json(text, &folder).unwrap();
    let exact = exact();
    let pedestal = &tray.limits([1.0, 0.0], &exact).unwrap().objects[0];
    assert!((pedestal.report.limits.speed_up - GRAVITY * 0.02 / 0.1825).abs() < 1e-9);
    stack_agrees(text, &folder, CoefficientCombineRule::Min, "pedestal");
    std::fs::remove_dir_all(&folder).unwrap();
}

#[test]
fn rapier_carries_the_shipped_tray_on_its_tilting_plan_and_agrees_on_a_level_one() {
    let tray = shipped("two-glasses-and-block.json");
    let robot = waiter::robot::Robot::panda().unwrap();
    let request = waiter::plan::PlanRequest {
        tray: Some(tray.clone()),
        tilt: Some(Default::default()),
        order: 5,
        velocity: 1.0,
        jerk: 30.0,
        ..waiter::plan::PlanRequest::paper_default().unwrap()
    };
    let plan = waiter::plan::plan(&robot, &request, &Default::default()).unwrap();
    assert!(plan.tilt.is_some());
    let duration = plan.path.duration();
    // the tilting tray turns about the set's centre of mass: the block at
    // its own size (the 1x balance-equivalent block)
    let tilting = carry_set(
        &placed_set(&tray, 1.0),
        CoefficientCombineRule::Min,
        duration,
        |t| plan.tray_pose(t),
    );
    // the same centre-of-mass path on a level tray (the 3x block: rapier
    // resolves its contacts on a level tray)
    let level = carry_set(
        &placed_set(&tray, 3.0),
        CoefficientCombineRule::Min,
        duration,
        |t| (plan.path.position(t), plan.start_rotation),
    );
    let carried = tray.carried(&LimitSettings::default()).unwrap();
    for (i, c) in carried.iter().enumerate() {
        // the model: within the margin on the tilting tray; on the level
        // one, each object's usage under the path's acceleration
        assert!(plan.objects[i].max_tipping_usage <= 0.71);
        let frame = plan.start_rotation * c.in_tray;
        let usage = (0..=2000)
            .map(|k| {
                let a = plan
                    .path
                    .state_at(duration * k as f64 / 2000.0)
                    .acceleration;
                let local = frame.transpose() * a;
                let state = c
                    .balance
                    .evaluate(&waiter_stability::TrayMotion::level(local.into(), GRAVITY))
                    .unwrap();
                state.tipping_usage.max(state.sliding_usage.unwrap_or(0.0))
            })
            .fold(0.0, f64::max);
        eprintln!(
            "{}: tilting {:?} (model {:.3}); level {:?} (model {usage:.3})",
            c.name, tilting[i], plan.objects[i].max_tipping_usage, level[i]
        );
        assert_eq!(tilting[i].0, Outcome::Stays, "{} tilting", c.name);
        if usage < 0.9 {
            assert_eq!(level[i].0, Outcome::Stays, "{} level at {usage}", c.name);
        } else if usage > 1.1 {
            assert_ne!(level[i].0, Outcome::Stays, "{} level at {usage}", c.name);
        }
    }
}

/// The plan's tray motion played `s` times faster: its accelerations grow
/// by `s^2` (a tilting tray keeps its tilt, so the objects take the
/// difference).
fn faster(plan: &waiter::plan::Plan, s: f64) -> impl Fn(f64) -> (Vector3<f64>, Matrix3<f64>) + '_ {
    let duration = plan.path.duration();
    move |t: f64| plan.tray_pose((s * t).min(duration))
}

/// The model's largest usage (tipping or sliding, of the static limits) of
/// each object of `carried` over `faster(plan, s)`, rotation terms
/// included, at 1 kHz.
fn faster_usages(
    plan: &waiter::plan::Plan,
    carried: &[waiter::carried::Carried],
    s: f64,
) -> Vec<f64> {
    let dt = 1e-3;
    let ticks = (plan.path.duration() / s / dt).ceil() as usize + 2;
    let pose = faster(plan, s);
    let poses: Vec<_> = (0..=ticks).map(|k| pose(k as f64 * dt)).collect();
    carried
        .iter()
        .map(|c| {
            let positions: Vec<Vector3<f64>> =
                poses.iter().map(|(p, r)| p + r * c.offset).collect();
            let rotations: Vec<Matrix3<f64>> = poses.iter().map(|(_, r)| *r).collect();
            let mut worst = 0.0f64;
            waiter::verify::for_each_balance_state(
                &positions,
                &rotations,
                dt,
                &c.balance,
                &c.in_tray,
                GRAVITY,
                |_, state| {
                    worst = worst
                        .max(state.tipping_usage)
                        .max(state.sliding_usage.unwrap_or(0.0));
                    Ok(())
                },
            )
            .unwrap();
            worst
        })
        .collect()
}

/// The shipped set's plan (`tilt`: tilting), played faster until its most
/// loaded object's model usage reaches each of `targets`, carried by rapier
/// (cylinders as their square-footed equivalents: rapier's cylinder on a
/// box gives way at 0.8 of the static limit under the load reversals of a
/// real plan, where the square foot agrees at 0.95 and 1.1): each object
/// at or below `stays_up_to` stays, each at or above `goes_from` does not.
fn faster_plan_agrees(
    file: &str,
    tilt: bool,
    end: [f64; 3],
    targets: &[f64],
    stays_up_to: f64,
    goes_from: f64,
) {
    let tray = shipped(file);
    let robot = waiter::robot::Robot::panda().unwrap();
    let request = waiter::plan::PlanRequest {
        tray: Some(tray.clone()),
        tilt: tilt.then(Default::default),
        order: if tilt { 5 } else { 3 },
        velocity: 1.0,
        jerk: 30.0,
        points: vec![end],
        ..waiter::plan::PlanRequest::paper_default().unwrap()
    };
    let plan = waiter::plan::plan(&robot, &request, &Default::default()).unwrap();
    assert_eq!(plan.tilt.is_some(), tilt);
    let exact = exact();
    let carried = tray.carried(&exact).unwrap();
    let most = |s: f64| {
        faster_usages(&plan, &carried, s)
            .into_iter()
            .fold(0.0, f64::max)
    };
    let set: Vec<Placed> = placed_set(&tray, if tilt { 1.0 } else { 3.0 })
        .into_iter()
        .map(|mut p| {
            if let Body::Cylinder { radius, height } = p.body {
                p.body = Body::Block {
                    rear: radius,
                    front: radius,
                    side: radius,
                    height: 0.5 * height,
                };
            }
            p
        })
        .collect();
    for &target in targets {
        // the speed-up at which the most loaded object reaches the target
        let (mut lo, mut hi) = (0.5, 4.0);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if most(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let s = 0.5 * (lo + hi);
        let model = faster_usages(&plan, &carried, s);
        let outcome = carry_set(
            &set,
            CoefficientCombineRule::Min,
            plan.path.duration() / s,
            faster(&plan, s),
        );
        eprintln!("{file}, tilt {tilt}, {target}: {s:.3}x faster, model {model:.3?}, rapier {outcome:.4?}");
        for (i, c) in carried.iter().enumerate() {
            // an object standing on one that goes, goes with it
            let below_goes = tray.objects[i].on.as_ref().is_some_and(|b| {
                let j = tray.objects.iter().position(|o| &o.name == b).unwrap();
                model[j] >= goes_from - 1e-6
            });
            if model[i] <= stays_up_to + 1e-6 && !below_goes {
                assert_eq!(outcome[i].0, Outcome::Stays, "{} at {}", c.name, model[i]);
            } else if model[i] >= goes_from - 1e-6 {
                assert_ne!(outcome[i].0, Outcome::Stays, "{} at {}", c.name, model[i]);
            }
        }
        assert!(
            model.iter().any(|&u| (u - target).abs() < 1e-3),
            "{model:?}"
        );
    }
}

#[test]
fn rapier_agrees_on_the_sets_level_plan_played_faster_to_09x_and_11x() {
    faster_plan_agrees(
        "two-glasses-and-block.json",
        false,
        [0.0, 0.4, 0.0],
        &[0.9, 1.1],
        0.9,
        1.1,
    );
}

/// The cup on its saucer on its own plans (level along y and tilting along
/// x, V 1, J 30) played faster: the stack as the model judges it (the cup slides on the
/// saucer first).
#[test]
fn rapier_agrees_on_the_stacks_plans_played_faster_to_09x_and_11x() {
    faster_plan_agrees(
        "cup-on-saucer.json",
        false,
        [0.0, 0.4, 0.0],
        &[0.9, 1.1],
        0.9,
        1.1,
    );
    // (the level tray is faster along y; along x the tilting one). Its
    // cup slips on the saucer 1.1 mm at 0.9 (rapier's friction creeps),
    // 2.9 mm at 1.1 over the tenth of a second its usage is above 1, and
    // past the 5 mm that counts as sliding from 1.2 on (5.7 mm; 9.9 at 1.3)
    faster_plan_agrees(
        "cup-on-saucer.json",
        true,
        [0.3, 0.0, 0.0],
        &[0.9, 1.2, 1.3],
        0.9,
        1.2,
    );
}

/// On the tilting plan the snap reverses within about 2.5 ms (the search's
/// crackle, 88,000 m/s^5): rapier tips the flute (square-footed) from a
/// model usage of 0.88 to 0.9 (at 0.1 to 0.025 ms steps), which the
/// quasi-static balance condition does not see; at 0.8 it stays.
#[test]
fn rapier_agrees_on_the_sets_tilting_plan_played_faster_to_08x_and_11x() {
    faster_plan_agrees(
        "two-glasses-and-block.json",
        true,
        [0.0, 0.4, 0.0],
        &[0.8, 1.1],
        0.8,
        1.1,
    );
}
