//! Criterion benchmarks of the whole `waiter plan` pipeline (issue 6
//! targets: the default ~2 s move planned, streamed at 1 kHz and verified in
//! <= 5 ms, i.e. >= 400x faster than real time; one stream tick <= 1 us).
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
    let rounds = 20;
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
