//! `minimum_time` (n = 3) against Ruckig's time-optimal duration for the same
//! rest-to-rest problem (rsruckig, a pure-Rust port, as an independent oracle).

use rsruckig::prelude::*;
use waiter_mintime::{
    divide_and_concur, minimum_time, stop, to_rest, JerkLimited, JerkLimits, LineState,
    MintimeError, Request, StateLimits,
};

/// Relative duration agreement required.
const AGREEMENT: f64 = 1e-9;

fn ruckig_duration(s: f64, v: f64, a1: f64, a2: f64, j: f64) -> f64 {
    duration_of(&waiter_testkit::ruckig_input([s, v, a1, a2, j]))
}

/// Ruckig's time-optimal duration for `input`.
fn duration_of(input: &InputParameter<1>) -> f64 {
    let mut otg = Ruckig::<1, ThrowErrorHandler>::new(None, 0.001);
    let mut trajectory = Trajectory::new(None);
    otg.calculate(input, &mut trajectory).expect(
        "ruckig solves every problem given (rest-to-rest, or a state that can stop accelerating)",
    );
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

/// Ruckig's time-optimal duration from a moving state to rest at `target`.
fn ruckig_state_to_rest(start: LineState, target: f64, l: &StateLimits) -> f64 {
    let mut input = InputParameter::new(None);
    input.current_position[0] = start.position;
    input.current_velocity[0] = start.velocity;
    input.current_acceleration[0] = start.acceleration;
    input.target_position[0] = target;
    input.max_velocity[0] = l.max_velocity;
    input.min_velocity = Some(DataArrayOrVec::Stack([l.min_velocity]));
    input.max_acceleration[0] = l.max_acceleration;
    input.min_acceleration = Some(DataArrayOrVec::Stack([l.min_acceleration]));
    input.max_jerk[0] = l.jerk;
    duration_of(&input)
}

#[test]
fn to_rest_equals_ruckig_state_to_state_on_10_000_random_states() {
    // (another seed with RUCKIG_SEED=N, for sweeps; the default is fixed)
    let seed = std::env::var("RUCKIG_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(waiter_testkit::DEFAULT_SEED);
    let mut rng = waiter_testkit::Rng::new(seed);
    let (mut worst, mut worst_case) = (0.0f64, 0);
    let mut cruising = 0;
    let mut case = 0;
    while case < 10_000 {
        let j = rng.log_uniform(0.5, 500.0);
        let l = StateLimits {
            max_velocity: rng.log_uniform(0.05, 5.0),
            min_velocity: -rng.log_uniform(0.05, 5.0),
            max_acceleration: rng.log_uniform(0.05, 20.0),
            min_acceleration: -rng.log_uniform(0.05, 20.0),
            jerk: j,
        };
        let start = LineState {
            position: rng.uniform(-1.0, 1.0),
            velocity: rng.uniform(l.min_velocity, l.max_velocity),
            acceleration: rng.uniform(l.min_acceleration, l.max_acceleration),
        };
        // only the states that can stop accelerating within the limits
        // (Ruckig brakes the others first, which is not time-optimal)
        if start.validate(&l).is_err() {
            continue;
        }
        // targets ahead, behind, and on the stopping point's either side
        let reach = l.max_velocity.max(-l.min_velocity);
        let target = match case % 3 {
            0 => start.position + rng.uniform(-1.0, 1.0) * reach,
            1 => stop(start, &l).unwrap().end().position + rng.uniform(-1e-3, 1e-3) * reach,
            _ => start.position + rng.uniform(-10.0, 10.0) * reach,
        };
        let ours = to_rest(start, target, &l).unwrap_or_else(|e| panic!("case {case}: {e}"));
        let theirs = ruckig_state_to_rest(start, target, &l);
        let gap = (ours.duration() - theirs).abs();
        if gap > worst {
            (worst, worst_case) = (gap, case);
        }
        // it ends at rest on the target, within every limit
        // (to rounding of the distance travelled: a slow reverse can go tens
        // of metres out and back)
        let end = ours.end();
        let travelled = (0..=200)
            .map(|k| (ours.state_at(ours.duration() * k as f64 / 200.0)[0] - start.position).abs())
            .fold(0.0f64, f64::max);
        let scale = 1.0 + target.abs() + start.position.abs() + travelled;
        assert!(
            (end.position - target).abs() <= 1e-9 * scale,
            "case {case}: ends at {} not {target}",
            end.position
        );
        assert!(end.velocity.abs() <= 1e-9 * reach && end.acceleration.abs() <= 1e-9 * j);
        for k in 0..=200 {
            let [_, v, a, jk] = ours.state_at(ours.duration() * k as f64 / 200.0);
            assert!(v <= l.max_velocity * (1.0 + 1e-9) && v >= l.min_velocity * (1.0 + 1e-9));
            assert!(
                a <= l.max_acceleration * (1.0 + 1e-9) + 1e-12
                    && a >= l.min_acceleration * (1.0 + 1e-9) - 1e-12,
                "case {case}: a = {a}"
            );
            assert!(jk.abs() <= j);
        }
        cruising += usize::from(ours.durations()[3] > 0.0);
        case += 1;
    }
    println!(
        "worst |ours - ruckig| = {worst:.3e} s (case {worst_case}); {cruising} of 10000 cruise"
    );
    assert!(worst <= 1e-9, "case {worst_case}: {worst:e} s");
    // both regimes are exercised
    assert!(cruising > 1000 && cruising < 9000, "{cruising}");
}
