//! `waiter reproduce` (issue 7 target: under 2 s in release): every table of
//! the paper recomputed, and the five figures rendered to SVG.
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};

fn bench_reproduce(c: &mut Criterion) {
    c.bench_function("reproduce/all tables (report)", |b| {
        b.iter(|| black_box(waiter::reproduce::report().ok()))
    });
    let dir = std::env::temp_dir().join(format!("waiter-bench-figures-{}", std::process::id()));
    let nothing = || {};
    c.bench_function("reproduce/five figures (SVG)", |b| {
        b.iter(|| black_box(waiter_cli::figures::write_figures(&dir, &nothing).ok()))
    });
    let start = Instant::now();
    let report = waiter::reproduce::report().expect("report");
    black_box(waiter::reproduce::report_text(&report));
    waiter_cli::figures::write_figures(&dir, &nothing).expect("figures");
    println!(
        "waiter reproduce --figures: {:.1} ms (target < 2000 ms)",
        start.elapsed().as_secs_f64() * 1e3
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = bench_reproduce
}
criterion_main!(benches);
