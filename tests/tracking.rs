//! The closed-loop `Tracker` against the open-loop stream on a simulated
//! velocity-controlled Panda: each command reaches the joints through a
//! first-order lag after one tick of latency, every 100th cycle is dropped
//! (the arm keeps the previous command), and a sudden joint offset (a bump)
//! hits at t = 1 s.

use waiter::plan::{plan, PlanRequest, PlanSettings};
use waiter::robot::Robot;
use waiter::track::{Tracker, TrackerSettings};

const DT: f64 = 1e-3;

struct Disturbances {
    lag: f64,
    drop_every: usize,
    push_at: f64,
    push_joint: usize,
    push: f64,
}

/// The Panda and its default plan (the plywood block, 0.4 m along +y).
fn default_plan() -> (Robot, waiter::plan::Plan) {
    let robot = Robot::panda().unwrap();
    let request = PlanRequest::paper_default().unwrap();
    let planned = plan(&robot, &request, &PlanSettings::default()).unwrap();
    (robot, planned)
}

/// The tray's distance from its reference at every tick, open or closed
/// loop, whether the closed loop reported done at the end, and the largest
/// tray acceleration (second differences) over the 0.3 s after the bump.
fn simulate(closed: bool, d: &Disturbances) -> (Vec<f64>, bool, f64) {
    let (robot, plan) = default_plan();
    let chain = robot.working_chain();
    let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
    let mut q = plan.position(0).to_vec();
    let mut actual = [0.0; 7];
    let (mut applied, mut pending, mut command) = ([0.0; 7], [0.0; 7], [0.0; 7]);
    let ticks = plan.ticks() + 1500; // and 1.5 s after the plan ends
    let mut errors = Vec::with_capacity(ticks);
    let mut done = false;
    let mut tray = Vec::with_capacity(ticks);
    for k in 0..ticks {
        let t = k as f64 * DT;
        if (t - d.push_at).abs() < 0.5 * DT {
            q[d.push_joint] += d.push;
        }
        let reference = plan.path.position(tracker.path_time(t));
        let p = chain.tip_frame(&q).unwrap().translation;
        errors.push((p - reference).norm());
        tray.push(p);
        if closed {
            done = tracker.step(t, &q, &mut command).unwrap().done;
        } else if k < plan.ticks() {
            command.copy_from_slice(plan.velocity(k));
        } else {
            command = [0.0; 7];
        }
        // one tick of latency; a dropped cycle keeps the last command
        if d.drop_every == 0 || k % d.drop_every != 0 {
            applied = pending;
        }
        pending = command;
        for i in 0..7 {
            actual[i] += (applied[i] - actual[i]) * (DT / d.lag);
            q[i] += actual[i] * DT;
        }
    }
    let push = (d.push_at / DT).round() as usize;
    let recovery = (push + 2..push + 300)
        .map(|k| ((tray[k + 1] - 2.0 * tray[k] + tray[k - 1]) / (DT * DT)).norm())
        .fold(0.0, f64::max);
    (errors, done, recovery)
}

#[test]
fn the_closed_loop_recovers_from_lag_drops_and_a_bump() {
    let d = Disturbances {
        lag: 0.02,
        drop_every: 100,
        push_at: 1.0,
        push_joint: 0,
        push: 0.02,
    };
    let (closed, done, recovery) = simulate(true, &d);
    let (open, _, _) = simulate(false, &d);
    let at = |s: f64| (s / DT).round() as usize;
    let largest =
        |e: &[f64], from: usize, to: usize| e[from..to].iter().fold(0.0f64, |m, v| m.max(*v));
    let before = largest(&closed, 0, at(d.push_at));
    let bump = closed[at(d.push_at)];
    let recovered = closed[at(d.push_at)..]
        .iter()
        .position(|&e| e <= 1e-3)
        .map(|k| k as f64 * DT);
    let after = largest(&closed, at(d.push_at + 0.2), closed.len());
    let open_final = *open.last().unwrap();
    let closed_final = *closed.last().unwrap();
    println!(
        "closed loop: {before:.2e} m before the bump, {bump:.2e} m at it, back within 1 mm after {recovered:?} s, \
         {after:.2e} m from 0.2 s after it on, {closed_final:.2e} m at the end, largest tray acceleration \
         in the recovery {recovery:.2} m/s^2; open loop: {:.2e} m largest, {open_final:.2e} m at the end",
        largest(&open, 0, open.len())
    );
    // with the lag and the drops alone the closed loop stays on the path
    assert!(before < 1e-3, "{before}");
    // the bump moves the tray by millimetres; the closed loop brings it
    // back within 1 mm in under 0.2 s and keeps it there
    assert!(bump > 3e-3, "{bump}");
    assert!(recovered.is_some_and(|s| s <= 0.2), "{recovered:?}");
    assert!(after < 1e-3, "{after}");
    assert!(done && closed_final < 1e-4, "{closed_final}");
    // the open loop never corrects: ten times the closed loop's error
    assert!(open_final >= 10.0 * after.max(closed_final), "{open_final}");
}

#[test]
fn a_tracker_refuses_bad_input() {
    let (robot, plan) = default_plan();
    let bad = TrackerSettings {
        position_gain: -1.0,
        ..TrackerSettings::default()
    };
    assert!(Tracker::new(&robot, &plan, bad).is_err());
    let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default()).unwrap();
    let mut dq = [0.0; 7];
    assert!(tracker.step(f64::NAN, plan.position(0), &mut dq).is_err());
    assert!(tracker.step(0.0, &plan.position(0)[..6], &mut dq).is_err());
    let mut q = plan.position(0).to_vec();
    q[3] = f64::INFINITY;
    assert!(tracker.step(0.0, &q, &mut dq).is_err());
    // at the start, on the path, at rest: no command
    let status = tracker.step(0.0, plan.position(0), &mut dq).unwrap();
    assert!(
        status.position_error < 1e-12 && dq.iter().all(|v| v.abs() < 1e-9),
        "{dq:?}"
    );
}
