//! A counting global allocator proves the per-tick path of the stream
//! allocates nothing.

use std::time::Duration;
use waiter_testkit::{allocations, Counting};

use waiter::plan::{plan, PlanRequest, PlanSettings};
use waiter::robot::Robot;
use waiter::stream::CommandClock;

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The counter is global: tests that read it run one at a time, so one's
/// planning does not land in another's count.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn default_plan() -> waiter::plan::Plan {
    let robot = Robot::panda().unwrap();
    plan(
        &robot,
        &PlanRequest::paper_default().unwrap(),
        &PlanSettings::default(),
    )
    .unwrap()
}

#[test]
fn zero_allocations_per_tick() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let plan = default_plan();
    let mut command = [0.0f64; 7];
    let mut stream = plan.stream();
    let before = allocations();
    let mut ticks = 0usize;
    let mut sum = 0.0;
    while stream.next_into(&mut command) {
        sum += command[3];
        ticks += 1;
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "{} allocations over {ticks} ticks",
        after - before
    );
    assert_eq!(ticks, plan.ticks());
    assert!(sum.is_finite() && sum != 0.0);
    assert_eq!(
        command, [0.0; 7],
        "after the last command the arm is commanded at rest"
    );
}

/// The libfranka callback's selection: every `callback` durations (the
/// first call gets 0), the command chosen by elapsed time. Returns the
/// ticks sent, in order, and whether the motion finished on the last.
fn drive(plan: &waiter::plan::Plan, callback: Duration) -> (Vec<usize>, bool) {
    let stream = plan.stream();
    let mut clock = CommandClock::new(Duration::from_millis(1));
    let mut sent = Vec::with_capacity(plan.ticks());
    let mut since_last = Duration::ZERO;
    let mut command = [0.0f64; 7];
    let before = allocations();
    let finished = loop {
        let (next, last) = stream.command_at(clock.advance(since_last));
        command.copy_from_slice(next.velocities);
        sent.push(next.tick);
        if last {
            break true;
        }
        if sent.len() > plan.ticks() {
            break false;
        }
        since_last = callback;
    };
    assert_eq!(allocations() - before, 0);
    assert_eq!(command, [0.0; 7], "the motion finishes at rest");
    (sent, finished)
}

#[test]
fn callbacks_of_1_2_and_3_ms_send_the_command_of_the_elapsed_time() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let plan = default_plan();
    let last = plan.ticks() - 1;
    for ms in [1u64, 2, 3] {
        let (sent, finished) = drive(&plan, Duration::from_millis(ms));
        assert!(finished, "{ms} ms");
        // Tick k * ms at the k-th call: the command planned for that time,
        // never one late; the last command always ends the motion.
        for (call, &tick) in sent.iter().enumerate() {
            assert_eq!(tick, (call * ms as usize).min(last), "{ms} ms, call {call}");
        }
        assert_eq!(*sent.last().unwrap(), last);
        assert_eq!(sent.len(), last.div_ceil(ms as usize) + 1, "{ms} ms");
    }
    // A jittered clock rounds to the nearest tick: 1.4 ms after the start
    // is tick 1, 1.6 ms is tick 2.
    let mut clock = CommandClock::new(Duration::from_millis(1));
    assert_eq!(clock.advance(Duration::from_micros(1400)), 1);
    assert_eq!(clock.advance(Duration::from_micros(200)), 2);
    assert_eq!(clock.elapsed(), Duration::from_micros(1600));
    // Past the end the stream stays at its last (rest) command.
    let (command, finished) = plan.stream().command_at(usize::MAX);
    assert!(finished && command.tick == last);
}

#[test]
fn zero_allocations_per_closed_loop_tick() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let robot = Robot::panda().unwrap();
    let plan = default_plan();
    // without and with the arm's lag modelled (its own buffers)
    for arm_lag in [0.0, 0.02] {
        let settings = waiter::track::TrackerSettings {
            arm_lag,
            ..waiter::track::TrackerSettings::default()
        };
        let mut tracker = waiter::track::Tracker::new(&robot, &plan, settings).unwrap();
        let mut dq = [0.0f64; 7];
        let before = allocations();
        let mut moved = 0.0;
        for k in 0..plan.ticks() {
            // the planned joints as the measurement: the tracker follows them
            let status = tracker
                .step(k as f64 * plan.period, plan.position(k), &mut dq)
                .unwrap();
            assert!(status.position_error < 1e-3, "tick {k}: {status:?}");
            moved += dq[3].abs();
        }
        // a measurement refused: the braking command, inside the loop too
        let brake = tracker.brake(&mut dq).unwrap();
        assert!(brake.admitted, "{brake:?}");
        let after = allocations();
        assert_eq!(
            after - before,
            0,
            "{arm_lag}: {} allocations",
            after - before
        );
        assert!(moved > 0.0);
    }
}

/// A bump the tracker corrects through the safety filter, and leans into:
/// the blended corner bumped +0.02 rad on joint 2 at 0.8 s (the tray then
/// leans back into the braking, `TrackerSettings::lean_share`, the
/// reference's acceleration looked up ahead), on an arm that reaches each
/// command.
#[test]
fn zero_allocations_while_a_bump_is_corrected_and_leaned_into() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let robot = Robot::panda().unwrap();
    let corner = plan(
        &robot,
        &PlanRequest {
            points: vec![[0.25, 0.0, 0.0], [0.25, 0.25, 0.0]],
            blend: 0.03,
            ..PlanRequest::paper_default().unwrap()
        },
        &PlanSettings::default(),
    )
    .unwrap();
    let mut tracker =
        waiter::track::Tracker::new(&robot, &corner, waiter::track::TrackerSettings::default())
            .unwrap();
    let mut q = corner.position(0).to_vec();
    let mut dq = [0.0f64; 7];
    let mut filtered = 0usize;
    let mut leaned = 0.0f64;
    let before = allocations();
    for k in 0..corner.ticks() + 500 {
        let t = k as f64 * corner.period;
        if k == 800 {
            q[1] += 0.02;
        }
        let status = tracker.step(t, &q, &mut dq).unwrap();
        if status.filter.scale < 1.0 {
            filtered += 1;
        }
        // (the bump's own tilt is levelled by 1.0 s: what is left leans)
        if t > 1.05 && t < 1.4 {
            leaned = leaned.max(status.orientation_error);
        }
        for (qi, v) in q.iter_mut().zip(&dq) {
            *qi += v * corner.period;
        }
    }
    let after = allocations();
    assert_eq!(after - before, 0, "{} allocations", after - before);
    assert!(filtered > 10 && leaned > 0.005, "{filtered} {leaned}");
}

#[test]
fn zero_allocations_for_a_stop_or_a_retarget_inside_the_loop() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let robot = Robot::panda().unwrap();
    let plan = default_plan();
    let end = plan.path.points()[1];
    let mut dq = [0.0f64; 7];
    for retarget in [false, true] {
        let mut tracker =
            waiter::track::Tracker::new(&robot, &plan, waiter::track::TrackerSettings::default())
                .unwrap();
        let mut q = plan.position(0).to_vec();
        let before = allocations();
        for k in 0..plan.ticks() + 500 {
            let t = k as f64 * plan.period;
            if k == 1000 {
                let m = if retarget {
                    tracker.retarget(t, [end.x, end.y + 0.05, end.z]).unwrap()
                } else {
                    tracker.stop(t).unwrap()
                };
                assert!(m.duration > 0.0);
            }
            tracker.step(t, &q, &mut dq).unwrap();
            // an arm that reaches each command
            for (qi, v) in q.iter_mut().zip(&dq) {
                *qi += v * plan.period;
            }
        }
        assert_eq!(allocations() - before, 0, "retarget {retarget}");
    }
}
