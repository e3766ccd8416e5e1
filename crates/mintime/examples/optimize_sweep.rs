//! How often `optimize` converges, and to what: random problems of orders 2
//! to 7 (the property tests' distributions, from a fixed seed), each
//! compared with `minimum_time`.
//!
//! ```text
//! cargo run --release -p waiter-mintime --example optimize_sweep [SEED] [--show]
//! ```
//!
//! `--show` also prints every request that fails or ends off the optimum.
//!
//! Prints per order: cases, failures by error, results whose duration is
//! off `minimum_time`'s by more than 1e-6 relative ("wrong", with the worst
//! relative difference), mean SQP iterations and mean time per problem.
use std::collections::BTreeMap;
use std::time::Instant;

use waiter_mintime::{minimum_time, optimize, OptimizeSettings, Request};

fn main() {
    let seed: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let show = std::env::args().any(|a| a == "--show");
    let mut rng = waiter_testkit::Rng::new(0x2545_f491_4f6c_dd1d ^ seed);
    let mut log_uniform = move |lo: f64, hi: f64| rng.log_uniform(lo, hi);
    for order in 2..=7usize {
        let cases = if order == 3 { 1000 } else { 300 };
        let (mut failed, mut wrong, mut iterations, mut seconds) = (0, 0, 0usize, 0.0);
        let mut errors: BTreeMap<String, usize> = BTreeMap::new();
        let mut worst = 0.0f64;
        for _ in 0..cases {
            let request = if order == 3 {
                let (s, v, a1) = (
                    log_uniform(1e-3, 10.0),
                    log_uniform(0.05, 5.0),
                    log_uniform(0.1, 20.0),
                );
                let (ratio, j) = (log_uniform(0.01, 100.0), log_uniform(1.0, 1e3));
                Request::jerk_limited(s, v, a1, (a1 / ratio.sqrt()).max(0.05), j)
            } else {
                let (s, v) = (log_uniform(0.05, 5.0), log_uniform(0.1, 2.0));
                let (a, r) = (log_uniform(0.5, 5.0), log_uniform(0.3, 3.0));
                Request::with_growing_caps(order, s, v, a, a / r, 10.0)
            };
            let start = Instant::now();
            let result = optimize(&request, &OptimizeSettings::default());
            seconds += start.elapsed().as_secs_f64();
            match result {
                Ok(solution) => {
                    iterations += solution.iterations.unwrap_or(0);
                    let Ok(exact) = minimum_time(&request) else {
                        continue;
                    };
                    let relative =
                        (solution.duration() - exact.duration()).abs() / exact.duration();
                    worst = worst.max(relative);
                    if relative > 1e-6 {
                        wrong += 1;
                        if show {
                            println!("off by {relative:.1e}: {request:?}");
                        }
                    }
                }
                Err(error) => {
                    failed += 1;
                    if show {
                        println!("{error}: {request:?}");
                    }
                    let kind: String = error.to_string().chars().take(40).collect();
                    *errors.entry(kind).or_default() += 1;
                }
            }
        }
        println!(
            "order {order}: {cases} cases, {failed} failed, {wrong} wrong (worst {worst:.1e}), \
             mean iterations {:.1}, mean time {:.3} ms {errors:?}",
            iterations as f64 / (cases - failed).max(1) as f64,
            1e3 * seconds / cases as f64
        );
    }
}
