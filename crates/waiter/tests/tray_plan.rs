//! Plans that carry a tray (issue 26): one object at the origin is the
//! payload's plan to the last bit, a set plans at its binding object's caps,
//! every object is judged at its place and a failure names it, a stack and
//! a mount.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use waiter::error::WaiterError;
use waiter::plan::{plan, Plan, PlanRequest, PlanSettings};
use waiter::robot::Robot;
use waiter::tray::{Mount, Tray};
use waiter_stability::{BalanceCondition, LimitSettings, TrayMotion};

fn robots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots")
}

fn tray(text: &str) -> Tray {
    Tray::from_json(text, &robots().join("payloads")).unwrap()
}

fn shipped(name: &str) -> Tray {
    Tray::load(&robots().join("trays").join(name)).unwrap()
}

fn with_tray(tray: Tray) -> PlanRequest {
    PlanRequest {
        tray: Some(tray),
        ..PlanRequest::paper_default().unwrap()
    }
}

/// The tray frame's heading (rad, tray frame) of a base-frame horizontal
/// direction at the ready pose, as the planner computes it.
fn along_tray(robot: &Robot, direction: Vector3<f64>) -> f64 {
    let start = robot
        .working_chain()
        .tip_frame(&robot.default_configuration())
        .unwrap();
    let d = start.rotation.transpose() * direction;
    d.y.atan2(d.x)
}

/// The base-frame horizontal direction of the tray's `x` at the ready pose.
fn tray_x(robot: &Robot) -> Vector3<f64> {
    let start = robot
        .working_chain()
        .tip_frame(&robot.default_configuration())
        .unwrap();
    let x = start.rotation.column(0);
    Vector3::new(x.x, x.y, 0.0).normalize()
}

fn plywood_at_origin(yaw: f64) -> Tray {
    tray(&format!(
        r#"{{"objects": [{{"name": "block", "payload": "plywood-block.json",
            "position": [0, 0], "yaw": {yaw:?}}}]}}"#
    ))
}

#[test]
fn one_object_at_the_origin_is_the_payload_plan_to_the_last_bit() {
    let robot = Robot::panda().unwrap();
    let settings = PlanSettings::default();
    // the default move, a corner (rocking blocks per edge normal) and a
    // payload turned by 0.3 rad
    for (points, yaw) in [
        (vec![[0.0, 0.4, 0.0]], 0.0),
        (vec![[0.2, 0.0, 0.0], [0.2, 0.2, 0.0]], 0.0),
        (vec![[0.0, 0.4, 0.0]], 0.3),
    ] {
        let payload = PlanRequest {
            points: points.clone(),
            payload_yaw: yaw,
            ..PlanRequest::paper_default().unwrap()
        };
        let first = Vector3::new(points[0][0], points[0][1], 0.0).normalize();
        let heading = along_tray(&robot, first) + yaw;
        let on_tray = PlanRequest {
            points: points.clone(),
            ..with_tray(plywood_at_origin(heading))
        };
        let a = plan(&robot, &payload, &settings).unwrap();
        let b = plan(&robot, &on_tray, &settings).unwrap();
        assert_eq!(a.velocities, b.velocities, "{points:?} yaw {yaw}");
        assert_eq!(a.limits, b.limits);
        assert_eq!(a.verification.balance, b.verification.balance);
        assert_eq!(b.objects.len(), 1);
        assert_eq!(b.objects[0].name, "block");
        assert!(b.objects[0].binds_speed_up && b.objects[0].binds_braking);
        assert_eq!(
            b.objects[0].max_tipping_usage,
            a.verification.balance.max_tipping_usage
        );
    }
}

/// The largest tipping usage of `balance` at `offset` (tray frame) with
/// heading `heading` over the plan's replayed stream, computed here from
/// forward kinematics: the point's acceleration from second differences,
/// the tray's rotation ignored (a level tray: it turns by microradians).
fn level_usage(
    robot: &Robot,
    plan: &Plan,
    balance: &BalanceCondition,
    offset: Vector3<f64>,
    heading: f64,
) -> f64 {
    let chain = robot.working_chain();
    let frames: Vec<_> = (0..plan.ticks())
        .map(|k| chain.tip_frame(plan.position(k)).unwrap())
        .collect();
    let points: Vec<Vector3<f64>> = frames
        .iter()
        .map(|f| f.translation + f.rotation * offset)
        .collect();
    let dt = plan.period;
    let turn = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), heading);
    let mut worst = 0.0f64;
    for k in 1..points.len() - 1 {
        let a = (points[k + 1] - 2.0 * points[k] + points[k - 1]) / (dt * dt);
        let local = (frames[k].rotation * turn.matrix()).transpose() * a;
        let state = balance
            .evaluate(&TrayMotion::level(local.into(), 9.81))
            .unwrap();
        worst = worst.max(state.tipping_usage);
    }
    worst
}

#[test]
fn the_shipped_tray_plans_at_its_binding_object_and_judges_each_at_its_place() {
    let robot = Robot::panda().unwrap();
    let settings = PlanSettings::default();
    let set = shipped("two-glasses-and-block.json");
    let planned = plan(&robot, &with_tray(set.clone()), &settings).unwrap();
    // along the default move (across the tray's x) the flute binds
    let flute = planned.objects.iter().find(|o| o.name == "flute").unwrap();
    assert!(flute.binds_speed_up && flute.binds_braking);
    assert_eq!(planned.limits, flute.limits);
    // each object's limits are the tray's own report along the move, in
    // the tray frame
    let d = along_tray(&robot, Vector3::y());
    let report = set
        .limits([d.cos(), d.sin()], &LimitSettings::default())
        .unwrap();
    for (o, r) in planned.objects.iter().zip(&report.objects) {
        assert_eq!(o.name, r.name);
        for (x, y) in [
            (o.limits.speed_up, r.report.limits.speed_up),
            (o.limits.braking, r.report.limits.braking),
        ] {
            assert!((x - y).abs() <= 1e-12 * y, "{}: {x} against {y}", o.name);
        }
    }
    // the flute alone at its place plans the same stream: the others are
    // far from their limits
    let alone = tray(
        r#"{"objects": [{"name": "flute", "payload": "flute.json",
            "position": [-0.09, 0.03], "yaw": 1.5707963267948966}]}"#,
    );
    let flute_only = plan(&robot, &with_tray(alone), &settings).unwrap();
    assert_eq!(planned.velocities, flute_only.velocities);
    for o in &planned.objects {
        assert!(o.max_tipping_usage <= planned.verification.balance.bound);
    }
    assert!(
        flute.max_tipping_usage > 0.95 * 0.7,
        "{}",
        flute.max_tipping_usage
    );
    // every object's usage, replayed here at its place (level, without
    // rotation terms), agrees with the plan's to 1%
    let carried = set.carried(&LimitSettings::default()).unwrap();
    for (o, c) in planned.objects.iter().zip(&carried) {
        let usage = level_usage(&robot, &planned, &c.balance, c.offset, c.heading);
        assert!(
            (usage - o.max_tipping_usage).abs() <= 0.01 * o.max_tipping_usage,
            "{}: {usage} replayed, {} planned",
            o.name,
            o.max_tipping_usage
        );
    }
}

#[test]
fn a_failure_names_the_object() {
    let robot = Robot::panda().unwrap();
    let settings = PlanSettings::default();
    // along the tray's x the block binds at 0.6018 m/s^2 (0.86 static):
    // forced to 0.9 m/s^2 it tips over, the flute (1.96 static) does not
    let x = tray_x(&robot) * 0.3;
    let request = PlanRequest {
        points: vec![[x.x, x.y, 0.0]],
        accel: Some(0.9),
        decel: Some(0.9),
        ..with_tray(shipped("two-glasses-and-block.json"))
    };
    match plan(&robot, &request, &settings) {
        Err(WaiterError::Verification(f)) => {
            assert_eq!(f.object.as_deref(), Some("block"), "{f}");
            assert!(f.check.starts_with("payload"), "{f}");
            assert!(f.to_string().contains("(object `block`)"), "{f}");
        }
        other => panic!("{:?}", other.map(|p| p.duration())),
    }
    // across it the flute binds (1.3734): forced to 2.2 it tips
    let request = PlanRequest {
        accel: Some(2.2),
        decel: Some(2.2),
        ..with_tray(shipped("two-glasses-and-block.json"))
    };
    match plan(&robot, &request, &settings) {
        Err(WaiterError::Verification(f)) => assert_eq!(f.object.as_deref(), Some("flute")),
        other => panic!("{:?}", other.map(|p| p.duration())),
    }
}

#[test]
fn a_stack_plans_at_the_tighter_of_the_cup_and_the_cup_on_its_saucer() {
    let robot = Robot::panda().unwrap();
    let stack = shipped("cup-on-saucer.json");
    let planned = plan(&robot, &with_tray(stack.clone()), &PlanSettings::default()).unwrap();
    let d = along_tray(&robot, Vector3::y());
    let report = stack
        .limits([d.cos(), d.sin()], &LimitSettings::default())
        .unwrap();
    assert_eq!(planned.limits, report.limits);
    let binding = planned.objects.iter().find(|o| o.binds_speed_up).unwrap();
    assert_eq!(binding.name, report.binding_speed_up);
    for o in &planned.objects {
        assert!(o.max_tipping_usage <= planned.verification.balance.bound);
    }
    // the cup stands on the saucer's top face: its frame is raised by it
    let carried = stack.carried(&LimitSettings::default()).unwrap();
    assert_eq!(carried[0].offset, Vector3::zeros());
    assert!(carried[1].offset.z > 0.0);
    assert!(carried[0].stack.is_some() && carried[1].stack.is_none());
}

#[test]
fn a_mount_places_the_tray_frame() {
    let panda = Robot::panda().unwrap();
    let settings = PlanSettings::default();
    let heading = along_tray(&panda, Vector3::y());
    let mut block = plywood_at_origin(heading);
    // the built-in tray, written as a mount: the same stream
    block.mount = Some(Mount {
        tip: "panda_link8".into(),
        xyz: [0.0, 0.0, 0.05],
        rpy: [std::f64::consts::PI, 0.0, -std::f64::consts::FRAC_PI_4],
    });
    let request = with_tray(block.clone());
    // a robot not mounted so is refused, not planned at the wrong frame
    match plan(&panda, &request, &settings) {
        Err(WaiterError::InvalidArgument { name: "tray", .. }) => {}
        other => panic!("{:?}", other.map(|p| p.duration())),
    }
    let mounted = panda.with_mount(block.mount.as_ref().unwrap()).unwrap();
    let a = plan(&mounted, &request, &settings).unwrap();
    let b = plan(&panda, &PlanRequest::paper_default().unwrap(), &settings).unwrap();
    assert_eq!(a.velocities, b.velocities);
    // the same tray on link 7, 0.107 m below the flange: the same frame to
    // rounding, and a plan of the same duration
    let mut on_seven = block.clone();
    on_seven.mount = Some(Mount {
        tip: "panda_link7".into(),
        xyz: [0.0, 0.0, 0.157],
        rpy: [std::f64::consts::PI, 0.0, -std::f64::consts::FRAC_PI_4],
    });
    let seven = panda.with_mount(on_seven.mount.as_ref().unwrap()).unwrap();
    let q = panda.default_configuration();
    let (f7, f8) = (
        seven.working_chain().tip_frame(&q).unwrap(),
        panda.working_chain().tip_frame(&q).unwrap(),
    );
    assert!((f7.translation - f8.translation).norm() < 1e-12);
    assert!((f7.rotation - f8.rotation).norm() < 1e-12);
    let c = plan(&seven, &with_tray(on_seven), &settings).unwrap();
    assert_eq!(c.ticks(), b.ticks());
    // a tray 10 cm further out: another frame, still level
    let mut further = block;
    further.mount = Some(Mount {
        tip: "panda_link8".into(),
        xyz: [0.0, 0.0, 0.15],
        rpy: [std::f64::consts::PI, 0.0, -std::f64::consts::FRAC_PI_4],
    });
    let out = panda.with_mount(further.mount.as_ref().unwrap()).unwrap();
    let f = out.working_chain().tip_frame(&q).unwrap();
    assert!(((f.translation - f8.translation).norm() - 0.1).abs() < 1e-12);
    // a link the Panda does not have, and a custom chain's other link
    for tip in ["panda_link9", ""] {
        let m = Mount {
            tip: tip.into(),
            xyz: [0.0; 3],
            rpy: [0.0; 3],
        };
        assert!(matches!(
            panda.with_mount(&m),
            Err(WaiterError::InvalidArgument { name: "tray", .. })
        ));
    }
}

#[test]
fn a_tilting_tray_compensates_the_common_centre_of_mass_and_judges_each_object() {
    let robot = Robot::panda().unwrap();
    let settings = PlanSettings::default();
    let tilted = |request: PlanRequest| PlanRequest {
        tilt: Some(Default::default()),
        order: 5,
        velocity: 1.0,
        jerk: 30.0,
        ..request
    };
    // one object at the origin: the payload's tilted plan to the last bit
    let heading = along_tray(&robot, Vector3::y());
    let a = plan(
        &robot,
        &tilted(PlanRequest::paper_default().unwrap()),
        &settings,
    )
    .unwrap();
    let b = plan(
        &robot,
        &tilted(with_tray(plywood_at_origin(heading))),
        &settings,
    )
    .unwrap();
    assert!(a.tilt.is_some());
    assert_eq!(a.velocities, b.velocities);
    assert_eq!(a.tilt_reference, b.tilt_reference);
    // the shipped tray: the tray turns about the set's centre of mass
    let set = shipped("two-glasses-and-block.json");
    let planned = plan(&robot, &tilted(with_tray(set.clone())), &settings).unwrap();
    let reference = planned.tilt_reference.expect("a tilting plan");
    let carried = set.carried(&LimitSettings::default()).unwrap();
    let (mut moment, mut mass) = (Vector3::zeros(), 0.0);
    for c in &carried {
        let g = c.payload.geometry().unwrap();
        let own = Vector3::from(g.centre_of_mass());
        moment += g.mass() * (c.offset + c.in_tray * own);
        mass += g.mass();
    }
    assert!((reference.centre_of_mass - moment / mass).norm() < 1e-15);
    // every object within its bound, each one's usage its own
    for o in &planned.objects {
        assert!(
            o.max_tipping_usage <= planned.verification.balance.bound,
            "{o:?}"
        );
    }
    let usages: Vec<f64> = planned
        .objects
        .iter()
        .map(|o| o.max_tipping_usage)
        .collect();
    assert!(
        usages.windows(2).all(|w| (w[0] - w[1]).abs() > 1e-3),
        "{usages:?}"
    );
    // the tray of several objects is no slower than its level plan
    let level = plan(
        &robot,
        &PlanRequest {
            tilt: None,
            order: 3,
            ..tilted(with_tray(set))
        },
        &settings,
    )
    .unwrap();
    assert!(
        planned.duration() <= level.duration(),
        "{} {}",
        planned.duration(),
        level.duration()
    );
}

#[test]
fn a_tray_gives_the_headings() {
    let request = PlanRequest {
        payload_yaw: 0.2,
        ..with_tray(shipped("two-glasses-and-block.json"))
    };
    assert!(matches!(
        request.validate(),
        Err(WaiterError::InvalidArgument {
            name: "payload_yaw",
            ..
        })
    ));
}

#[test]
fn a_plan_is_tracked_only_with_the_mount_it_was_planned_with() {
    let panda = Robot::panda().unwrap();
    // one object inline (a payload object instead of a file's path), the
    // tray 10 cm further out than the built-in one
    let mut one = tray(
        r#"{"mount": {"tip": "panda_link8", "xyz": [0, 0, 0.15], "rpy": [3.141592653589793, 0, -0.7853981633974483]},
            "objects": [{"name": "cube", "position": [0, 0],
              "payload": {"name": "cube", "friction": 0.5,
                "parts": [{"box": {"size": [0.05, 0.05, 0.05]}, "mass": 0.2, "position": [0, 0, 0.025]}]}}]}"#,
    );
    let mount = one.mount.clone().unwrap();
    let mounted = panda.with_mount(&mount).unwrap();
    let planned = plan(&mounted, &with_tray(one.clone()), &PlanSettings::default()).unwrap();
    assert_eq!(planned.objects[0].name, "cube");
    let settings = waiter::track::TrackerSettings::default();
    assert!(waiter::track::Tracker::new(&mounted, &planned, settings).is_ok());
    match waiter::track::Tracker::new(&panda, &planned, settings) {
        Err(WaiterError::InvalidArgument {
            name: "plan",
            value,
            ..
        }) => {
            assert!(value.contains("0.1000 m"), "{value}")
        }
        other => panic!("{:?}", other.is_ok()),
    }
    // a payload that is neither a path nor an object is refused, named
    one.mount = None;
    let bad = Tray::from_json(
        r#"{"objects": [{"name": "cube", "position": [0, 0], "payload": 42}]}"#,
        &robots(),
    );
    match bad {
        Err(WaiterError::InvalidArgument { value, reason, .. }) => {
            assert!(
                value.contains("`cube`") && reason.contains("path"),
                "{value}: {reason}"
            )
        }
        other => panic!("{:?}", other.map(|t| t.objects.len())),
    }
}
