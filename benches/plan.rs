//! Criterion benchmarks of the whole `waiter plan` pipeline (issue 6
//! targets: the default ~2 s move planned, streamed at 1 kHz and verified in
//! <= 5 ms, i.e. >= 400x faster than real time; one stream tick <= 1 us;
//! issue 14: a path with four via points, blended, in <= 15 ms; issue 16:
//! one closed-loop Tracker tick (issue 23: with its safety filter) <= 2 us
//! beside the open-loop tick and a
//! `k`-crate Jacobian + pseudo-inverse, a safe stop planned in <= 10 us;
//! issue 15 / 25: the tilting plan's search in <= 5x the level plan;
//! issue 26: a tray of three objects beside its binding object alone).
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use waiter::plan::{plan, PlanRequest, PlanSettings};
use waiter::robot::Robot;

/// The mean wall time of 20 plans of `request` (s), for the printed
/// ratios beside criterion's figures.
fn seconds_per_plan(robot: &Robot, request: &PlanRequest, settings: &PlanSettings) -> f64 {
    let rounds = 20;
    let start = Instant::now();
    for _ in 0..rounds {
        black_box(plan(robot, request, settings).ok());
    }
    start.elapsed().as_secs_f64() / rounds as f64
}

fn bench_plan(c: &mut Criterion) {
    let robot = Robot::panda().expect("compiled-in Panda");
    let request = PlanRequest::paper_default().expect("compiled-in payload");
    let settings = PlanSettings::default();
    c.bench_function(
        "plan/default move (profile + 1 kHz resolved rate + verification)",
        |b| b.iter(|| black_box(plan(&robot, black_box(&request), &settings).ok())),
    );
    let planned = plan(&robot, &request, &settings).expect("default plan");
    let mut stream = planned.stream();
    let mut command = [0.0; 7];
    c.bench_function("plan/one stream tick", |b| {
        b.iter(|| {
            if !stream.next_into(&mut command) {
                stream = planned.stream();
            }
            black_box(&command);
        })
    });
    // issue 16: one closed-loop tick (FK + payload-safe feedback + resolved
    // rate + joint-rate limiter) from measured joints, on the plan and off
    // it (a bumped arm: joint 1 2 cm.rad off, the correction working)
    // (a fresh tracker each time the plan starts again: a measurement
    // that jumps back in time is refused)
    let fresh = waiter::track::Tracker::new(&robot, &planned, Default::default())
        .expect("tracker of the default plan");
    let mut tracker = fresh.clone();
    let mut tick = 0usize;
    let mut dq = [0.0; 7];
    let mut on_path = || {
        tick = (tick + 1) % planned.ticks();
        if tick == 0 {
            tracker = fresh.clone();
        }
        let t = tick as f64 * planned.period;
        black_box(
            tracker
                .step(t, black_box(planned.position(tick)), &mut dq)
                .ok(),
        );
    };
    c.bench_function("plan/one closed-loop Tracker tick", |b| {
        b.iter(&mut on_path)
    });
    let bumped: Vec<Vec<f64>> = (0..planned.ticks())
        .map(|k| {
            let mut q = planned.position(k).to_vec();
            q[0] += 0.02;
            q
        })
        .collect();
    let mut bumped_tracker = fresh.clone();
    let mut bumped_tick = 0usize;
    let mut dq2 = [0.0; 7];
    let mut off_path = || {
        bumped_tick = (bumped_tick + 1) % planned.ticks();
        if bumped_tick == 0 {
            bumped_tracker = fresh.clone();
        }
        let t = bumped_tick as f64 * planned.period;
        black_box(
            bumped_tracker
                .step(t, black_box(&bumped[bumped_tick]), &mut dq2)
                .ok(),
        );
    };
    c.bench_function("plan/one closed-loop Tracker tick, correcting", |b| {
        b.iter(&mut off_path)
    });
    // the arm's lag modelled (TrackerSettings::arm_lag): the same tick with
    // the lagging arm's velocity, its twist and the lead
    let lagged_fresh = waiter::track::Tracker::new(
        &robot,
        &planned,
        waiter::track::TrackerSettings {
            arm_lag: 0.02,
            ..Default::default()
        },
    )
    .expect("tracker of the default plan, lag modelled");
    let mut lagged = lagged_fresh.clone();
    let mut lagged_tick = 0usize;
    let mut dq3 = [0.0; 7];
    let mut with_lag = || {
        lagged_tick = (lagged_tick + 1) % planned.ticks();
        if lagged_tick == 0 {
            lagged = lagged_fresh.clone();
        }
        let t = lagged_tick as f64 * planned.period;
        black_box(
            lagged
                .step(t, black_box(planned.position(lagged_tick)), &mut dq3)
                .ok(),
        );
    };
    c.bench_function("plan/one closed-loop Tracker tick, arm lag modelled", |b| {
        b.iter(&mut with_lag)
    });
    // the ticks after a bump the filter holds back and the tray leans into
    // (`TrackerSettings::lean_share`): the blended corner bumped +0.02 rad
    // on joint 2 at 0.8 s, the joints the simulated arm reached recorded
    // over the next 0.6 s (outside the timing) and replayed from the
    // tracker as it was at the bump
    let corner = plan(
        &robot,
        &PlanRequest {
            points: vec![[0.25, 0.0, 0.0], [0.25, 0.25, 0.0]],
            blend: 0.03,
            ..request.clone()
        },
        &settings,
    )
    .expect("blended corner");
    let (bump, window) = (800usize, 600usize);
    let mut leaning = waiter::track::Tracker::new(&robot, &corner, Default::default())
        .expect("tracker of the corner");
    let mut q = corner.position(0).to_vec();
    let mut dq_lean = [0.0; 7];
    let mut at_bump = None;
    let mut recorded = Vec::with_capacity(window);
    for k in 0..bump + window {
        if k == bump {
            q[1] += 0.02;
            at_bump = Some(leaning.clone());
        }
        if k >= bump {
            recorded.push(q.clone());
        }
        leaning
            .step(k as f64 * corner.period, &q, &mut dq_lean)
            .expect("a tick of the bumped corner");
        for (qi, v) in q.iter_mut().zip(&dq_lean) {
            *qi += v * corner.period;
        }
    }
    let at_bump = at_bump.expect("the bump's tick");
    let mut leaning = at_bump.clone();
    let mut lean_tick = 0usize;
    let mut leaned = || {
        if lean_tick == window {
            lean_tick = 0;
            leaning = at_bump.clone();
        }
        let t = (bump + lean_tick) as f64 * corner.period;
        black_box(
            leaning
                .step(t, black_box(&recorded[lean_tick]), &mut dq_lean)
                .ok(),
        );
        lean_tick += 1;
    };
    c.bench_function(
        "plan/one closed-loop Tracker tick, leaning into a bump in a corner",
        |b| b.iter(&mut leaned),
    );
    // a safe stop planned inside a tick (target <= 10 us); a re-target,
    // replayed on the kinematics over its whole motion before it is
    // accepted (issue 23), takes about half a microsecond per tick of it
    let stopper = waiter::track::Tracker::new(&robot, &planned, Default::default())
        .expect("tracker of the default plan");
    let end = planned.path.points()[1];
    // (each on a fresh copy of the tracker, made outside the timing)
    let stop_at = |k: usize| (k * 37 % planned.ticks()) as f64 * planned.period;
    let mut at = 0usize;
    c.bench_function("plan/a safe stop planned", |b| {
        b.iter_batched_ref(
            || stopper.clone(),
            |t| {
                at += 1;
                black_box(t.stop(stop_at(at)).ok())
            },
            criterion::BatchSize::SmallInput,
        )
    });
    c.bench_function("plan/a re-target planned", |b| {
        b.iter_batched_ref(
            || stopper.clone(),
            |t| {
                at += 1;
                black_box(t.retarget(stop_at(at), [end.x, end.y + 0.1, end.z]).ok())
            },
            criterion::BatchSize::SmallInput,
        )
    });
    // a tilting plan's stop: the shortest warp of its path the arm and the
    // payload take, replayed on the kinematics (the payload every period,
    // the kinematics every FITS_KINEMATICS_STRIDE periods) for each
    // duration tried (or the plan itself to its end); stopped every 0.1 s
    let tilted = plan(
        &robot,
        &PlanRequest {
            order: 5,
            tilt: Some(waiter::tilt::Tilt {
                joint_share: waiter::tilt::TRACKED_JOINT_SHARE,
                ..waiter::tilt::Tilt::default()
            }),
            ..request.clone()
        },
        &settings,
    )
    .expect("default tilting plan");
    let tilt_stopper = waiter::track::Tracker::new(&robot, &tilted, Default::default())
        .expect("tracker of the tilting plan");
    let mut tilt_at = 0usize;
    c.bench_function("plan/a tilting plan's stop planned", |b| {
        b.iter_batched_ref(
            || tilt_stopper.clone(),
            |t| {
                tilt_at = (tilt_at + 1) % 17;
                black_box(t.stop(0.1 * (tilt_at + 1) as f64).ok())
            },
            criterion::BatchSize::SmallInput,
        )
    });
    // its longest search: stopped at 0.1 s, while it tilts up (a 1.3 s
    // warp)
    c.bench_function("plan/a tilting plan's stop planned at 0.1 s", |b| {
        b.iter_batched_ref(
            || tilt_stopper.clone(),
            |t| black_box(t.stop(0.1).ok()),
            criterion::BatchSize::SmallInput,
        )
    });
    // the peer in the same run: k's Jacobian + SVD pseudo-inverse of one twist
    let k_chain = k::Chain::<f64>::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/robots/panda/panda.urdf"
    ))
    .expect("k loads the URDF");
    let k_arm = k::SerialChain::from_end(k_chain.find("panda_tray_joint").expect("tray joint"));
    let k_twist = k::nalgebra::DVector::from_column_slice(&[0.0, 0.3, 0.0, 0.0, 0.0, 0.0]);
    let mut k_tick = 0usize;
    let mut k_step = || {
        k_tick = (k_tick + 1) % planned.ticks();
        k_arm.set_joint_positions_unchecked(black_box(planned.position(k_tick)));
        k_arm.update_transforms();
        let jac = k::jacobian(&k_arm);
        let pinv = jac.pseudo_inverse(1e-12).expect("pseudo-inverse");
        black_box(pinv * &k_twist);
    };
    let mut open_tick = || {
        if !stream.next_into(&mut command) {
            stream = planned.stream();
        }
        black_box(&command);
    };
    let per_call = |rounds: usize, f: &mut dyn FnMut()| {
        let start = Instant::now();
        for _ in 0..rounds {
            f();
        }
        start.elapsed().as_secs_f64() / rounds as f64
    };
    let closed = per_call(100_000, &mut on_path);
    let correcting = per_call(100_000, &mut off_path);
    let led = per_call(100_000, &mut with_lag);
    let lean = per_call(100_000, &mut leaned);
    let open = per_call(1_000_000, &mut open_tick);
    let peer = per_call(100_000, &mut k_step);
    let maneuver = |retarget: bool| {
        let mut copies: Vec<_> = (0..2_000).map(|_| stopper.clone()).collect();
        let start = Instant::now();
        for (k, t) in copies.iter_mut().enumerate() {
            if retarget {
                black_box(t.retarget(stop_at(k), [end.x, end.y + 0.1, end.z]).ok());
            } else {
                black_box(t.stop(stop_at(k)).ok());
            }
        }
        start.elapsed().as_secs_f64() / copies.len() as f64
    };
    let (stop, retarget) = (maneuver(false), maneuver(true));
    println!(
        "closed-loop tick: {:.2} us on the path, {:.2} us correcting, {:.2} us with the arm's lag modelled, {:.2} us leaning into a bump in a corner (with the safety filter, target <= 2 us); open-loop tick {:.1} ns; \
         k Jacobian + pseudo-inverse {:.2} us = {:.1}x the closed-loop tick; safe stop planned in {:.2} us, \
         re-target replayed on the kinematics in {:.2} us (target <= 10 us for the stop)",
        closed * 1e6,
        correcting * 1e6,
        led * 1e6,
        lean * 1e6,
        open * 1e9,
        peer * 1e6,
        peer / closed,
        stop * 1e6,
        retarget * 1e6
    );
    // four via points around the ready pose, with height changes, blended
    let mut path = request.clone();
    path.points = vec![
        [0.0, 0.2, 0.0],
        [0.15, 0.25, 0.05],
        [0.2, 0.05, 0.05],
        [0.1, -0.15, 0.0],
        [-0.05, -0.2, -0.03],
    ];
    let path_plan = plan(&robot, &path, &settings).expect("four-via path");
    c.bench_function(
        "plan/path with four via points (blends + 1 kHz resolved rate + verification)",
        |b| b.iter(|| black_box(plan(&robot, black_box(&path), &settings).ok())),
    );
    let time = |r: &PlanRequest| seconds_per_plan(&robot, r, &settings);
    let (single, four) = (time(&request), time(&path));
    println!(
        "path with four via points: {:.2} ms for a {:.3} s path (stop-and-go {:.3} s): {:.2}x the default move's {:.2} ms (target <= 15 ms)",
        four * 1e3,
        path_plan.duration(),
        path_plan.path.stop_and_go_duration(),
        four / single,
        single * 1e3
    );
    let per_plan = seconds_per_plan(&robot, &request, &settings);
    println!(
        "default plan: {:.2} ms for a {:.3} s move: {:.0}x faster than real time (target <= 5 ms, >= 400x)",
        per_plan * 1e3,
        planned.duration(),
        planned.duration() / per_plan
    );
}

/// Issue 15 / 25: a tilting plan is a search (compensation, jerk, snap,
/// crackle) whose candidates are screened on the arm's linearization along
/// a streamed one, and only the winner streamed and verified. Target (issue
/// 25): the tilted default move at V = 1, J = 30 in at most 5x the default
/// (level) plan's time in the same run (stretch 2x), at most 1.108 s long;
/// every tilt cap answered quickly (the extremes of `(0, pi/4]` beside it).
fn bench_tilt(c: &mut Criterion) {
    let robot = Robot::panda().expect("compiled-in Panda");
    let settings = PlanSettings::default();
    let level = PlanRequest::paper_default().expect("compiled-in payload");
    let request = PlanRequest {
        velocity: 1.0,
        jerk: 30.0,
        order: waiter::tilt::MIN_TILT_ORDER,
        tilt: Some(waiter::tilt::Tilt::default()),
        ..level.clone()
    };
    let capped = |max_tilt: f64| PlanRequest {
        tilt: Some(waiter::tilt::Tilt {
            max_tilt,
            ..waiter::tilt::Tilt::default()
        }),
        ..request.clone()
    };
    c.bench_function("plan/default move (level), beside the tilted one", |b| {
        b.iter(|| black_box(plan(&robot, black_box(&level), &settings).ok()))
    });
    c.bench_function(
        "plan/tilted default move, V 1, J 30 (candidates screened, the winner streamed and verified)",
        |b| b.iter(|| black_box(plan(&robot, black_box(&request), &settings).ok())),
    );
    for max_tilt in [1e-6, 0.05, std::f64::consts::FRAC_PI_4] {
        let r = capped(max_tilt);
        c.bench_function(
            &format!("plan/tilted default move, --max-tilt {max_tilt:.6}"),
            |b| b.iter(|| black_box(plan(&robot, black_box(&r), &settings).ok())),
        );
    }
    let time = |r: &PlanRequest| seconds_per_plan(&robot, r, &settings);
    let (tilted_time, level_time) = (time(&request), time(&level));
    let tilted = plan(&robot, &request, &settings).expect("tilted plan");
    let report = tilted.tilt.as_ref().expect("a tilt report");
    println!(
        "tilted plan: {:.2} ms, {:.2}x the default level plan's {:.2} ms (target <= 5x, stretch 2x); {} streamed, {} screened; {:.3} s against {:.3} s level (target <= 1.108 s)",
        tilted_time * 1e3,
        tilted_time / level_time,
        level_time * 1e3,
        report.evaluations,
        report.screened,
        tilted.duration(),
        report.level_duration.unwrap_or(f64::NAN)
    );
}

/// Issue 26: the shipped tray of two glasses and the block (three objects,
/// each judged at its place at every tick) beside the plan of its binding
/// object alone (the flute at its place: the same stream) and the default
/// plan, in the same run.
fn bench_tray(c: &mut Criterion) {
    let robot = Robot::panda().expect("compiled-in Panda");
    let settings = PlanSettings::default();
    let trays = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/trays");
    let load = |text: &str| {
        waiter::tray::Tray::from_json(
            text,
            std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/payloads")),
        )
        .expect("a tray")
    };
    let with = |tray: waiter::tray::Tray| PlanRequest {
        tray: Some(tray),
        ..PlanRequest::paper_default().expect("compiled-in payload")
    };
    let set = with(
        waiter::tray::Tray::load(&std::path::Path::new(trays).join("two-glasses-and-block.json"))
            .expect("the shipped tray"),
    );
    let flute = with(load(
        r#"{"objects": [{"name": "flute", "payload": "flute.json", "position": [-0.09, 0.03], "yaw": 1.5707963267948966}]}"#,
    ));
    let level = PlanRequest::paper_default().expect("compiled-in payload");
    c.bench_function("plan/tray of two glasses and the block", |b| {
        b.iter(|| black_box(plan(&robot, black_box(&set), &settings).ok()))
    });
    c.bench_function("plan/its binding object alone (the flute)", |b| {
        b.iter(|| black_box(plan(&robot, black_box(&flute), &settings).ok()))
    });
    let time = |r: &PlanRequest| seconds_per_plan(&robot, r, &settings);
    let (set_time, flute_time, level_time) = (time(&set), time(&flute), time(&level));
    let planned = plan(&robot, &set, &settings).expect("the tray's plan");
    println!(
        "tray plan: {:.2} ms for a {:.3} s move with 3 objects, {:.2}x its binding object alone ({:.2} ms), {:.2}x the default plan ({:.2} ms)",
        set_time * 1e3,
        planned.duration(),
        set_time / flute_time,
        flute_time * 1e3,
        set_time / level_time,
        level_time * 1e3
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = bench_plan, bench_tray
}
criterion_group! {
    name = tilt;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(10)).warm_up_time(Duration::from_secs(1));
    targets = bench_tilt
}
criterion_main!(benches, tilt);
