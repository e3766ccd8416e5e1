//! Criterion benchmarks of `waiter-scurve` (issue 2 targets on the 2-core
//! machine: <= 25 ns to evaluate all layers of a 3rd-order profile at one t,
//! <= 10 us to sample a 2 s profile at 1 kHz into a caller-owned buffer).
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use waiter_mintime::{divide_and_concur, Request};
use waiter_scurve::{SCurve, State};

/// The paper's Table IV profile at A = 0.4 m/s^2 (J = 9, V = 0.3, S = 0.4),
/// by Algorithm 1.
fn table_iv() -> SCurve {
    divide_and_concur(&Request::jerk_limited(0.4, 0.3, 0.4, 0.4, 9.0))
        .expect("Table IV's caps are reachable")
        .profile
}

fn bench_scurve(c: &mut Criterion) {
    let profile = table_iv();
    let duration = profile.duration();
    let times: Vec<f64> = (0..1024)
        .map(|i| duration * f64::from(i) / 1023.0)
        .collect();
    let mut i = 0;
    c.bench_function("scurve/state_at (order 3, all layers)", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(profile.state_at(black_box(times[i])))
        })
    });
    let mut buffer = vec![State::default(); profile.sample_count(1000.0).expect("valid rate")];
    c.bench_function("scurve/sample_into 2.13 s at 1 kHz", |b| {
        b.iter(|| black_box(profile.sample_into(1000.0, black_box(&mut buffer))))
    });
}

criterion_group!(benches, bench_scurve);
criterion_main!(benches);
