//! Criterion benchmarks of the whole `waiter plan` pipeline (issue 6
//! targets: the default ~2 s move planned, streamed at 1 kHz and verified in
//! <= 5 ms, i.e. >= 400x faster than real time; one stream tick <= 1 us;
//! issue 14: a path with four via points, blended, in <= 15 ms; issue 16:
//! one closed-loop Tracker tick <= 1.5 us).
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use waiter::plan::{plan, PlanRequest, PlanSettings};
use waiter::robot::Robot;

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
    // issue 16: one closed-loop tick (FK + feedback + resolved rate) from
    // measured joints, against a k-crate Jacobian + pseudo-inverse in the
    // kinematics bench (target <= 1.5 us)
    let mut tracker = waiter::track::Tracker::new(&robot, &planned, Default::default())
        .expect("tracker of the default plan");
    let mut tick = 0usize;
    let mut dq = [0.0; 7];
    c.bench_function("plan/one closed-loop Tracker tick", |b| {
        b.iter(|| {
            tick = (tick + 1) % planned.ticks();
            let t = tick as f64 * planned.period;
            black_box(
                tracker
                    .step(t, black_box(planned.position(tick)), &mut dq)
                    .ok(),
            );
        })
    });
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
    let rounds = 20;
    let time = |r: &PlanRequest| {
        let start = Instant::now();
        for _ in 0..rounds {
            black_box(plan(&robot, r, &settings).ok());
        }
        start.elapsed().as_secs_f64() / rounds as f64
    };
    let (single, four) = (time(&request), time(&path));
    println!(
        "path with four via points: {:.2} ms for a {:.3} s path (stop-and-go {:.3} s): {:.2}x the default move's {:.2} ms (target <= 15 ms)",
        four * 1e3,
        path_plan.duration(),
        path_plan.path.stop_and_go_duration(),
        four / single,
        single * 1e3
    );
    let start = Instant::now();
    for _ in 0..rounds {
        black_box(plan(&robot, &request, &settings).ok());
    }
    let per_plan = start.elapsed().as_secs_f64() / rounds as f64;
    println!(
        "default plan: {:.2} ms for a {:.3} s move: {:.0}x faster than real time (target <= 5 ms, >= 400x)",
        per_plan * 1e3,
        planned.duration(),
        planned.duration() / per_plan
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = bench_plan
}
criterion_main!(benches);
