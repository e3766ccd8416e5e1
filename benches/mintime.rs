//! Criterion benchmarks of `waiter-mintime`, side by side with rsruckig in
//! the same run (issue 3 targets: `minimum_time` <= 0.2x rsruckig's
//! `calculate` on the same 1,000 random asymmetric problems, and against
//! the official `ruckig` on symmetric ones; `divide_and_concur` (n = 3) <=
//! 100 ns; `optimize` <= 1 ms for n = 3 and <= 10 ms for n = 5).
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use rsruckig::prelude::*;
use waiter_mintime::{
    divide_and_concur, minimum_time, optimize, JerkLimited, JerkLimits, LayerCaps,
    OptimizeSettings, Request,
};

/// 1,000 fixed-seed asymmetric problems: (S, V, A1, A2, J).
fn problems() -> Vec<[f64; 5]> {
    let mut rng = waiter_testkit::Rng::new(0x2545_f491_4f6c_dd1d);
    (0..1000).map(|_| rng.jerk_limited()).collect()
}

fn time_all(mut f: impl FnMut()) -> Duration {
    let start = Instant::now();
    f();
    start.elapsed()
}

/// `median(time of a) / median(time of b)` over `rounds` interleaved runs:
/// interleaving keeps clock-frequency drift out of the ratio, the median
/// keeps one preempted run out of it.
fn median_ratio(mut a: impl FnMut(), mut b: impl FnMut(), rounds: usize) -> f64 {
    let (mut ta, mut tb) = (Vec::with_capacity(rounds), Vec::with_capacity(rounds));
    for _ in 0..rounds {
        ta.push(time_all(&mut a));
        tb.push(time_all(&mut b));
    }
    ta.sort();
    tb.sort();
    ta[rounds / 2].as_secs_f64() / tb[rounds / 2].as_secs_f64()
}

/// `JerkLimited::minimum_time` on every `[S, V, A1, A2, J]` of `problems`.
fn jerk_limited_all(problems: &[[f64; 5]]) {
    for &[s, v, a1, a2, j] in problems {
        let limits = JerkLimits::new(s, v, a1, a2, j);
        black_box(
            JerkLimited::minimum_time(black_box(&limits))
                .map(|p| p.duration())
                .ok(),
        );
    }
}

fn bench_mintime(c: &mut Criterion) {
    let problems = problems();
    let requests: Vec<Request> = problems
        .iter()
        .map(|&[s, v, a1, a2, j]| Request::jerk_limited(s, v, a1, a2, j))
        .collect();
    let mut otg = Ruckig::<1, ThrowErrorHandler>::new(None, 0.001);
    let mut input = InputParameter::new(None);
    let mut trajectory = Trajectory::new(None);
    let mut ruckig_all = || {
        for &problem in &problems {
            waiter_testkit::ruckig_set(&mut input, problem);
            black_box(otg.calculate(&input, &mut trajectory).is_ok());
            black_box(trajectory.get_duration());
        }
    };
    let ours_all = || {
        for r in &requests {
            black_box(minimum_time(black_box(r)).map(|s| s.duration()).ok());
        }
    };
    let fast_all = || jerk_limited_all(&problems);
    let mut group = c.benchmark_group("mintime/1000 asymmetric rest-to-rest problems");
    group.bench_function("waiter JerkLimited::minimum_time", |b| b.iter(fast_all));
    group.bench_function("waiter minimum_time (full SCurve)", |b| b.iter(ours_all));
    group.bench_function("rsruckig calculate", |b| b.iter(&mut ruckig_all));
    group.finish();
    // the ratios, from interleaved side-by-side measurements in this run
    let rounds = 51;
    let fast = median_ratio(fast_all, &mut ruckig_all, rounds);
    let ours = median_ratio(ours_all, &mut ruckig_all, rounds);
    println!(
        "ratio JerkLimited::minimum_time / rsruckig = {fast:.3} (target <= 0.2); minimum_time with its full SCurve / rsruckig = {ours:.3}"
    );

    // The official ruckig (C++ through cxx) on symmetric problems: it has no
    // separate braking limit.
    let symmetric: Vec<[f64; 5]> = problems
        .iter()
        .map(|&[s, v, a1, _, j]| [s, v, a1, a1, j])
        .collect();
    let mut official = ruckig::Ruckig::new_direct_and_offline(1);
    let mut official_input = ruckig::InputParameter::new(1);
    let mut official_trajectory = ruckig::Trajectory::new_direct(1);
    let mut official_all = || {
        for &[s, v, a, _, j] in &symmetric {
            official_input.current_position[0] = 0.0;
            official_input.target_position[0] = s;
            official_input.max_velocity[0] = v;
            official_input.max_acceleration[0] = a;
            official_input.max_jerk[0] = j;
            black_box(official.calculate(&mut official_input, &mut official_trajectory));
            black_box(official_trajectory.get_duration());
        }
    };
    let symmetric_fast = || jerk_limited_all(&symmetric);
    let mut group = c.benchmark_group("mintime/1000 symmetric rest-to-rest problems");
    group.bench_function("waiter JerkLimited::minimum_time", |b| {
        b.iter(symmetric_fast)
    });
    group.bench_function("ruckig (official) calculate", |b| b.iter(&mut official_all));
    group.finish();
    let symmetric_ratio = median_ratio(symmetric_fast, &mut official_all, rounds);
    println!(
        "ratio JerkLimited::minimum_time / official ruckig (symmetric) = {symmetric_ratio:.3}"
    );

    let table_v = Request::jerk_limited(0.4, 0.3, 0.7, 0.4, 9.0);
    c.bench_function("mintime/divide_and_concur (n = 3, Table V A1 = 0.7)", |b| {
        b.iter(|| black_box(divide_and_concur(black_box(&table_v)).ok()))
    });
    c.bench_function(
        "mintime/JerkLimited::divide_and_concur (Table V A1 = 0.7)",
        |b| {
            b.iter(|| {
                black_box(
                    JerkLimited::divide_and_concur(black_box(&JerkLimits::new(
                        0.4, 0.3, 0.7, 0.4, 9.0,
                    )))
                    .ok(),
                )
            })
        },
    );
    let settings = OptimizeSettings::default();
    c.bench_function("mintime/optimize (n = 3, Table V A1 = 0.7)", |b| {
        b.iter(|| black_box(optimize(black_box(&table_v), &settings).ok()))
    });
    let order5 = Request {
        order: 5,
        distance: 0.4,
        velocity: 0.3,
        layers: vec![
            LayerCaps {
                speed_up: 0.7,
                braking: 0.4,
            },
            LayerCaps {
                speed_up: 9.0,
                braking: 9.0,
            },
            LayerCaps {
                speed_up: 200.0,
                braking: 200.0,
            },
        ],
        top: 5000.0,
    };
    assert!(
        optimize(&order5, &settings).is_ok(),
        "the n = 5 bench problem converges"
    );
    c.bench_function("mintime/optimize (n = 5)", |b| {
        b.iter(|| black_box(optimize(black_box(&order5), &settings).ok()))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = bench_mintime
}
criterion_main!(benches);
