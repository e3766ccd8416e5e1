//! The closed loop's promise under disturbances (issue 23): on the default
//! plan, a blended corner and a tilting plan, a bump on each of the 7
//! joints, both signs, 0.002 to 0.02 rad, at three times, through an arm
//! with a lag of 0, 0.01 or 0.03 s, dropping every 100th cycle when it
//! lags. In every case the
//! simulated tray keeps the payload within 0.85 of its static limits (the
//! 3D balance condition on the simulated tray's motion, either side of the
//! bump), the commands within 95% of every joint limit, and the tray is
//! back within 1 mm of its path for good (settled, to the end of the run)
//! within 0.5 s, and ends on its target. The open loop of the same case is
//! measured beside it. (Judged at the first return within 1 mm instead, a
//! tray that came back and left again passed: the default plan's late
//! cases below were "back" in 0.15 s.)

mod common;

use std::sync::OnceLock;

use common::rapier::{carry_with_jump, scaled, Outcome};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use waiter::plan::{plan, Plan, PlanRequest, PlanSettings};
use waiter::robot::Robot;
use waiter::simulate::{simulate, LoopReport, Push, SimulationSettings};
use waiter::tilt::Tilt;

/// The payload usage the closed loop must keep to.
const PAYLOAD_BOUND: f64 = waiter::simulate::KEPT_USAGE;
/// The joint-limit share its commands must keep to.
const JOINT_BOUND: f64 = 0.95;
/// Back within 1 mm of the path for good within this time after the bump
/// (s).
const RECOVERY: f64 = 0.5;

fn robot() -> &'static Robot {
    static ROBOT: OnceLock<Robot> = OnceLock::new();
    ROBOT.get_or_init(|| Robot::panda().unwrap())
}

fn planned(request: PlanRequest) -> Plan {
    plan(robot(), &request, &PlanSettings::default()).unwrap()
}

/// The three plans of the matrix: the default move, a blended corner, the
/// tilting default move.
fn plans() -> &'static [(&'static str, Plan)] {
    static PLANS: OnceLock<Vec<(&'static str, Plan)>> = OnceLock::new();
    PLANS.get_or_init(|| {
        let default = PlanRequest::paper_default().unwrap();
        vec![
            ("default", planned(default.clone())),
            (
                "corner",
                planned(PlanRequest {
                    points: vec![[0.25, 0.0, 0.0], [0.25, 0.25, 0.0]],
                    blend: 0.03,
                    ..default.clone()
                }),
            ),
            (
                "tilted",
                // planned for the closed loop, as `waiter simulate --tilt`
                // plans it: the search leaves the tracker room
                planned(PlanRequest {
                    order: 5,
                    tilt: Some(Tilt {
                        joint_share: waiter::tilt::TRACKED_JOINT_SHARE,
                        ..Tilt::default()
                    }),
                    ..default
                }),
            ),
        ]
    })
}

/// One case: the closed and the open loop. The tracker is given the arm's
/// lag (`TrackerSettings::arm_lag`, the lag simulated): a level plan leads
/// it, a tilting plan delays its reference by it.
fn run(plan: &Plan, lag: f64, drop_every: usize, push: Push) -> (LoopReport, LoopReport) {
    let mut settings = SimulationSettings {
        lag,
        drop_every,
        push: Some(push),
        ..SimulationSettings::default()
    };
    settings.tracker.arm_lag = lag;
    (
        simulate(robot(), plan, &settings, true).unwrap(),
        simulate(robot(), plan, &settings, false).unwrap(),
    )
}

/// What is wrong with a closed loop's case, if anything.
fn judge(closed: &LoopReport, bound: f64, recovery: f64) -> Option<String> {
    let p = &closed.payload;
    let mut wrong = Vec::new();
    if !(p.max_tipping_usage <= bound && p.min_normal_load > 0.0) {
        wrong.push(format!("tipping usage {:.3}", p.max_tipping_usage));
    }
    if let Some(s) = p.max_sliding_usage.filter(|s| *s > bound) {
        wrong.push(format!("sliding usage {s:.3}"));
    }
    let joints = closed
        .joint_velocity_usage
        .max(closed.joint_acceleration_usage)
        .max(closed.joint_jerk_usage);
    if joints > JOINT_BOUND + 1e-9 {
        wrong.push(format!(
            "joint usage {:.3}/{:.3}/{:.3}",
            closed.joint_velocity_usage, closed.joint_acceleration_usage, closed.joint_jerk_usage
        ));
    }
    match closed.settled_within_1mm_after_s {
        Some(s) if s <= recovery => {}
        other => wrong.push(format!("settled within 1 mm after {other:?}")),
    }
    // (on its target: a tracker that stopped on its own ends off it)
    if !(closed.done
        && closed.final_reference_error_m <= 1e-3
        && closed.final_target_error_m <= 1e-3)
    {
        wrong.push(format!(
            "ends {:.3} mm off its target{}",
            closed.final_target_error_m * 1e3,
            closed
                .stopped_itself
                .map_or(String::new(), |why| format!(" ({why})"))
        ));
    }
    (!wrong.is_empty()).then(|| wrong.join(", "))
}

/// Every case of the matrix for one plan (2 cores: two threads).
/// Every case within `PAYLOAD_BOUND` and `RECOVERY`.
fn matrix(name: &str, plan: &Plan, lags: &[f64]) {
    let times = [0.4, 0.8, 1.2].map(|t: f64| t.min(plan.duration() - 0.1));
    let mut cases = Vec::new();
    for joint in 0..7 {
        for sign in [1.0, -1.0] {
            for angle in [0.002, 0.02] {
                for &lag in lags {
                    for at in times {
                        cases.push((
                            lag,
                            Push {
                                at,
                                joint,
                                angle: sign * angle,
                            },
                        ));
                    }
                }
            }
        }
    }
    let failures: Vec<String> = std::thread::scope(|scope| {
        let half = cases.len() / 2;
        let handles: Vec<_> = [&cases[..half], &cases[half..]]
            .into_iter()
            .map(|chunk| {
                scope.spawn(move || {
                    let mut failures = Vec::new();
                    let mut worst = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
                    for &(lag, push) in chunk {
                        // (a dropped cycle doubles one tick's acceleration
                        // on an arm without lag: 1.4 = 2 x 0.7 in the open
                        // loop too; drops are simulated with the lags)
                        let drop_every = if lag > 0.0 { 100 } else { 0 };
                        let (closed, open) = run(plan, lag, drop_every, push);
                        worst.0 = worst.0.max(closed.payload.max_tipping_usage);
                        worst.1 = worst.1.max(open.payload.max_tipping_usage);
                        worst.2 = worst.2.max(closed.settled_within_1mm_after_s.unwrap_or(9.0));
                        worst.3 = worst.3.max(closed.max_path_error_after_recovery_m.unwrap_or(0.0));
                        let case = |wrong: String| {
                            format!(
                                "{name}: joint {} {:+} rad at {} s, lag {lag}: {wrong} (open loop {:.3})",
                                push.joint + 1,
                                push.angle,
                                push.at,
                                open.payload.max_tipping_usage
                            )
                        };
                        if let Some(wrong) = judge(&closed, PAYLOAD_BOUND, RECOVERY) {
                            failures.push(case(wrong));
                        }
                    }
                    println!(
                        "{name}: worst closed-loop tipping usage {:.3} (open loop {:.3}), slowest recovery {:.3} s, farthest from the path 0.2 s after the bump {:.1} mm",
                        worst.0, worst.1, worst.2, worst.3 * 1e3
                    );
                    failures
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// 252 cases, all within the payload's and the joints' bounds (without
/// the arm's lag modelled, joint 5 +0.02 rad at 0.4 s with a 0.03 s lag
/// reached 0.868, its open loop 0.928), all back within 1 mm for good in
/// 0.5 s (the slowest 0.20 s). A -0.02 rad bump on joint 4, 5 or 6 at
/// 1.2 s sets the tray about 3 mm back along the path while it cruises;
/// caught up, that speed could not be braked again once the plan braked at
/// its margin (0.7, the filter's bound 0.8): the tray ran up to 11.5 mm
/// past the path's end, back there 0.81-1.10 s after the bump (6 cases).
/// The step along the path now re-times the plan (`retime` module).
#[test]
fn the_default_plan_keeps_the_payload_through_every_bump() {
    matrix("default", &plans()[0].1, &[0.0, 0.01, 0.03]);
}

/// 168 cases, all within the payload's and the joints' bounds (worst
/// 0.825), all settled within 0.5 s (at most 0.498 s). The hardest are
/// +0.02 rad on joint 2 at 0.8 and 1.2 s: it tilts the tray by about as
/// much, and its gravity alone loads the block by 0.35 of its braking
/// limit, on top of the plan's 0.7 in the corner (the open loop reaches
/// 1.05), and it steps the tray 4 mm ahead along the first leg while the
/// plan brakes there at its margin. On a level tray the payload then has
/// only the 0.1 between the plan's margin and the filter's bound to brake
/// harder: the tray ran up to 13 mm past the first leg and settled after
/// 0.53-0.83 s (4 cases; 15 in 0.505-1.007 s while the tilt was corrected
/// about the tray's origin at 1 rad/s^2, the step back along the path
/// caught up while the plan braked, and the correction's rate was split
/// across and along the turning path). Leaned back into the braking
/// (`TrackerSettings::lean_share`), gravity carries the braking the level
/// tray refuses (a plan at margin 0.6 still took 0.56-0.62 s level at 1
/// rad/s^2; levelled at 5 rad/s^2, the block reached 0.92 through a 0.01
/// s lag; re-timed to where the tray is, the reference brakes less than
/// the tray still must, 0.86-0.87 s).
/// The same bump the other way steps the tray back, and the plan is
/// re-timed (`RETIME_EASING_CHANGE`): 0.18-0.20 s. +0.02 rad on joints 1
/// and 3 at 0.8 s correct across the path before the corner, and braked
/// in it along the block's narrow axis they took 0.60-0.66 s while the
/// correction's rate was split across and along the turning tangent (the
/// part across it a quarter of what the payload admits of the whole);
/// taken whole, 0.12-0.13 s.
/// With a lag of 0.01 s, the tick after a
/// tilting bump reached 0.89-0.97 while the filter, held by the joints,
/// kept the tracker's command: it now also tries the command the measured
/// tilt compensates (as far as the joints admit) and takes the least
/// loading (0.850 at most; 0.825 since the hold command turns the tray
/// level). A lag of 0.03 s takes the corner to 1.05 even
/// in the open loop. (Joint 1, 3 and 5 bumps leaving the corner used to
/// take 0.84 s: their along-the-path correction, admitted while the across
/// one was held back, ran the tray off the curving path.)
#[test]
fn a_blended_corner_keeps_the_payload_through_every_bump() {
    matrix("corner", &plans()[1].1, &[0.0, 0.01]);
}

/// 252 cases, tracked with the arm's lag given: the feedback compares the
/// tray with the reference that long ago (fed forward with the reference
/// now), where a lagging arm is. The filter judges each command at the
/// orientation the arm will execute it at: the measured one, turned by the
/// commands' lead over the measurements. Judged at the measured, lagging
/// tilt instead, a lag of 0.02 s used to leave the tray 0.15-0.38 m behind.
///
/// A +0.02 rad bump on joint 1 or 3 at 1.2 s with no lag, while the tray
/// tilts to brake, used to reach 1.00 and 1.13: the reference asked every
/// joint for a step in its rate that their jerk limits refuse, and the
/// joints clamped on their own took the tray past the payload's bound. The
/// filter now falls back on the last command continued at its rate (no
/// jerk), towards the payload's point: 0.80 and 0.81.
///
/// Every case settles within 0.5 s. At 0.03 s, compared with the reference
/// now, the closed loop was more than 1 mm off the path even without a
/// bump (chasing the lag: 4.4 mm, tipping 0.80 against the open loop's
/// 0.42): all 84 settled only at the end of the motion, up to 1.31 s
/// after the bump; now within 0.21 s (worst 0.791).
#[test]
fn a_tilting_plan_keeps_the_payload_through_every_bump() {
    let plan = &plans()[2].1;
    matrix("tilted", plan, &[0.0, 0.01]);
    matrix("tilted, lag 0.03 s", plan, &[0.03]);
}

/// A tilting plan bumped 0.2 and 0.15 s before its end (-0.02 rad on joint
/// 2, a lag of 0.01 s, drops): the reference is no longer admissible and
/// the filter draws from its hold command, which kept the turning tray
/// turning and compensated its growing tilt by accelerating it: 0.38 and
/// 0.49 m off, the payload lost (tipping 13,715 and 11,258). The hold now
/// turns the tray level: the payload is kept (0.90 at most), though the
/// tray still ran 0.10-0.15 m off before it came back. With the arm's lag
/// given (`arm_lag`, the reference delayed by it) it runs 9 mm off and
/// settles in 0.16-0.17 s, at 0.904 and 0.807 (0.896 and 0.847 without);
/// with the correction braking at a quarter of the payload's deceleration
/// (not half) 0.814 and 0.762, settled in 0.10-0.12 s.
#[test]
fn a_tilting_plan_bumped_near_its_end_keeps_the_payload() {
    let plan = &plans()[2].1;
    for at in [1.55, 1.618] {
        let (closed, _) = run(
            plan,
            0.01,
            100,
            Push {
                at,
                joint: 1,
                angle: -0.02,
            },
        );
        let p = &closed.payload;
        assert!(
            p.stable && p.max_tipping_usage <= PAYLOAD_BOUND,
            "at {at} s: {p:?}, {:.3} m off",
            closed.max_path_error_m
        );
        assert!(
            closed.max_path_error_m < 0.02,
            "{}",
            closed.max_path_error_m
        );
        let settled = closed.settled_within_1mm_after_s.unwrap();
        assert!(settled <= RECOVERY, "at {at} s: settled after {settled} s");
    }
}

/// The simulated tray's pose at time `t` (s) of a loop: positions linear
/// between ticks, rotations spherically; the tick before the bump is
/// interpolated towards the bumped pose with the bump undone (the engine
/// moves tray and object by the bump at once).
fn tray_pose(report: &LoopReport, dt: f64, t: f64) -> (Vector3<f64>, Matrix3<f64>) {
    let x = (t / dt).clamp(0.0, (report.tray.len() - 1) as f64);
    let k = (x.floor() as usize).min(report.tray.len() - 2);
    let s = x - k as f64;
    let ((p0, r0), (mut p1, mut r1)) = (report.tray[k], report.tray[k + 1]);
    if let Some((at, (shift, turn))) = report.bump {
        if k + 1 == (at / dt).round() as usize {
            p1 = turn.transpose() * (p1 - shift);
            r1 = turn.transpose() * r1;
        }
    }
    let q0 = UnitQuaternion::from_matrix(&r0);
    let q1 = UnitQuaternion::from_matrix(&r1);
    (
        p0 + (p1 - p0) * s,
        q0.slerp(&q1, s).to_rotation_matrix().into_inner(),
    )
}

/// rapier3d with the plywood-equivalent block on the simulated arm's tray:
/// the table (joints 4, 3 and 1 bumped by up to 0.02 rad at 1 s,
/// lag 0.02 s, drops) and the matrix's hardest cases, on the default plan,
/// the corner and the tilting one. Where the balance condition keeps the closed loop
/// within 0.85, the block stays on rapier's tray too; the open loop is
/// carried beside it.
#[test]
fn rapier_keeps_the_block_up_through_the_bumps_in_closed_loop() {
    let cases = [
        (0, 0.02, 3, 0.005, 1.0),
        (0, 0.02, 3, 0.02, 1.0),
        (0, 0.02, 3, -0.02, 1.0),
        (0, 0.02, 2, 0.02, 1.0),
        (0, 0.02, 0, 0.02, 1.0),
        (0, 0.01, 4, 0.02, 0.4),
        (1, 0.01, 5, -0.02, 1.2),
        (2, 0.01, 3, 0.02, 0.8),
        (2, 0.0, 1, -0.02, 0.4),
    ];
    for (which, lag, joint, angle, at) in cases {
        let (name, plan) = &plans()[which];
        let block = if plan.tilt_reference.is_some() {
            scaled(1.0)
        } else {
            scaled(3.0)
        };
        let drop_every = if lag > 0.0 { 100 } else { 0 };
        let (closed, open) = run(plan, lag, drop_every, Push { at, joint, angle });
        let dt = plan.period;
        let carried = |report: &LoopReport| {
            let duration = (report.tray.len() - 1) as f64 * dt;
            carry_with_jump(
                block,
                1.5,
                &plan.in_tray,
                duration,
                |t| tray_pose(report, dt, t),
                report.bump,
                false,
            )
        };
        let (outcome, turn, slip) = carried(&closed);
        let (open_outcome, open_turn, _) = carried(&open);
        println!(
            "{name}: joint {} {angle:+} rad at {at} s, lag {lag}: closed loop {outcome:?} \
             (turned {turn:.4} rad, slipped {slip:.4} m, balance usage {:.3}); open loop \
             {open_outcome:?} (turned {open_turn:.4} rad, usage {:.3})",
            joint + 1,
            closed.payload.max_tipping_usage,
            open.payload.max_tipping_usage
        );
        // (the corner case reached 0.906 before the filter tried the
        // command the tilt compensates: 0.847)
        assert!(closed.payload.max_tipping_usage <= PAYLOAD_BOUND);
        assert_eq!(outcome, Outcome::Stays, "{name}");
    }
    // the engine tells: the default move 1.5x faster (2.25x the
    // acceleration, usage 1.58) tips the same block over
    let plan = &plans()[0].1;
    let fast = common::rapier::carry(
        scaled(3.0),
        1.5,
        &plan.in_tray,
        plan.duration() / 1.5,
        |t| plan.tray_pose(1.5 * t),
    );
    assert_eq!(fast.0, Outcome::Tips, "{fast:?}");
}

/// Near the arm's reach (the fitted 0.4 m outward move ends with the
/// Jacobian's smallest singular value at 0.017, the default move keeps
/// 0.149), a 0.01 rad joint-2 bump 0.2 s before the end asked joints 2, 4
/// and 6 for 1-2 rad/s of correction; through the arm's lag it passed the
/// stretched elbow, the tray turned 81 degrees and the block was lost
/// (tipping 106). The corrections' joint speeds are now bounded
/// (`CORRECTION_JOINT_SHARE`): tracked anyway (`min_singular_value` 0),
/// that case keeps the payload and ends on its target; with the default
/// settings the plan is refused, the value named.
#[test]
fn near_the_arms_reach_a_plan_is_refused_and_a_bounded_correction_keeps_the_payload() {
    let request = PlanRequest {
        points: vec![[0.4, 0.0, 0.0]],
        ..PlanRequest::paper_default().unwrap()
    };
    // (fitted to the closed loop's share of the joints, as `simulate` fits)
    let mut fit = PlanSettings::default();
    fit.verify.joint_share = waiter::tilt::TRACKED_JOINT_SHARE;
    let plan = waiter::plan::plan_fit(robot(), &request, &fit, |_| {}).unwrap();
    let Err(refused) = waiter::track::Tracker::new(robot(), &plan, Default::default()) else {
        panic!("a plan 0.017 from a singularity is refused");
    };
    let message = refused.to_string();
    assert_eq!(refused.exit_code(), 3, "{message}");
    assert!(
        message.contains("0.0167") && message.contains("min_singular_value"),
        "{message}"
    );

    // fitted to the joints' whole limits (`waiter plan --fit`), it is
    // refused for the closed loop's share first (the tracker keeps 95%)
    let full = waiter::plan::plan_fit(robot(), &request, &PlanSettings::default(), |_| {}).unwrap();
    let Err(refused) = waiter::track::Tracker::new(robot(), &full, Default::default()) else {
        panic!("a plan at the joints' whole limits is refused");
    };
    assert!(
        refused
            .to_string()
            .contains("within 90% of every joint limit"),
        "{refused}"
    );
    // 0.39 m keeps 0.047 to its end, but 20 mm past it (where a bump mid-way
    // ran the tray while it braked, tipping 32,272) is out of reach
    let closer = PlanRequest {
        points: vec![[0.39, 0.0, 0.0]],
        ..request.clone()
    };
    let closer = waiter::plan::plan_fit(robot(), &closer, &fit, |_| {}).unwrap();
    let Err(refused) = waiter::track::Tracker::new(robot(), &closer, Default::default()) else {
        panic!("a plan whose tray 20 mm past its end is out of reach is refused");
    };
    assert!(
        refused.to_string().contains("20 mm past its end"),
        "{refused}"
    );

    let mut settings = SimulationSettings {
        lag: 0.02,
        drop_every: 100,
        push: Some(Push {
            at: 2.26,
            joint: 1,
            angle: 0.01,
        }),
        ..SimulationSettings::default()
    };
    settings.tracker.arm_lag = 0.02;
    settings.tracker.min_singular_value = 0.0;
    let closed = simulate(robot(), &plan, &settings, true).unwrap();
    let p = &closed.payload;
    assert!(p.stable && p.max_tipping_usage <= PAYLOAD_BOUND, "{p:?}");
    // (joint-limited near the end, it stops itself there: on the target)
    assert!(
        closed.final_target_error_m <= 1e-3,
        "{:.4} m from the target, {:?}",
        closed.final_target_error_m,
        closed.stopped_itself
    );
}

/// The blended corner bumped +0.02 rad on joint 2 at 0.8 s: the tray is
/// 4 mm ahead on its first leg, where the plan brakes at its margin, and
/// tilted by the bump the wrong way. Leaned back into the braking
/// (`TrackerSettings::lean_share`), it settles within 0.5 s; kept level,
/// only after 0.8 s, having run past the leg. The lean turns the tray's
/// normal towards the braking (its x part negative), by no more than the
/// tilt that carries the plan's acceleration, and is gone at the end.
#[test]
fn a_tray_ahead_in_the_corner_leans_back_into_the_braking() {
    let plan = &plans()[1].1;
    let push = Push {
        at: 0.8,
        joint: 1,
        angle: 0.02,
    };
    let report = |lean_share: f64| {
        let mut settings = SimulationSettings {
            lag: 0.0,
            drop_every: 0,
            push: Some(push),
            ..SimulationSettings::default()
        };
        settings.tracker.lean_share = lean_share;
        simulate(robot(), plan, &settings, true).unwrap()
    };
    let (leaned, level) = (report(1.0), report(0.0));
    let normal_x = |r: &LoopReport, from: f64, to: f64| {
        let dt = plan.period;
        let ticks = (from / dt) as usize..(to / dt) as usize;
        let xs: Vec<f64> = ticks.map(|k| r.tray[k].1[(0, 2)]).collect();
        (
            xs.iter().copied().fold(f64::INFINITY, f64::min),
            xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    // (the tilt that carries the plan's braking: 0.040 rad)
    let carried = plan.limits.braking / plan.balance.region().gravity();
    let mut leans = Vec::new();
    for (name, r) in [("leaned", &leaned), ("level", &level)] {
        let (lo, hi) = normal_x(r, 0.85, 1.5);
        println!(
            "{name}: settled {:?} tipping {:.3} 0.2 s after the bump {:.2} mm off; normal x \
             {lo:.4}..{hi:.4}, at the end {:.1e}; braking carried at {carried:.4}",
            r.settled_within_1mm_after_s,
            r.payload.max_tipping_usage,
            r.max_path_error_after_recovery_m.unwrap() * 1e3,
            r.tray.last().unwrap().1[(0, 2)]
        );
        assert!(r.payload.max_tipping_usage <= PAYLOAD_BOUND);
        assert!(r.done && r.final_target_error_m <= 1e-3);
        assert!(r.tray.last().unwrap().1[(0, 2)].abs() < 1e-9);
        leans.push(lo);
    }
    assert!(leaned.settled_within_1mm_after_s.unwrap() <= RECOVERY);
    assert!(level.settled_within_1mm_after_s.unwrap() > RECOVERY + 0.2);
    // leaned into the braking by more than a quarter of the tilt that
    // carries it (0.0205 rad), and no further than it; level, never
    assert!(
        leans[0] < -0.25 * carried && leans[0] >= -carried,
        "{leans:?}"
    );
    assert!(leans[1] > -1e-3, "{leans:?}");
}
