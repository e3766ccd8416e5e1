//! A tray of several objects in closed loop (issues 23 and 26): the
//! tracker's filter judges every object at its place, so the shipped set is
//! tracked through a bump on every joint, each object within the tracker's
//! payload bound as an independent replay of the simulated tray judges it;
//! one object at the tray's origin is the payload's closed loop to the bit.

mod common;

use common::replay::for_each_object_state;
use nalgebra::Vector3;
use waiter::plan::{plan, Plan, PlanRequest, PlanSettings};
use waiter::robot::Robot;
use waiter::simulate::{simulate, LoopReport, Push, SimulationSettings};

fn shipped(file: &str) -> waiter::tray::Tray {
    let path = format!("{}/robots/trays/{file}", env!("CARGO_MANIFEST_DIR"));
    waiter::tray::Tray::load(std::path::Path::new(&path)).unwrap()
}

fn tray_plan(robot: &Robot, tray: waiter::tray::Tray) -> Plan {
    let request = PlanRequest {
        tray: Some(tray),
        ..PlanRequest::paper_default().unwrap()
    };
    plan(robot, &request, &PlanSettings::default()).unwrap()
}

/// Each object's largest usage (tipping or sliding, of its static limits)
/// over a loop's simulated tray, either side of the bump, replayed here:
/// the object's point `p + R offset` and its axes `R in_tray`.
fn object_usages(plan: &Plan, report: &LoopReport, split: usize) -> Vec<f64> {
    plan.carried
        .iter()
        .map(|c| {
            let mut worst = 0.0f64;
            for side in [(0, split), (split, report.tray.len())] {
                for_each_object_state(c, &report.tray, plan.period, side, |_, state| {
                    assert!(state.contact_force[2] > 0.0, "{} lifts off", c.name);
                    worst = worst
                        .max(state.tipping_usage)
                        .max(state.sliding_usage.unwrap_or(0.0));
                });
            }
            worst
        })
        .collect()
}

#[test]
fn one_object_at_the_origin_is_the_payloads_closed_loop_to_the_bit() {
    let robot = Robot::panda().unwrap();
    // the payload's x along the first segment (the default move's +y), as
    // the planner turns it: the object's heading in the tray frame
    let start = robot
        .working_chain()
        .tip_frame(&robot.default_configuration())
        .unwrap();
    let along = start.rotation.transpose() * Vector3::new(0.0, 1.0, 0.0);
    let heading = along.y.atan2(along.x);
    let text = format!(
        r#"{{"objects": [{{"name": "block", "payload": "{}/robots/payloads/plywood-block.json", "position": [0, 0], "yaw": {heading:?}}}]}}"#,
        env!("CARGO_MANIFEST_DIR")
    );
    let tray = waiter::tray::Tray::from_json(&text, std::path::Path::new("/")).unwrap();
    let one = tray_plan(&robot, tray);
    let payload = plan(
        &robot,
        &PlanRequest::paper_default().unwrap(),
        &PlanSettings::default(),
    )
    .unwrap();
    assert_eq!(one.velocities, payload.velocities);
    let settings = SimulationSettings {
        push: Some(Push {
            at: 0.8,
            joint: 3,
            angle: 0.02,
        }),
        ..SimulationSettings::default()
    };
    let a = simulate(&robot, &one, &settings, true).unwrap();
    let b = simulate(&robot, &payload, &settings, true).unwrap();
    let first = a.tray.iter().zip(&b.tray).position(|(x, y)| x != y);
    assert_eq!(first, None, "the loops part at tick {first:?}");
    assert_eq!(a.payload, b.payload);
    assert_eq!(a.filter, b.filter);
}

/// The shipped set (the flute binds, 9 cm off the origin): a 0.02 rad bump
/// on each joint, both signs, at 0.8 s, with the default lag (0.02 s) and
/// drops. Every object within 0.85 of its static limits by the replay here,
/// the commands within 95% of the joints' limits, back within 1 mm of the
/// path within 0.5 s and on its target at the end.
#[test]
fn the_shipped_set_is_tracked_through_a_bump_on_every_joint() {
    let robot = Robot::panda().unwrap();
    let plan = tray_plan(&robot, shipped("two-glasses-and-block.json"));
    assert_eq!(plan.carried.len(), 3);
    let mut worst = vec![0.0f64; 3];
    for joint in 0..7 {
        for angle in [0.02, -0.02] {
            let settings = SimulationSettings {
                push: Some(Push {
                    at: 0.8,
                    joint,
                    angle,
                }),
                ..SimulationSettings::default()
            };
            let closed = simulate(&robot, &plan, &settings, true).unwrap();
            let case = format!("joint {} {angle:+}", joint + 1);
            let split = (0.8 / plan.period).round() as usize;
            let usages = object_usages(&plan, &closed, split);
            for (i, u) in usages.iter().enumerate() {
                assert!(*u <= 0.85, "{case}: {} at {u}", plan.carried[i].name);
                worst[i] = worst[i].max(*u);
            }
            // the loop's own verdict is the same replay
            let most = usages.iter().copied().fold(0.0, f64::max);
            assert!(
                (closed
                    .payload
                    .max_tipping_usage
                    .max(closed.payload.max_sliding_usage.unwrap_or(0.0))
                    - most)
                    .abs()
                    < 1e-9,
                "{case}: {:?} against {most}",
                closed.payload
            );
            let joints = closed
                .joint_velocity_usage
                .max(closed.joint_acceleration_usage)
                .max(closed.joint_jerk_usage);
            assert!(joints <= 0.95 + 1e-9, "{case}: joints at {joints}");
            let back = closed.settled_within_1mm_after_s.unwrap();
            assert!(back <= 0.5, "{case}: back after {back} s");
            assert!(
                closed.done && closed.final_target_error_m <= 1e-3,
                "{case}: {:?}",
                closed.stopped_itself
            );
        }
    }
    eprintln!("the set's worst usage per object: {worst:.3?}");
}

/// A tilting tray turns about the set's centre of mass. Objects side by
/// side are beside it and are refused (after a 0.02 rad bump the closed
/// loop tipped the shipped set where the open loop kept it); a stack, on
/// the vertical through the pivot, is tracked through the same bumps.
/// A fast tilting move of `tray` (0.6 m at up to 1.5 m/s, 30 m/s^3),
/// planned for the closed loop as `waiter simulate --tilt` plans it (the
/// search leaves the tracker room in the joints).
fn tilting(tray: waiter::tray::Tray) -> PlanRequest {
    PlanRequest {
        tray: Some(tray),
        tilt: Some(waiter::tilt::Tilt {
            joint_share: waiter::tilt::TRACKED_JOINT_SHARE,
            ..Default::default()
        }),
        order: 5,
        velocity: 1.5,
        jerk: 30.0,
        points: vec![[0.0, 0.6, 0.0]],
        ..PlanRequest::paper_default().unwrap()
    }
}

#[test]
fn a_tilting_tray_is_tracked_when_its_objects_stand_on_its_pivot() {
    let robot = Robot::panda().unwrap();
    let set = plan(
        &robot,
        &tilting(shipped("two-glasses-and-block.json")),
        &PlanSettings::default(),
    )
    .unwrap();
    assert!(set.tilt.is_some());
    let refused = waiter::track::Tracker::new(&robot, &set, Default::default()).unwrap_err();
    assert!(
        matches!(
            refused,
            waiter::error::WaiterError::InvalidArgument { name: "tray", .. }
        ) && refused
            .to_string()
            .contains("beside the tilting tray's pivot"),
        "{refused}"
    );
    let stack = plan(
        &robot,
        &tilting(shipped("cup-on-saucer.json")),
        &PlanSettings::default(),
    )
    .unwrap();
    assert!(stack.tilt.is_some());
    // every joint, both signs; around the joint-4 bump that ran away (the
    // plan at 90% of joints 2 and 4's speed, the correction held at 95% of
    // it for hundreds of ticks while the tray lost its tilt: 0.4-0.95 m
    // off, up to 778x the limit, in 2-4 of 210 bumps of 0.019-0.021 rad at
    // 0.499-0.501 s), the tiny perturbations too: such a stuck tilting
    // plan is now stopped (JOINT_LIMITED_TICKS at its speed limit)
    let mut cases: Vec<(usize, f64, f64)> = (0..7)
        .flat_map(|joint| [(joint, 0.02, 0.5), (joint, -0.02, 0.5)])
        .collect();
    for angle in [0.019, 0.0199, 0.0201, 0.021] {
        for at in [0.499, 0.5, 0.501] {
            cases.push((3, angle, at));
        }
    }
    cases.extend([(3, 0.02, 0.499), (3, 0.02, 0.501)]);
    for (joint, angle, at) in cases {
        {
            let settings = SimulationSettings {
                push: Some(Push { at, joint, angle }),
                ..SimulationSettings::default()
            };
            let closed = simulate(&robot, &stack, &settings, true).unwrap();
            let split = (at / stack.period).round() as usize;
            let usages = object_usages(&stack, &closed, split);
            assert!(
                usages.iter().all(|u| *u <= 0.85),
                "joint {} {angle:+} at {at}: {usages:?}",
                joint + 1
            );
            assert!(
                closed.done && closed.final_target_error_m <= 1e-3,
                "joint {} {angle:+} at {at}: done {} {:.3e} m off, {:?}",
                joint + 1,
                closed.done,
                closed.final_target_error_m,
                closed.stopped_itself
            );
        }
    }
}

/// The commands stay within 95% of every joint limit whatever the bump, even
/// where the tracker cannot keep the path: the fast tilting stack (at 90%
/// of two joints' speed) through 0.08 rad bumps on every joint, both signs,
/// and 0.02 rad at 0.8 s. A command brought to its speed limit at full
/// rate had no jerk left to turn that rate (its bounds contradicted each
/// other, and the clamp between them took neither): the jerk reached 1.1-1.9
/// of the limit in 8 of these 28 runs.
#[test]
fn a_bump_never_takes_the_commands_past_the_joint_limits() {
    let robot = Robot::panda().unwrap();
    let request = tilting(shipped("cup-on-saucer.json"));
    let stack = plan(&robot, &request, &PlanSettings::default()).unwrap();
    for joint in 0..7 {
        for (angle, at) in [(0.08, 0.5), (-0.08, 0.5), (0.02, 0.8), (-0.02, 0.8)] {
            let settings = SimulationSettings {
                push: Some(Push { at, joint, angle }),
                ..SimulationSettings::default()
            };
            let closed = simulate(&robot, &stack, &settings, true).unwrap();
            let most = closed
                .joint_velocity_usage
                .max(closed.joint_acceleration_usage)
                .max(closed.joint_jerk_usage);
            assert!(
                most <= waiter::track::RATE_LIMIT_SHARE * (1.0 + 1e-9),
                "joint {} {angle:+} at {at}: {:.3}/{:.3}/{:.3}",
                joint + 1,
                closed.joint_velocity_usage,
                closed.joint_acceleration_usage,
                closed.joint_jerk_usage
            );
        }
    }
}
