//! Issue 26 against rapier3d, on a level tray speeding up at 0.9x and 1.1x
//! of the model's limits: an uncertain payload's robust limit (the box
//! whose centre of mass may sit anywhere in `c +- [dx, dy, dz]`, carried at
//! its worst vertex: it stays, then tips; the nominal box stays at 1.1x),
//! and every object of the shipped tray at the limit the tray judges it by
//! (each stays at 0.9x and tips or slides at 1.1x). Then the shipped trays
//! on their own plans, level and tilting, played faster to 0.9x and 1.1x
//! (brief overloads: rocking and slipping count, and a brief slip is the
//! one a rigid object makes), and under a held load on a tilted tray.

mod common;

use common::rapier::{
    carry, carry_set, scaled, Body, Outcome, Placed, GRAVITY, ROCKED, SET_STEP, SLIPPED,
};
use common::replay::for_each_object_state;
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
        // linear between the table's steps (any engine step reads it)
        let x = (t / step).clamp(0.0, (positions.len() - 1) as f64);
        let k = (x as usize).min(positions.len() - 2);
        let u = x - k as f64;
        let at = positions[k] + u * (positions[k + 1] - positions[k]);
        (Vector3::new(at, 0.0, 0.0), Matrix3::identity())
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

/// The friction rapier gives an object whose payload states none (the
/// plywood block: its trials measured tipping, not sliding).
const UNKNOWN_FRICTION: f64 = 1.5;

/// Every object of `tray` as rapier carries it.
fn placed_set(tray: &waiter::tray::Tray, block_scale: f64) -> Vec<Placed> {
    tray.carried(&LimitSettings::default())
        .unwrap()
        .iter()
        .map(|c| Placed {
            body: body_of(&c.payload, block_scale),
            mass: c.payload.geometry().unwrap().mass(),
            mu: c.payload.friction().unwrap_or(UNKNOWN_FRICTION),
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

/// The tray poses `pose` over `duration` s (and two steps on) at the
/// engine's step.
fn sampled(
    duration: f64,
    pose: impl Fn(f64) -> (Vector3<f64>, Matrix3<f64>),
) -> Vec<(Vector3<f64>, Matrix3<f64>)> {
    let ticks = (duration / SET_STEP).ceil() as usize + 2;
    (0..=ticks).map(|k| pose(k as f64 * SET_STEP)).collect()
}

/// The model's largest usage (tipping or sliding, of the static limits) of
/// each object of `carried` over the tray poses `pose` for `duration` s,
/// rotation terms included, at the engine's step (at 1 kHz the peak of the
/// cup's tilting plan comes out 3% low).
fn usages(
    carried: &[waiter::carried::Carried],
    duration: f64,
    pose: impl Fn(f64) -> (Vector3<f64>, Matrix3<f64>),
) -> Vec<f64> {
    let (dt, poses) = (SET_STEP, sampled(duration, pose));
    carried
        .iter()
        .map(|c| {
            let mut worst = 0.0f64;
            for_each_object_state(c, &poses, dt, (0, poses.len()), |_, state| {
                worst = worst
                    .max(state.tipping_usage)
                    .max(state.sliding_usage.unwrap_or(0.0));
            });
            worst
        })
        .collect()
}

/// How far (m) each object of `carried` would slip on its support over the
/// tray poses `pose` for `duration` s if it were rigid with Coulomb friction
/// (its balance condition's friction; the contact force the model asks of
/// its support at the engine's step, explicit Euler): where the asked shear exceeds
/// `mu f_z` the object slides, braked by `mu f_z` against its slip, until
/// its slip speed returns to zero under a shear it can hold.
fn rigid_slips(
    carried: &[waiter::carried::Carried],
    duration: f64,
    pose: impl Fn(f64) -> (Vector3<f64>, Matrix3<f64>),
) -> Vec<f64> {
    use nalgebra::Vector2;
    let (dt, poses) = (SET_STEP, sampled(duration, pose));
    carried
        .iter()
        .map(|c| {
            let mu = c.balance.friction().unwrap_or(UNKNOWN_FRICTION);
            let (mut speed, mut slip, mut most) = (Vector2::zeros(), Vector2::zeros(), 0.0f64);
            for_each_object_state(c, &poses, dt, (0, poses.len()), |_, state| {
                let f = state.contact_force;
                let asked = Vector2::new(f[0], f[1]);
                let hold = mu * f[2].max(0.0);
                let relative = if speed.norm() == 0.0 {
                    if asked.norm() <= hold {
                        Vector2::zeros()
                    } else {
                        -(asked.norm() - hold) * asked / asked.norm()
                    }
                } else {
                    -hold * speed / speed.norm() - asked
                };
                let next: Vector2<f64> = speed + relative * dt;
                speed = if speed.norm() > 0.0 && next.dot(&speed) <= 0.0 && asked.norm() <= hold {
                    Vector2::zeros()
                } else {
                    next
                };
                slip += speed * dt;
                most = most.max(slip.norm());
            });
            most
        })
        .collect()
}

/// A tray motion: its pose at time `t`.
type Motion<'a> = Box<dyn Fn(f64) -> (Vector3<f64>, Matrix3<f64>) + 'a>;

/// A family of tray motions, `k` its severity: the motion's duration (s)
/// and its pose at time `t`.
type Family<'a> = dyn Fn(f64) -> (f64, Motion<'a>) + 'a;

/// Every object of `tray` (the plywood block at `block_scale`, cylinders
/// as their square-footed equivalents: rapier's cylinder on a box gives way
/// at 0.8 of the static limit under the load reversals of a real plan,
/// where the square foot agrees at 0.95 and 1.1) carried by rapier over
/// the member of `family` whose most loaded object's model usage reaches
/// each of `targets`: each object at or below `stays_up_to` stays (turns
/// below [`ROCKED`], slips below [`SLIPPED`]), each at or above `goes_from`
/// does not. With `brief`, an overload lasts a few milliseconds (a plan
/// played faster): rocking or slipping past those counts as going;
/// otherwise (a held load) only tipping or sliding over ([`Outcome`]).
#[allow(clippy::too_many_arguments)]
fn family_agrees(
    what: &str,
    tray: &waiter::tray::Tray,
    block_scale: f64,
    family: &Family<'_>,
    targets: &[f64],
    stays_up_to: f64,
    goes_from: f64,
    brief: bool,
) {
    let exact = exact();
    let carried = tray.carried(&exact).unwrap();
    let model = |k: f64| {
        let (duration, pose) = family(k);
        usages(&carried, duration, pose)
    };
    let set: Vec<Placed> = placed_set(tray, block_scale)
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
    // the tray's friction is 10 under `Min`: each object has its own
    let rule = CoefficientCombineRule::Min;
    for &target in targets {
        // the severity at which the most loaded object reaches the target
        let (mut lo, mut hi) = (0.0, 1.0);
        while model(hi).into_iter().fold(0.0, f64::max) < target {
            (lo, hi) = (hi, 2.0 * hi);
        }
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if model(mid).into_iter().fold(0.0, f64::max) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let k = 0.5 * (lo + hi);
        let judged = model(k);
        let (duration, pose) = family(k);
        let rigid = rigid_slips(&carried, duration, &pose);
        let outcome = carry_set(&set, rule, duration, pose);
        eprintln!("{what}, {target}: severity {k:.4}, model {judged:.3?}, rigid slip {rigid:.6?}, rapier {outcome:.6?}");
        for (i, c) in carried.iter().enumerate() {
            let (verdict, turn, slip) = outcome[i];
            let stays = if brief {
                turn < ROCKED && slip < SLIPPED
            } else {
                verdict == Outcome::Stays
            };
            // an object standing on one that goes, goes with it
            let below_goes = tray.objects[i].on.as_ref().is_some_and(|b| {
                let j = tray.objects.iter().position(|o| &o.name == b).unwrap();
                judged[j] >= goes_from - 1e-6
            });
            // a brief slip the rigid object makes, rapier makes too (a held
            // one carries the cup off its saucer, past what the model
            // describes)
            if brief && rigid[i] >= SLIPPED {
                assert!(
                    (slip - rigid[i]).abs() <= 0.15 * rigid[i] + 5e-5,
                    "{what}: {} slips {slip} where a rigid one slips {}",
                    c.name,
                    rigid[i]
                );
            }
            if judged[i] <= stays_up_to + 1e-6 && !below_goes {
                assert!(
                    stays,
                    "{what}: {} at {}: {:?}",
                    c.name, judged[i], outcome[i]
                );
            } else if judged[i] >= goes_from - 1e-6 {
                assert!(
                    !stays,
                    "{what}: {} at {}: {:?}",
                    c.name, judged[i], outcome[i]
                );
            }
        }
        assert!(
            judged.iter().any(|&u| (u - target).abs() < 1e-3),
            "{judged:?}"
        );
    }
}

/// The shipped tray `file`'s own plan (tilting or level, V 1, J 30) to
/// `end`, played faster until its most loaded object reaches each of
/// `targets` ([`family_agrees`], brief overloads).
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
    let duration = plan.path.duration();
    let plan = &plan;
    let family = move |k: f64| {
        // severity 0 is the plan itself
        let s = 1.0 + k;
        let pose: Motion<'_> = Box::new(faster(plan, s));
        (duration / s, pose)
    };
    family_agrees(
        &format!("{file}, tilt {tilt}, played faster"),
        &tray,
        if tilt { 1.0 } else { 3.0 },
        &family,
        targets,
        stays_up_to,
        goes_from,
        true,
    );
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
/// x, V 1, J 30) played faster: the stack as the model judges it (the cup
/// slides on the saucer first).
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
    // the tilting plan's overload is briefer: a rigid cup slips 1 um at
    // 1.1 (rapier: 7 um, as at rest) and 0.347 mm at 1.2 (rapier: 0.340 mm)
    faster_plan_agrees(
        "cup-on-saucer.json",
        true,
        [0.3, 0.0, 0.0],
        &[0.9, 1.1, 1.2],
        0.9,
        1.2,
    );
}

/// The set's tilting plan played faster: the flute (the most loaded) turns
/// below 20 urad at 0.9 and rocks by 16 mrad at 1.1 and 1.12, over the few
/// milliseconds its zero-moment point is past the edge; it tips over at
/// 1.15 (from about 1.0 its turn grows: 19 urad at 1.02, 92 at 1.05, 283
/// at 1.08).
#[test]
fn rapier_agrees_on_the_sets_tilting_plan_played_faster_to_09x_and_11x() {
    faster_plan_agrees(
        "two-glasses-and-block.json",
        true,
        [0.0, 0.4, 0.0],
        &[0.9, 1.1, 1.12, 1.15],
        0.9,
        1.1,
    );
}

/// A held load on a tilted tray: the tray speeds up along world `y` at `a`
/// (ramped over [`RAMP`], held to 0.9 s), then brakes at `a` to rest,
/// tilting by half the load's angle about the set's centre of mass as the
/// set's own plan does (its [`waiter::tilt::TiltReference`] at
/// compensation 0.5): every object takes the other half at its place.
/// Every ramp is a smoothstep, slow enough that the tray's turn adds little
/// (the tilt follows the acceleration: no step).
fn tilted_speeding_up(
    reference: waiter::tilt::TiltReference,
    start: Vector3<f64>,
    a: f64,
) -> (f64, Motion<'static>) {
    let step = 1e-4;
    let smooth = |u: f64| {
        let u = u.clamp(0.0, 1.0);
        u * u * (3.0 - 2.0 * u)
    };
    let (held, b) = (0.9, a);
    // the braking held long enough to end at rest: a held = b (hold + RAMP)
    let hold = a * held / b - RAMP;
    let end = held + RAMP + hold + RAMP;
    let acceleration = |t: f64| {
        a * smooth(t / RAMP) - (a + b) * smooth((t - held) / RAMP)
            + b * smooth((t - held - RAMP - hold) / RAMP)
    };
    let (mut y, mut v) = (0.0, 0.0);
    let steps = (end / step).ceil() as usize + 1;
    let mut states = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * step;
        let acceleration = if t < end { acceleration(t) } else { 0.0 };
        states.push(waiter::path::PathState {
            position: start + Vector3::new(0.0, y, 0.0),
            velocity: Vector3::new(0.0, v, 0.0),
            acceleration: Vector3::new(0.0, acceleration, 0.0),
            jerk: Vector3::zeros(),
        });
        v += acceleration * step;
        y += v * step;
    }
    let pose = move |t: f64| {
        // linear between the table's states (any engine step and the
        // model's samples read it)
        let x = (t / step).clamp(0.0, (states.len() - 1) as f64);
        let k = (x as usize).min(states.len() - 2);
        let u = x - k as f64;
        let (a, b) = (&states[k], &states[k + 1]);
        reference.pose(&waiter::path::PathState {
            position: a.position.lerp(&b.position, u),
            velocity: a.velocity.lerp(&b.velocity, u),
            acceleration: a.acceleration.lerp(&b.acceleration, u),
            jerk: Vector3::zeros(),
        })
    };
    (end, Box::new(pose))
}

/// [`tilted_speeding_up`]'s ramps (s): at 0.1 s the tray's angular
/// acceleration as the tilt ramps in loads the flute (10 cm off the axis)
/// to 0.9 under 0.6 m/s^2.
const RAMP: f64 = 0.4;

/// Each shipped tray (`file`, its tilting plan to `end`) on a tray tilted
/// by half its load, under a held load at 0.9x and 1.1x of the most loaded
/// object's limit ([`tilted_speeding_up`]): everything stays, then that
/// object (and what stands on it) tips or slides.
fn held_on_a_tilted_tray_agrees(file: &str, end: [f64; 3]) {
    let tray = shipped(file);
    let robot = waiter::robot::Robot::panda().unwrap();
    let request = waiter::plan::PlanRequest {
        tray: Some(tray.clone()),
        tilt: Some(Default::default()),
        order: 5,
        velocity: 1.0,
        jerk: 30.0,
        points: vec![end],
        ..waiter::plan::PlanRequest::paper_default().unwrap()
    };
    let plan = waiter::plan::plan(&robot, &request, &Default::default()).unwrap();
    let reference = waiter::tilt::TiltReference {
        compensation: 0.5,
        ..plan.tilt_reference.unwrap()
    };
    let start = plan.path.position(0.0);
    let family = move |a: f64| tilted_speeding_up(reference, start, a);
    family_agrees(
        &format!("{file} on a tilted tray, held"),
        &tray,
        1.0,
        &family,
        &[0.9, 1.1],
        0.9,
        1.1,
        false,
    );
}

#[test]
fn rapier_agrees_with_the_shipped_trays_under_a_held_load_on_a_tilted_tray() {
    held_on_a_tilted_tray_agrees("two-glasses-and-block.json", [0.0, 0.4, 0.0]);
    held_on_a_tilted_tray_agrees("cup-on-saucer.json", [0.3, 0.0, 0.0]);
}
