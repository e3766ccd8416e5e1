//! Table III of the paper, reproduced by waiter-stability from its printed
//! trial angles (the printed numbers live in `waiter::paper`).

use waiter::paper::{TABLE_III, TABLE_III_AVERAGE};
use waiter_stability::{LimitSettings, LimitSource, Payload, TrialSummary, PAPER_GRAVITY};

const PLYWOOD: &str = include_str!("../robots/payloads/plywood-block.json");

#[test]
fn per_trial_accelerations_match_the_printed_ones() {
    let back: Vec<f64> = TABLE_III.iter().map(|r| r.0).collect();
    let front: Vec<f64> = TABLE_III.iter().map(|r| r.1).collect();
    let b = TrialSummary::from_angles("back", &back, PAPER_GRAVITY).unwrap();
    let f = TrialSummary::from_angles("front", &front, PAPER_GRAVITY).unwrap();
    for (i, row) in TABLE_III.iter().enumerate() {
        // Angles printed to 1e-4 rad move g tan(theta) by up to 5e-4.
        assert!(
            (b.accelerations[i] - row.2).abs() < 6e-4,
            "trial {} back",
            i + 1
        );
        assert!(
            (f.accelerations[i] - row.3).abs() < 6e-4,
            "trial {} front",
            i + 1
        );
    }
    // Averages: the printed 0.8598 / 0.5603 and 0.0874 / 0.0570.
    let (back_angle, front_angle, back_accel, front_accel) = TABLE_III_AVERAGE;
    assert!(
        (b.mean_acceleration - back_accel).abs() < 3e-4,
        "{}",
        b.mean_acceleration
    );
    assert!(
        (f.mean_acceleration - front_accel).abs() < 3e-4,
        "{}",
        f.mean_acceleration
    );
    assert!((b.mean_angle - back_angle).abs() < 1.5e-4);
    assert!((f.mean_angle - front_angle).abs() < 1.5e-4);
    // The paper's forward average angle (0.0570) is not the mean of its own
    // printed trials: that mean is 0.05708, which rounds to 0.0571.
    assert!((f.mean_angle - 0.05708).abs() < 1e-12);
    assert_eq!(format!("{:.4}", f.mean_angle), "0.0571");
    // The most conservative trials: 0.0834 back (trials 2, 7), 0.0524 front (7).
    assert_eq!(b.min_angle, 0.0834);
    assert_eq!(f.min_angle, 0.0524);
    assert!(b.spread > 0.02 && b.spread < 0.04, "{}", b.spread);
}

#[test]
fn plywood_file_gives_the_papers_limits_along_x_and_mirrored_along_minus_x() {
    let plywood = Payload::from_json(PLYWOOD).unwrap();
    let settings = LimitSettings::default();
    let r = plywood.limits([1.0, 0.0], &settings).unwrap();
    assert_eq!(r.speed_up.source, LimitSource::Trials);
    assert!((r.speed_up.critical_acceleration - TABLE_III_AVERAGE.2).abs() < 3e-4);
    assert!((r.braking.critical_acceleration - TABLE_III_AVERAGE.3).abs() < 3e-4);
    assert!((r.limits.braking - 0.7 * r.braking.critical_acceleration).abs() < 1e-15);
    assert!(r.sliding_acceleration.is_none());
    let k = r.stability_index.unwrap();
    // One box resting on its whole base: A_b = A_p.
    assert!((k - 1f64.tanh()).abs() < 1e-9, "{k}");
    let back = plywood.limits([-2.0, 0.0], &settings).unwrap();
    assert_eq!(back.speed_up, r.braking);
    assert_eq!(back.braking, r.speed_up);
    // Off the trials' axis the box's own geometry decides.
    let side = plywood.limits([0.0, 1.0], &settings).unwrap();
    assert_eq!(side.speed_up.source, LimitSource::Geometry);
    assert!((side.speed_up.critical_acceleration - 9.81 * 0.0255 / 0.048).abs() < 1e-9);
}

#[test]
fn equivalent_block_reproduces_the_trial_limits() {
    let plywood = Payload::from_json(PLYWOOD).unwrap();
    let r = plywood
        .limits([1.0, 0.0], &LimitSettings::default())
        .unwrap();
    let block = plywood.rocking_block([1.0, 0.0], PAPER_GRAVITY).unwrap();
    assert!((block.rear + block.front - 0.012).abs() < 1e-15);
    assert!(
        (block.critical_speed_up(PAPER_GRAVITY) - r.speed_up.critical_acceleration).abs() < 1e-12
    );
    assert!(
        (block.critical_braking(PAPER_GRAVITY) - r.braking.critical_acceleration).abs() < 1e-12
    );
    // h = L / (tan_b + tan_f) = 0.012 / (0.08763 + 0.05714) = 0.0829 m.
    assert!((block.height - 0.0829).abs() < 1e-4, "{}", block.height);
}
