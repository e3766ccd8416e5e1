//! The closed-loop `Tracker` against the open-loop stream on a simulated
//! velocity-controlled Panda (`waiter::simulate`): each command reaches the
//! joints through a first-order lag after one tick of latency, every 100th
//! cycle is dropped, and a sudden joint offset (a bump) hits at t = 1 s.
//! Then safe stops at random ticks and re-targets along the line.

use waiter::plan::{plan, Plan, PlanRequest, PlanSettings};
use waiter::robot::Robot;
use waiter::simulate::{simulate, Event, LoopReport, Push, SimulationSettings};
use waiter::track::{Tracker, TrackerSettings};
use waiter_mintime::{LineState, StateLimits};

const DT: f64 = 1e-3;

/// The Panda and its default plan (the plywood block, 0.4 m along +y).
fn default_plan() -> (Robot, Plan) {
    let robot = Robot::panda().unwrap();
    let request = PlanRequest::paper_default().unwrap();
    let planned = plan(&robot, &request, &PlanSettings::default()).unwrap();
    (robot, planned)
}

/// The Panda and the default move's tilting plan, planned for the closed
/// loop (within `TRACKED_JOINT_SHARE` of the joints, as `simulate --tilt`).
/// The default move tilting, planned for the closed loop (within the
/// tracked 90% of the joints), as `waiter simulate --tilt` plans it.
fn tilted_request() -> PlanRequest {
    PlanRequest {
        order: 5,
        tilt: Some(waiter::tilt::Tilt {
            joint_share: waiter::tilt::TRACKED_JOINT_SHARE,
            ..waiter::tilt::Tilt::default()
        }),
        ..PlanRequest::paper_default().unwrap()
    }
}

fn tilted_plan() -> (Robot, Plan) {
    let robot = Robot::panda().unwrap();
    let planned = plan(&robot, &tilted_request(), &PlanSettings::default()).unwrap();
    (robot, planned)
}

fn bumped() -> SimulationSettings {
    SimulationSettings {
        lag: 0.02,
        drop_every: 100,
        push: Some(Push {
            at: 1.0,
            joint: 0,
            angle: 0.02,
        }),
        ..SimulationSettings::default()
    }
}

#[test]
fn the_closed_loop_recovers_from_lag_drops_and_a_bump_with_the_payload_stable() {
    let (robot, plan) = default_plan();
    let settings = bumped();
    let closed = simulate(&robot, &plan, &settings, true).unwrap();
    let open = simulate(&robot, &plan, &settings, false).unwrap();
    println!("{closed:#?}\n{open:#?}");
    let at_push = closed.path_error_at_push_m.unwrap();
    // the bump moves the tray millimetres off its path
    assert!(at_push > 3e-3, "{at_push}");
    // back within 1 mm of the path in under 0.2 s, and kept there
    let back = closed.settled_within_1mm_after_s.unwrap();
    assert!(back <= 0.2, "{back}");
    let after = closed.max_path_error_after_recovery_m.unwrap();
    assert!(after < 1e-3, "{after}");
    // the payload stays put under the corrected motion
    assert!(closed.payload.stable, "{:?}", closed.payload);
    // (the commands are held to the tracker's 0.8; the lag, the drops and
    // the joint-rate limiter add a little)
    assert!(
        closed.payload.max_tipping_usage < 0.85,
        "{:?}",
        closed.payload
    );
    // the commands stay within the Panda's limits as it differentiates them
    assert!(closed.joint_velocity_usage < 1.0 && closed.joint_acceleration_usage < 1.0);
    assert!(closed.joint_jerk_usage < 1.0, "{}", closed.joint_jerk_usage);
    // it ends on the end point, done
    assert!(closed.done && closed.final_reference_error_m < 1e-4);
    // the open loop never corrects: ten times the closed loop's error
    assert!(
        open.final_path_error_m >= 10.0 * after.max(closed.final_path_error_m),
        "{} vs {}",
        open.final_path_error_m,
        after
    );
    assert!(open.final_reference_error_m >= 10.0 * closed.final_reference_error_m);
}

#[test]
fn without_disturbances_the_closed_loop_follows_the_plan_exactly() {
    let (robot, plan) = default_plan();
    let settings = SimulationSettings {
        lag: 0.0,
        drop_every: 0,
        ..SimulationSettings::default()
    };
    let closed = simulate(&robot, &plan, &settings, true).unwrap();
    // an arm that reaches each command after one tick: the tray stays within
    // a tenth of a millimetre and the payload near the plan's margin (the
    // correction of the one tick of latency adds 3%)
    assert!(closed.max_reference_error_m < 1e-4, "{closed:?}");
    assert!(
        closed.payload.max_tipping_usage <= plan.margin * 1.05,
        "{:?}",
        closed.payload
    );
}

fn state_limits(plan: &Plan) -> (f64, f64) {
    (plan.limits.speed_up, plan.limits.braking)
}

/// A stop at any of 100 random ticks ends at rest, within the payload's
/// braking limit, in the time and distance the stop profile promised.
#[test]
fn a_stop_at_100_random_ticks_ends_at_rest_within_the_braking_limit() {
    let (robot, plan) = default_plan();
    let mut rng = waiter_testkit::Rng::new(waiter_testkit::DEFAULT_SEED);
    let (speed_up, braking) = state_limits(&plan);
    let (mut longest, mut farthest, mut worst_usage) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..100 {
        let at = rng.uniform(0.0, plan.duration());
        let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
        let stop = tracker.stop(at).unwrap();
        // the limits it used are the payload's along the move (+y is the
        // block's +x): the plan's own caps, to rounding
        assert!(
            (stop.limits.0 - speed_up).abs() < 1e-9 * speed_up,
            "{stop:?}"
        );
        assert!((stop.limits.1 - braking).abs() < 1e-9 * braking, "{stop:?}");
        // the reference: continuous at the stop, never beyond the caps, at
        // rest at the end
        let before = tracker.reference_position(at);
        let end = tracker.reference_position(at + stop.duration);
        assert!(((end - before).norm() - stop.distance).abs() < 1e-12);
        let mut previous = before;
        let mut previous_v =
            (plan.path.state_at(tracker.path_time(at)).velocity * plan.time_scale).norm();
        let mut t = at;
        while t < at + stop.duration + 0.01 {
            t += DT;
            let p = tracker.reference_position(t);
            let v = (p - previous).norm() / DT;
            let a = (v - previous_v) / DT;
            assert!(
                a <= speed_up * (1.0 + 1e-6) + 1e-3 && a >= -braking * (1.0 + 1e-6) - 1e-3,
                "at {at}: a = {a} at {t}"
            );
            previous = p;
            previous_v = v;
        }
        assert!(previous_v < 1e-9, "{previous_v}");
        // and through the simulated arm (lag, drops): at rest where the
        // stop said, the payload within the tracker's bound, the commands
        // within the Panda's limits
        let settings = SimulationSettings {
            event: Some(Event::Stop { at }),
            settle: 1.0,
            ..SimulationSettings::default()
        };
        let run = simulate(&robot, &plan, &settings, true).unwrap();
        let m = run.maneuver.unwrap();
        assert!(run.done && m.end_error_m < 1e-3, "at {at}: {run:?}");
        assert!(
            run.payload.stable && run.payload.max_tipping_usage < 0.85,
            "at {at}: {run:?}"
        );
        assert!(run.joint_acceleration_usage < 1.0 && run.joint_jerk_usage < 1.0);
        worst_usage = worst_usage.max(run.payload.max_tipping_usage);
        longest = longest.max(stop.duration);
        farthest = farthest.max(stop.distance);
    }
    println!(
        "longest stop {longest:.4} s, farthest {farthest:.4} m, largest tipping usage {worst_usage:.4}"
    );
    // a stop from the cruise at 0.3 m/s against the braking limit takes
    // at least V / A
    assert!(longest >= 0.3 / braking && longest < 0.3 / braking + 2.0 * braking / 9.0 + 0.1);
}

/// The stop through the simulated arm, closed loop: it comes to rest where
/// the stop profile said, with the payload stable.
#[test]
fn a_simulated_stop_comes_to_rest_with_the_payload_stable() {
    let (robot, plan) = default_plan();
    let settings = SimulationSettings {
        event: Some(Event::Stop { at: 1.0 }),
        ..bumped()
    };
    let closed = simulate(&robot, &plan, &settings, true).unwrap();
    let m = closed.maneuver.unwrap();
    println!("{m:?} {:?}", closed.payload);
    assert!(closed.done && m.end_error_m < 1e-3, "{closed:?}");
    assert!(closed.payload.stable);
    assert!(m.distance > 0.01 && m.distance < 0.2);
}

/// Re-targeting along the line of motion: from the state at the re-target,
/// the tracker's profile is Ruckig's time-optimal state-to-state move (the
/// mintime tests compare 10,000 random states); here, extend, shorten and
/// reverse from mid-move end where asked, through the simulated arm.
#[test]
fn retargets_along_the_line_extend_shorten_and_reverse() {
    let (robot, plan) = default_plan();
    let (speed_up, braking) = state_limits(&plan);
    for to in [[0.0, 0.5, 0.0], [0.0, 0.3, 0.0], [0.0, 0.05, 0.0]] {
        let settings = SimulationSettings {
            event: Some(Event::Retarget { at: 1.0, to }),
            ..bumped()
        };
        let closed: LoopReport = simulate(&robot, &plan, &settings, true).unwrap();
        let m = closed.maneuver.unwrap();
        println!("to {to:?}: {m:?}");
        assert!(closed.done && m.end_error_m < 1e-3, "{closed:?}");
        assert!(closed.payload.stable);
        // the same problem solved independently by the state-to-state solver
        let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
        let state = plan.path.state_at(tracker.path_time(1.0));
        let start = LineState {
            position: 0.0,
            velocity: state.velocity.y * plan.time_scale,
            acceleration: state.acceleration.y * plan.time_scale * plan.time_scale,
        };
        let limits = StateLimits::new(plan.velocity_cap, speed_up, braking, plan.jerk_cap);
        let origin = plan.path.points()[0];
        let profile =
            waiter_mintime::to_rest(start, origin.y + to[1] - state.position.y, &limits).unwrap();
        let again = tracker
            .retarget(1.0, (origin + nalgebra::Vector3::from(to)).into())
            .unwrap();
        // (the tracker's limits come from the balance condition, inset by
        // LEVEL_STEP_INSET)
        assert!(
            (again.duration - profile.duration()).abs() < 1e-9,
            "{} vs {}",
            again.duration,
            profile.duration()
        );
    }
    // off the line: refused, naming the target
    let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
    let origin = plan.path.points()[0];
    let err = tracker
        .retarget(1.0, [origin.x + 0.05, origin.y + 0.3, origin.z])
        .unwrap_err();
    assert!(err.to_string().contains("target"), "{err}");
    // a re-target is held to the tracked plans' 90% of the joints (the
    // tracker's commands keep 95%): at the default caps 0.37 m out from
    // rest asks joint 2 for 7.05 rad/s^2 (limit 7.5), refused; held to 95%
    // only, 0.385 m was accepted and then held at the joints' limits for
    // 100 ticks, stopping itself. 0.35 m runs without.
    let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
    let err = tracker
        .retarget(0.0, [origin.x + 0.37, origin.y, origin.z])
        .unwrap_err();
    assert!(err.to_string().contains("would accelerate"), "{err}");
    let settings = SimulationSettings {
        event: Some(Event::Retarget {
            at: 0.0,
            to: [0.35, 0.0, 0.0],
        }),
        lag: 0.0,
        drop_every: 0,
        push: None,
        ..SimulationSettings::default()
    };
    let closed = simulate(&robot, &plan, &settings, true).unwrap();
    assert!(
        closed.done && closed.stopped_itself.is_none() && closed.final_target_error_m < 1e-3,
        "{closed:?}"
    );
    // at rest (any target defines the line), near the arm's reach, on a
    // slow plan (0.1 m/s, 3 m/s^3: the joints' speed allows it): 0.395 m
    // out ends 0.035 from a singularity, refused for it (the tracker keeps
    // 0.04); 0.38 m out (0.064) is accepted
    let request = PlanRequest {
        velocity: 0.1,
        jerk: 3.0,
        ..PlanRequest::paper_default().unwrap()
    };
    let slow = waiter::plan::plan(&robot, &request, &PlanSettings::default()).unwrap();
    let mut tracker = Tracker::new(&robot, &slow, TrackerSettings::default()).unwrap();
    let err = tracker
        .retarget(0.0, [origin.x + 0.395, origin.y, origin.z])
        .unwrap_err();
    assert!(err.to_string().contains("from a singularity"), "{err}");
    assert_eq!(err.exit_code(), 3);
    tracker
        .retarget(0.0, [origin.x + 0.38, origin.y, origin.z])
        .unwrap();
}

#[test]
fn a_tracker_refuses_bad_input() {
    let (robot, plan) = default_plan();
    for bad in [
        TrackerSettings {
            position_gain: -1.0,
            ..TrackerSettings::default()
        },
        TrackerSettings {
            payload_bound: 1.5,
            ..TrackerSettings::default()
        },
        TrackerSettings {
            max_correction_jerk: f64::NAN,
            ..TrackerSettings::default()
        },
    ] {
        assert!(Tracker::new(&robot, &plan, bad).is_err());
    }
    // the lean's share: in [0, 1], named
    for share in [-0.1, 1.5, f64::NAN, f64::INFINITY] {
        let err = Tracker::new(
            &robot,
            &plan,
            TrackerSettings {
                lean_share: share,
                ..TrackerSettings::default()
            },
        )
        .expect_err("refused");
        assert!(err.to_string().contains("lean_share"), "{err}");
        assert_eq!(err.exit_code(), 2);
    }
    let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
    let mut dq = [0.0; 7];
    assert!(tracker.step(f64::NAN, plan.position(0), &mut dq).is_err());
    assert!(tracker.step(0.0, &plan.position(0)[..6], &mut dq).is_err());
    assert!(tracker.stop(f64::INFINITY).is_err());
    assert!(tracker.retarget(1.0, [f64::NAN, 0.0, 0.0]).is_err());
    assert!(tracker.retarget(1.0, [1e300, 0.0, 0.0]).is_err());
    let mut q = plan.position(0).to_vec();
    q[3] = f64::INFINITY;
    assert!(tracker.step(0.0, &q, &mut dq).is_err());
    // at the start, on the path, at rest: no command
    let status = tracker.step(0.0, plan.position(0), &mut dq).unwrap();
    assert!(
        status.position_error < 1e-12 && dq.iter().all(|v| v.abs() < 1e-9),
        "{dq:?}"
    );
    // bad simulation settings
    let bad = SimulationSettings {
        lag: -1.0,
        ..SimulationSettings::default()
    };
    assert!(simulate(&robot, &plan, &bad, true).is_err());
    let bad = SimulationSettings {
        push: Some(Push {
            at: 1.0,
            joint: 7,
            angle: 0.01,
        }),
        ..SimulationSettings::default()
    };
    assert!(simulate(&robot, &plan, &bad, true).is_err());
}

/// A stop or re-target starts at the next tick: a stale or future time is
/// refused (it used to drive the tray back to the start, or on to the end).
/// And a repeated measurement, answered with the braking command, does not
/// lock the tracker: the next tick's line is accepted.
#[test]
fn maneuvers_at_the_next_tick_and_no_lockout_after_a_repeated_line() {
    let (robot, plan) = default_plan();
    let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
    let mut q = plan.position(0).to_vec();
    let mut dq = vec![0.0; 7];
    for k in 0..=800 {
        tracker.step(k as f64 * DT, &q, &mut dq).unwrap();
        q.iter_mut().zip(&dq).for_each(|(q, v)| *q += v * DT);
    }
    for t in [-5.0, 0.1, 0.5, 1e9] {
        let e = tracker.stop(t).unwrap_err().to_string();
        assert!(e.contains("next tick") && !e.contains("  "), "{t}: {e}");
        let e = tracker
            .retarget(t, plan.path.points()[1].into())
            .unwrap_err();
        assert!(e.to_string().contains("next tick"), "{t}: {e}");
    }
    // the same tick again: refused, braking answered
    let t = 800.0 * DT;
    assert!(tracker.step(t, &q, &mut dq).is_err());
    tracker.brake(&mut dq).unwrap();
    q.iter_mut().zip(&dq).for_each(|(q, v)| *q += v * DT);
    // the next tick is accepted, and so are the ones after
    for k in 801..900 {
        tracker.step(k as f64 * DT, &q, &mut dq).unwrap();
        q.iter_mut().zip(&dq).for_each(|(q, v)| *q += v * DT);
    }
    // a stop at the next tick is accepted
    assert!(tracker.stop(900.0 * DT).is_ok());
}

/// A measurement beyond `max_joint_jump` is refused; the arm's own jump,
/// confirmed by the measurements after it, is taken: a 0.3 rad bump about
/// the vertical (joint 1) or the tray normal (joint 7) used to leave the
/// tracker braking blind, every later measurement refused, and ending
/// 17-150 mm off its target. A bump that tilts the tray beyond
/// `REANCHOR_TURN` is still braked blind. Either way the tray comes to
/// rest short of the plan's end, and the tracker says why.
#[test]
fn a_confirmed_jump_is_taken_and_the_tray_recovers_on_its_target() {
    let (robot, plan) = default_plan();
    for (joint, angle) in [(0, 0.3), (0, -0.15), (6, 0.3), (6, -0.12)] {
        let settings = SimulationSettings {
            push: Some(Push {
                at: 1.0,
                joint,
                angle,
            }),
            ..bumped()
        };
        let closed = simulate(&robot, &plan, &settings, true).unwrap();
        assert!(closed.done, "joint {} {angle}", joint + 1);
        // at rest where its braking took it, and saying so: short of the
        // plan's end
        assert!(
            closed.final_reference_error_m <= 1e-3,
            "joint {} {angle}: {} m",
            joint + 1,
            closed.final_reference_error_m
        );
        assert_eq!(
            closed.stopped_itself,
            Some(waiter::track::MEASUREMENT_REFUSED)
        );
        assert!(
            closed.final_target_error_m > 0.01,
            "{}",
            closed.final_target_error_m
        );
        assert!(
            closed.payload.stable && closed.payload.max_tipping_usage <= 0.85,
            "joint {} {angle}: {:?}",
            joint + 1,
            closed.payload
        );
    }
    // a single wild measurement is refused, and the next good one taken
    let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
    let mut dq = [0.0; 7];
    tracker.step(0.0, plan.position(0), &mut dq).unwrap();
    let mut wild = plan.position(1).to_vec();
    wild[1] += 0.3;
    assert!(tracker.step(0.001, &wild, &mut dq).is_err());
    tracker.brake(&mut dq).unwrap();
    // three in a row that agree with each other: the third is taken
    let mut jumped = plan.position(0).to_vec();
    jumped[0] += 0.3;
    let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
    tracker.step(0.0, plan.position(0), &mut dq).unwrap();
    let answers: Vec<bool> = (1..=3)
        .map(|k| {
            let ok = tracker.step(k as f64 * 1e-3, &jumped, &mut dq).is_ok();
            if !ok {
                tracker.brake(&mut dq).unwrap();
            }
            ok
        })
        .collect();
    assert_eq!(answers, [false, false, true]);
}

/// A stop of a tilting plan at any time, through the default 0.02 s lag,
/// told the lag or not: along its own path, its time slowed smoothly to
/// rest (the tilt follows as smoothly as in the plan). Delayed like the
/// plan it stops (the arm is where the reference was), stops at 0.8 s ran
/// 17-73 mm off.
/// A jerk-limited line stop stepped the tilt's angular velocity at its
/// corners: from 0.1 to 0.4 s (speeding up, tilting) the payload lifted off
/// and the tray ran 0.15-0.6 m off.
#[test]
fn a_tilting_plan_stops_within_the_payload_at_any_time() {
    let (robot, planned) = tilted_plan();
    assert!(planned.tilt.is_some());
    let mut worst = 0.0f64;
    // (also with the arm's 0.02 s lag given: the plan followed with its
    // reference delayed by it, the stop compared with its own now)
    for (k, arm_lag) in (0..18).flat_map(|k| [(k, 0.0), (k, 0.02)]) {
        let at = 0.05 + 0.1 * k as f64;
        let mut settings = SimulationSettings {
            event: Some(Event::Stop { at }),
            ..SimulationSettings::default()
        };
        settings.tracker.arm_lag = arm_lag;
        let closed = simulate(&robot, &planned, &settings, true).unwrap();
        assert!(closed.done, "stop at {at}, arm lag {arm_lag}");
        assert!(
            closed.max_path_error_m <= 0.01,
            "stop at {at}, arm lag {arm_lag}: {:.4} m off",
            closed.max_path_error_m
        );
        assert!(
            closed.final_reference_error_m <= 1e-3 && closed.final_target_error_m <= 1e-3,
            "stop at {at}: {closed:?}"
        );
        assert!(
            closed.payload.stable && closed.payload.max_tipping_usage <= 0.85,
            "stop at {at}: {:?}",
            closed.payload
        );
        worst = worst.max(closed.payload.max_tipping_usage);
        let maneuver = closed.maneuver.expect("a stop");
        assert!(
            maneuver.duration > 0.0 && maneuver.duration < 2.0,
            "{maneuver:?}"
        );
    }
    eprintln!("worst tipping usage over the stops: {worst:.3}");
}

/// A tilting plan at the joints' limits (the fast tilted plan: the
/// plywood block at 1 m/s and 30 m/s^3, its wrist at its acceleration
/// limit) stopped at any time, through an arm without lag and one with the
/// default 0.02 s: at rest on the stop's end, within the payload and the
/// joints' bounds, never taking longer than the rest of the plan (which
/// it is here: no warp of this plan fits the wrist's limit sooner). Its
/// warped stop held to the plan's snap cap ran the wrist into its limit:
/// stopped at 0.6 s without lag the tray ended 642 mm off, tipping 59.8.
/// The default tilted plan's stop mid-move is shorter than the rest of the
/// plan (a warp, not the plan itself).
#[test]
fn a_tilting_plan_at_its_joint_limits_stops_within_the_payload() {
    let robot = Robot::panda().unwrap();
    let request = PlanRequest {
        velocity: 1.0,
        jerk: 30.0,
        ..tilted_request()
    };
    let fast = plan(&robot, &request, &PlanSettings::default()).unwrap();
    let end = fast.ticks() as f64 * fast.period;
    // (through a 0.02 s lag this plan reaches 0.91-0.98 unstopped, its
    // tilt lagging its acceleration: a stop must load it no more)
    let unstopped = simulate(
        &robot,
        &fast,
        &SimulationSettings {
            lag: 0.02,
            ..SimulationSettings::default()
        },
        true,
    )
    .unwrap()
    .payload
    .max_tipping_usage;
    for lag in [0.0, 0.02] {
        for at in [0.1, 0.3, 0.6, 0.65, 0.9] {
            // (dropping cycles only through a lag, as the disturbance
            // matrix does: without one a dropped cycle is a step in every
            // joint's rate, which loses the block in the open loop too)
            let settings = SimulationSettings {
                lag,
                drop_every: if lag > 0.0 { 100 } else { 0 },
                event: Some(Event::Stop { at }),
                ..SimulationSettings::default()
            };
            let closed = simulate(&robot, &fast, &settings, true).unwrap();
            let p = &closed.payload;
            assert!(
                closed.done
                    && closed.final_reference_error_m <= 1e-3
                    && closed.final_target_error_m <= 1e-3,
                "lag {lag}, stop at {at}: {closed:?}"
            );
            let bound = if lag > 0.0 { unstopped + 1e-3 } else { 0.85 };
            assert!(
                p.stable && p.max_tipping_usage <= bound,
                "lag {lag}, at {at}: {p:?} (unstopped {unstopped:.3})"
            );
            assert!(
                closed.joint_acceleration_usage <= 0.95 + 1e-9
                    && closed.joint_jerk_usage <= 0.95 + 1e-9,
                "lag {lag}, at {at}: {closed:?}"
            );
            let maneuver = closed.maneuver.expect("a stop");
            assert!(maneuver.duration <= end - at + 2e-3, "{maneuver:?}");
        }
    }
    let (robot, tilted) = tilted_plan();
    let end = tilted.ticks() as f64 * tilted.period;
    let settings = SimulationSettings {
        event: Some(Event::Stop { at: 0.5 }),
        ..SimulationSettings::default()
    };
    let closed = simulate(&robot, &tilted, &settings, true).unwrap();
    let maneuver = closed.maneuver.expect("a stop");
    assert!(
        maneuver.duration < 0.6 * (end - 0.5) && closed.done,
        "{maneuver:?} of {end} s"
    );
}

/// A tilted tray's hold command accelerates along its tilt, so on a
/// tilting plan it levels the tray at `HOLD_LEVELLING` times the
/// orientation correction's angular acceleration. At 1x a +0.02 rad
/// joint-3 bump at 0.2 s, through a 0.02 s lag not told to the tracker,
/// the tray still tilted to speed up while a stop asked at 0.1 s slowed
/// it, ended 59.7 mm from the stop's end (and turned away from level only
/// at 4x, 135 mm); the same bump at 1.6 s through a 0.03 s lag told to the
/// tracker once ran 263 mm off after the plan's end and lost the block
/// (2.12, with the correction braking at half the payload's deceleration).
#[test]
fn a_tilted_trays_hold_levels_it_before_it_runs_away() {
    let (robot, plan) = tilted_plan();
    let bumped = |at: f64, lag: f64, arm_lag: f64, stop: Option<f64>| {
        let settings = SimulationSettings {
            lag,
            push: Some(Push {
                at,
                joint: 2,
                angle: 0.02,
            }),
            event: stop.map(|at| Event::Stop { at }),
            tracker: TrackerSettings {
                arm_lag,
                ..TrackerSettings::default()
            },
            ..SimulationSettings::default()
        };
        simulate(&robot, &plan, &settings, true).unwrap()
    };
    // (the bump at 0.2 s, while the tray tilts up, takes the payload to
    // 0.96 with or without the stop: a gap of its own)
    let stopped = bumped(0.2, 0.02, 0.0, Some(0.1));
    assert!(
        stopped.payload.stable
            && stopped.done
            && stopped.final_reference_error_m <= 1e-3
            && stopped.final_target_error_m <= 1e-3,
        "{stopped:?}"
    );
    let late = bumped(1.6, 0.03, 0.03, None);
    assert!(
        late.payload.max_tipping_usage <= 0.85 && late.done && late.final_target_error_m <= 1e-3,
        "{late:?}"
    );
    assert!(late.max_path_error_m < 0.02, "{}", late.max_path_error_m);
}

/// A tilting plan re-targeted from rest glides (the nonic smoothstep along
/// the line, its duration the shortest the arm and the payload take on the
/// kinematics), so its tilt turns without steps: back 0.2 m from the end of
/// the default tilted move, through no lag and through 0.02 s told to the
/// tracker, within 0.5 mm of its path and 0.6 of the payload's limit, on
/// its target. The jerk-limited line it took before ran 12.8 mm (22.4 mm
/// through the lag) off at the filter's bound, 0.80.
#[test]
fn a_tilting_plan_glides_to_a_new_target_from_rest() {
    let (robot, plan) = tilted_plan();
    for lag in [0.0, 0.02] {
        let settings = SimulationSettings {
            lag,
            drop_every: 0,
            event: Some(Event::Retarget {
                at: 2.0,
                to: [0.0, 0.2, 0.0],
            }),
            tracker: TrackerSettings {
                arm_lag: lag,
                ..TrackerSettings::default()
            },
            ..SimulationSettings::default()
        };
        let closed = simulate(&robot, &plan, &settings, true).unwrap();
        let maneuver = closed.maneuver.expect("a re-target");
        assert!(
            (maneuver.distance - 0.2).abs() < 1e-9 && maneuver.duration < 1.0,
            "lag {lag}: {maneuver:?}"
        );
        assert!(
            closed.max_path_error_m < 5e-4
                && closed.payload.max_tipping_usage < 0.6
                && closed.done
                && closed.final_target_error_m <= 1e-3,
            "lag {lag}: {closed:?}"
        );
    }
}

/// A lagging arm with its lag modelled (`TrackerSettings::arm_lag`): the
/// filter's prediction is the simulated tray's balance, and the commands
/// lead the lag, so the tray keeps to the reference. Without the model the
/// arm trails by about `lag v`, and the correction catching up uses more
/// of the payload: at the filter's bound through 0.01 and 0.02 s (0.80),
/// 0.73 through 0.05 s, where the tray leans into the refused catching up
/// (`TrackerSettings::lean_share`; 0.80 level).
#[test]
fn a_modelled_lag_is_led_and_its_tray_judged_as_it_moves() {
    let (robot, plan) = default_plan();
    let run = |lag: f64, arm_lag: f64| {
        let settings = SimulationSettings {
            lag,
            drop_every: 0,
            tracker: TrackerSettings {
                arm_lag,
                ..TrackerSettings::default()
            },
            ..SimulationSettings::default()
        };
        simulate(&robot, &plan, &settings, true).unwrap()
    };
    for lag in [0.01, 0.02, 0.05] {
        let led = run(lag, lag);
        let unled = run(lag, 0.0);
        let predicted = led.filter.unwrap().max_tipping_usage;
        assert!(
            (led.payload.max_tipping_usage - predicted).abs() < 2e-3,
            "lag {lag}: simulated {} predicted {predicted}",
            led.payload.max_tipping_usage
        );
        // the plan's own 0.7, not the bound's 0.8
        assert!(led.payload.max_tipping_usage < 0.72, "{lag}: {led:?}");
        println!(
            "lag {lag}: led {:.4} (predicted {predicted:.4}), {:.3e} m; unled {:.4}, {:.3e} m",
            led.payload.max_tipping_usage,
            led.max_reference_error_m,
            unled.payload.max_tipping_usage,
            unled.max_reference_error_m
        );
        assert!(
            unled.payload.max_tipping_usage > led.payload.max_tipping_usage + 0.015,
            "{lag}"
        );
        assert!(
            led.max_reference_error_m < 0.5 * unled.max_reference_error_m,
            "lag {lag}: {} against {}",
            led.max_reference_error_m,
            unled.max_reference_error_m
        );
        assert!(led.done && led.final_reference_error_m < 1e-6);
        let joints = led
            .joint_velocity_usage
            .max(led.joint_acceleration_usage)
            .max(led.joint_jerk_usage);
        assert!(
            joints <= waiter::track::RATE_LIMIT_SHARE + 1e-9,
            "{lag}: {joints}"
        );
    }
    // without lag the model is the plain filter, to the bit
    let plain = run(0.0, 0.0);
    let short = run(0.0, 0.5 * DT);
    assert_eq!(plain.tray, short.tray);
}

/// The first measurement is the stream's start, at the plan's first joints:
/// a first `t` of 1 s used to drive the tray straight at the reference's
/// point there (275 mm off), a first `q` 1 rad off to start 294 mm away.
/// A second of refused lines answered with the braking command, which the
/// arm obeys, does not lock the tracker (600 did): the next good line is expected
/// where the braking commands took the arm (every later one was refused,
/// "0.12 from where the last measurement and commands put it"). A
/// re-target after the stop it made on its own ends that stop, and says so.
/// An absurd time is named short.
#[test]
fn the_first_line_is_the_start_and_a_long_braking_run_does_not_lock_the_tracker() {
    let (robot, plan) = default_plan();
    let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
    let mut q = plan.position(0).to_vec();
    let mut dq = vec![0.0; 7];
    let e = tracker.step(1.0, &q, &mut dq).unwrap_err().to_string();
    assert!(e.contains("stream's start"), "{e}");
    let e = tracker.step(1e300, &q, &mut dq).unwrap_err().to_string();
    assert!(e.len() < 200, "{e}");
    let mut off = q.clone();
    off[1] += 0.5;
    let e = tracker.step(0.0, &off, &mut dq).unwrap_err().to_string();
    assert!(e.contains("plan's start") && e.contains("q2"), "{e}");
    for k in 0..600 {
        tracker.step(k as f64 * DT, &q, &mut dq).unwrap();
        q.iter_mut().zip(&dq).for_each(|(q, v)| *q += v * DT);
    }
    assert!(tracker.stopped_itself().is_none());
    // a second of lines that cannot be used, each answered with the brake
    for _ in 0..1000 {
        tracker.brake(&mut dq).unwrap();
        q.iter_mut().zip(&dq).for_each(|(q, v)| *q += v * DT);
    }
    assert_eq!(
        tracker.stopped_itself(),
        Some(waiter::track::MEASUREMENT_REFUSED)
    );
    // the arm came to rest; the next good lines are taken, and the tray
    // is brought to the stop's end (braked blind, it ran past it)
    assert!(dq.iter().all(|v| v.abs() < 1e-6), "{dq:?}");
    let mut k = 1600;
    let mut done = false;
    for _ in 0..2000 {
        done = tracker.step(k as f64 * DT, &q, &mut dq).unwrap().done;
        q.iter_mut().zip(&dq).for_each(|(q, v)| *q += v * DT);
        k += 1;
    }
    assert!(done);
    // a re-target to the plan's end, on the line: the stop is over
    let end = plan.path.position(plan.path.duration());
    let here = tracker.reference_position(k as f64 * DT);
    assert!((end - here).norm() > 0.05);
    tracker.retarget(k as f64 * DT, end.into()).unwrap();
    assert!(tracker.stopped_itself().is_none());
    for _ in 0..3000 {
        let status = tracker.step(k as f64 * DT, &q, &mut dq).unwrap();
        assert!(status.stopped_itself.is_none());
        done = status.done;
        q.iter_mut().zip(&dq).for_each(|(q, v)| *q += v * DT);
        k += 1;
    }
    assert!(done);
    let tip = robot.working_chain().tip_frame(&q).unwrap().translation;
    assert!((tip - end).norm() < 1e-3, "{}", (tip - end).norm());
}

/// Braking never speeds a joint up: after a 0.09 rad bump on joint 2 (taken:
/// within `max_joint_jump`), which tilts the tray by about as much, every
/// line is unusable, and every braking answer keeps each joint between its
/// last command and rest, down to rest inside the joint limits. (The
/// braking command was drawn from the command the measured tilt
/// compensates, which accelerates a tilted tray: a new user's bridge drove
/// joints 2 and 4 at 95% of their speed 0.9 rad past their limits.)
#[test]
fn braking_never_speeds_a_joint_up() {
    let (robot, plan) = default_plan();
    let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
    let mut q = plan.position(0).to_vec();
    let mut dq = vec![0.0; 7];
    for k in 0..=800 {
        if k == 800 {
            q[1] += 0.09;
        }
        tracker.step(k as f64 * DT, &q, &mut dq).unwrap();
        q.iter_mut().zip(&dq).for_each(|(q, v)| *q += v * DT);
    }
    let mut last = dq.clone();
    for k in 801..2500 {
        tracker.brake(&mut dq).unwrap();
        for (i, (now, before)) in dq.iter().zip(&last).enumerate() {
            assert!(
                now.abs() <= before.abs() + 1e-9 && now * before >= -1e-12,
                "tick {k}, joint {}: {before} -> {now}",
                i + 1
            );
        }
        last.copy_from_slice(&dq);
        q.iter_mut().zip(&dq).for_each(|(q, v)| *q += v * DT);
    }
    assert!(dq.iter().all(|v| v.abs() < 1e-9), "{dq:?}");
    for (joint, x) in robot.working_chain().joints().iter().zip(&q) {
        assert!(
            *x >= joint.limits.lower && *x <= joint.limits.upper,
            "{q:?}"
        );
    }
}

/// A tilting plan re-targeted while it moves is refused, naming the
/// target as asked and what to do (its line's jerk steps at the start, so
/// the tilt's angular acceleration spikes: 11-17 times the payload's limit
/// in the reference itself; accepted, a re-target at 1.4-1.5 s of the
/// default tilted move ran 0.2-0.7 m off, one at 0.8 s reached 0.80); from
/// rest it glides (`a_tilting_plan_glides_to_a_new_target_from_rest`). A
/// level plan's refusal in `simulate` names the target as asked, from the
/// start tray position.
#[test]
fn a_tilting_plan_retargets_and_a_refusal_names_the_target_as_asked() {
    let (robot, tilted) = tilted_plan();
    for at in [0.8, 1.4, 1.5] {
        let settings = SimulationSettings {
            event: Some(Event::Retarget {
                at,
                to: [0.0, 0.3, 0.0],
            }),
            ..SimulationSettings::default()
        };
        let err = simulate(&robot, &tilted, &settings, true)
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("target [0, 0.3, 0] refused: ")
                && err.contains("stop, then re-target from rest"),
            "{at}: {err}"
        );
    }
    let (robot, level) = default_plan();
    let settings = SimulationSettings {
        event: Some(Event::Retarget {
            at: 0.8,
            to: [0.0, 0.7, 0.0],
        }),
        ..SimulationSettings::default()
    };
    let err = simulate(&robot, &level, &settings, true).unwrap_err();
    assert!(
        err.to_string().starts_with("target [0, 0.7, 0] refused: "),
        "{err}"
    );
}

/// The tray's position on an ideal arm (no lag) tracked from `from` to
/// `to` (s), `q` advanced by each command; the tracker's status of the
/// last tick.
fn track_ideal(
    tracker: &mut Tracker,
    q: &mut [f64],
    from: f64,
    to: f64,
) -> waiter::track::TrackStatus {
    let mut dq = [0.0; 7];
    let mut status = None;
    let mut t = from;
    while t < to - 0.5 * DT {
        status = Some(tracker.step(t, q, &mut dq).unwrap());
        q.iter_mut().zip(&dq).for_each(|(q, v)| *q += v * DT);
        t += DT;
    }
    status.unwrap()
}

/// The plan's delay 0.1 s after a +0.01 rad joint-1 bump at `at` (s) of an
/// ideal arm tracking `plan`.
fn delay_after_a_bump(robot: &Robot, plan: &Plan, at: f64) -> f64 {
    let mut tracker = Tracker::new(robot, plan, TrackerSettings::default()).unwrap();
    let mut q = plan.position(0).to_vec();
    track_ideal(&mut tracker, &mut q, 0.0, at);
    q[0] += 0.01;
    track_ideal(&mut tracker, &mut q, at, at + 0.1);
    tracker.plan_delay()
}

/// A bump's step along the path while the default move cruises re-times
/// the plan: its time moves by the step's part along the path over the
/// speed (a joint-1 bump of +-0.01 rad: about 2.6 mm, 9 ms), the tray is
/// then compared with the plan there, only across it, and it ends on the
/// plan's end at the delay's later (or earlier) time. Where the path's
/// velocity changes over the step (speeding up at 0.1 s) or on a tilting
/// plan the plan is not re-timed; without a bump, through a 0.02 s lag the
/// tracker is not told of, it never is.
#[test]
fn a_bump_along_the_path_re_times_the_plan() {
    let (robot, plan) = default_plan();
    let chain = robot.working_chain();
    let end = plan.path.position(plan.path.duration());
    for angle in [0.01, -0.01] {
        let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
        let mut q = plan.position(0).to_vec();
        track_ideal(&mut tracker, &mut q, 0.0, 1.0);
        assert_eq!(tracker.plan_delay(), 0.0);
        let before = chain.tip_frame(&q).unwrap().translation;
        let velocity = (plan.path.position(tracker.path_time(1.0) + 1e-4)
            - plan.path.position(tracker.path_time(1.0)))
            / 1e-4;
        q[0] += angle;
        let step = chain.tip_frame(&q).unwrap().translation - before;
        let along = step.dot(&velocity.normalize());
        assert!(along.abs() > 2e-3, "{along}");
        let status = track_ideal(&mut tracker, &mut q, 1.0, 1.001);
        // (the tray moved on by one tick of the plan's velocity meanwhile)
        let delay = tracker.plan_delay();
        assert!(
            (delay + along / velocity.norm()).abs() < 1e-4,
            "{angle}: delay {delay}, step along {along} at {}",
            velocity.norm()
        );
        // compared across the path only
        let across = (step - velocity.normalize() * along).norm();
        assert!(
            (status.position_error - across).abs() < 2e-4,
            "{angle}: {} vs {across}",
            status.position_error
        );
        let finish = plan.duration() + delay;
        let status = track_ideal(&mut tracker, &mut q, 1.001, finish + 0.3);
        assert!(status.done, "{angle}");
        let at = chain.tip_frame(&q).unwrap().translation;
        assert!((at - end).norm() < 1e-4, "{angle}: {}", (at - end).norm());
    }
    // speeding up: the velocity would step by more than a millimetre per
    // second, not re-timed
    assert_eq!(delay_after_a_bump(&robot, &plan, 0.1), 0.0);
    // a tilting plan: its tilt follows its time
    let (robot, tilted) = tilted_plan();
    assert_eq!(delay_after_a_bump(&robot, &tilted, 1.0), 0.0);
    // a lag the tracker is not told of
    let (robot, plan) = default_plan();
    let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
    let mut q = plan.position(0).to_vec();
    let mut actual = [0.0; 7];
    let mut dq = [0.0; 7];
    for k in 0..plan.ticks() {
        tracker.step(k as f64 * DT, &q, &mut dq).unwrap();
        for i in 0..7 {
            actual[i] += (dq[i] - actual[i]) * (DT / 0.02);
            q[i] += actual[i] * DT;
        }
        assert_eq!(tracker.plan_delay(), 0.0, "tick {k}");
    }
}

/// A re-target 20-200 ms after a 0.02 rad bump on any joint, either sign,
/// back or forward along the line, through no lag or a 0.02 s lag the
/// tracker is told of, is accepted and ends on its target within the
/// payload's 0.85: its replay closes the bump's offset as the tracker's
/// correction does (braking-aware), not at the proportional gain at once,
/// which asked joint 2 for 12-15 rad/s^2 and refused 154 of these 168. A
/// target out of reach is still refused.
#[test]
fn a_re_target_right_after_a_bump_is_replayed_as_the_tracker_corrects() {
    let (robot, plan) = default_plan();
    let mut refused = Vec::new();
    for joint in 0..7 {
        for angle in [0.02, -0.02] {
            for (at, to, lag) in [(1.02, 0.3, 0.0), (1.1, 0.5, 0.02), (1.2, 0.3, 0.02)] {
                let mut settings = SimulationSettings {
                    lag,
                    drop_every: if lag > 0.0 { 100 } else { 0 },
                    push: Some(Push {
                        at: 1.0,
                        joint,
                        angle,
                    }),
                    event: Some(Event::Retarget {
                        at,
                        to: [0.0, to, 0.0],
                    }),
                    ..SimulationSettings::default()
                };
                settings.tracker.arm_lag = lag;
                match simulate(&robot, &plan, &settings, true) {
                    Ok(closed) => {
                        let case = format!("joint {} {angle} at {at} to {to}", joint + 1);
                        assert!(
                            closed.done && closed.final_target_error_m < 1e-3,
                            "{case}: {} m off",
                            closed.final_target_error_m
                        );
                        assert!(
                            closed.payload.max_tipping_usage <= 0.85,
                            "{case}: {}",
                            closed.payload.max_tipping_usage
                        );
                    }
                    Err(e) => refused.push(format!("joint {} {angle} at {at}: {e}", joint + 1)),
                }
            }
        }
    }
    assert!(refused.is_empty(), "{refused:#?}");
    let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
    let mut q = plan.position(0).to_vec();
    track_ideal(&mut tracker, &mut q, 0.0, 1.0);
    q[3] -= 0.02;
    track_ideal(&mut tracker, &mut q, 1.0, 1.05);
    let origin = plan.path.points()[0];
    let err = tracker
        .retarget(1.05, [origin.x, origin.y + 0.75, origin.z])
        .unwrap_err();
    assert_eq!(err.exit_code(), 3, "{err}");
}
