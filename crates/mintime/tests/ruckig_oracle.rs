//! `minimum_time` (n = 3) against Ruckig's time-optimal duration for the same
//! rest-to-rest problem (rsruckig, a pure-Rust port, as an independent oracle).

use rsruckig::prelude::*;
use waiter_mintime::{
    divide_and_concur, minimum_time, JerkLimited, JerkLimits, MintimeError, Request,
};

/// Relative duration agreement required.
const AGREEMENT: f64 = 1e-9;

fn ruckig_duration(s: f64, v: f64, a1: f64, a2: f64, j: f64) -> f64 {
    let mut otg = Ruckig::<1, ThrowErrorHandler>::new(None, 0.001);
    let input = waiter_testkit::ruckig_input([s, v, a1, a2, j]);
    let mut trajectory = Trajectory::new(None);
    otg.calculate(&input, &mut trajectory)
        .expect("ruckig solves every valid rest-to-rest problem");
    trajectory.get_duration()
}

#[test]
fn minimum_time_equals_ruckig_on_10_000_random_problems() {
    let mut rng = waiter_testkit::Rng::new(waiter_testkit::DEFAULT_SEED);
    let mut worst = (0.0f64, String::new());
    let mut regimes = [0usize; 3];
    let mut worst_fast = 0.0f64;
    for case in 0..10_000 {
        let kind = case % 4;
        let j = match kind {
            0 => rng.log_uniform(1e3, 1e6), // very large jerk
            _ => rng.log_uniform(0.1, 1e3),
        };
        let a1 = rng.log_uniform(0.05, 50.0);
        let ratio = rng.log_uniform(1e-2, 1e2); // speed-up/braking ratio up to 100
        let a2 = a1 / ratio;
        let v = rng.log_uniform(0.01, 10.0);
        let s = match kind {
            1 => rng.log_uniform(1e-6, 1e-3), // very short moves
            _ => rng.log_uniform(1e-3, 100.0),
        };
        let ours = minimum_time(&Request::jerk_limited(s, v, a1, a2, j))
            .unwrap_or_else(|e| panic!("case {case}: {e}"));
        let theirs = ruckig_duration(s, v, a1, a2, j);
        let rel = (ours.duration() - theirs).abs() / theirs;
        // The allocation-free closed form agrees too, and ends where it should.
        let fast = JerkLimited::minimum_time(&JerkLimits::new(s, v, a1, a2, j)).unwrap();
        let fast_rel = (fast.duration() - theirs).abs() / theirs;
        worst_fast = worst_fast.max(fast_rel);
        let [p_end, v_end, a_end, _] = fast.state_at(fast.duration());
        assert!(
            (p_end - s).abs() <= 1e-12 * s,
            "case {case}: end {p_end} vs {s}"
        );
        assert!(
            v_end.abs() <= 1e-12 * v && a_end.abs() <= 1e-12 * a1.max(a2),
            "case {case}"
        );
        assert!(fast.reached_velocity() <= v * (1.0 + 1e-12));
        assert!(
            fast.reached_speed_up() <= a1 * (1.0 + 1e-12)
                && fast.reached_braking() <= a2 * (1.0 + 1e-12)
        );
        match (
            divide_and_concur(&Request::jerk_limited(s, v, a1, a2, j)),
            JerkLimited::divide_and_concur(&JerkLimits::new(s, v, a1, a2, j)),
        ) {
            (Ok(slow), Ok(quick)) => {
                assert!((slow.duration() - quick.duration()).abs() <= 1e-12 * slow.duration())
            }
            (
                Err(MintimeError::Infeasible { segment: a, .. }),
                Err(MintimeError::Infeasible { segment: b, .. }),
            ) => assert_eq!(a, b),
            (x, y) => panic!("case {case}: {x:?} vs {y:?}"),
        }
        regimes[0] += usize::from(ours.reached.velocity < v * (1.0 - 1e-12));
        regimes[1] += usize::from(ours.reached.speed_up[0] < a1 * (1.0 - 1e-12));
        regimes[2] += usize::from(ours.reached.braking[0] < a2 * (1.0 - 1e-12));
        if rel > worst.0 {
            worst = (
                rel,
                format!(
                    "case {case}: S={s} V={v} A1={a1} A2={a2} J={j}: ours {} ruckig {theirs}",
                    ours.duration()
                ),
            );
        }
    }
    assert!(
        worst.0 <= AGREEMENT,
        "worst relative difference {:e} at {}",
        worst.0,
        worst.1
    );
    assert!(worst_fast <= AGREEMENT, "JerkLimited worst {worst_fast:e}");
    println!(
        "worst relative difference: minimum_time {:e}, JerkLimited {worst_fast:e}",
        worst.0
    );
    // the sample exercises every regime: V, A1 and A2 each not reached often
    assert!(
        regimes.iter().all(|&k| k > 500),
        "regime counts {regimes:?}"
    );
}
