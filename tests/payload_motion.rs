//! The plywood block of Tables II-IV riding minimum-time s-curves: the
//! rocking simulation of waiter-stability on profiles from waiter-mintime.

use waiter_mintime::{minimum_time, Request};
use waiter_stability::{
    simulate, Edge, LimitSettings, Payload, RockingSettings, Verdict, PAPER_GRAVITY,
};

const PLYWOOD: &str = include_str!("../robots/payloads/plywood-block.json");

fn verdict(speed_up: f64, braking: f64) -> waiter_stability::RockingOutcome {
    let plywood = Payload::from_json(PLYWOOD).unwrap();
    let block = plywood.rocking_block([1.0, 0.0], PAPER_GRAVITY).unwrap();
    // The paper's experiment: J = 9, V = 0.3, S = 0.4.
    let solution = minimum_time(&Request::jerk_limited(0.4, 0.3, speed_up, braking, 9.0)).unwrap();
    let profile = &solution.profile;
    simulate(
        &block,
        |t| profile.state_at(t).acceleration(),
        profile.duration(),
        &RockingSettings::default(),
    )
    .unwrap()
}

#[test]
fn table_iv_symmetric_profiles_up_to_the_static_limit_are_stable() {
    let limit = Payload::from_json(PLYWOOD)
        .unwrap()
        .limits([1.0, 0.0], &LimitSettings::default())
        .unwrap();
    // Table IV's stable rows and the rest up to our static braking limit 0.5606.
    for a in [0.3, 0.35, 0.4, 0.42, 0.46, 0.5, 0.52] {
        assert!(a < limit.braking.critical_acceleration);
        let out = verdict(a, a);
        assert_eq!(out.verdict, Verdict::Stable, "A = {a}: {out:?}");
    }
}

#[test]
fn the_headline_asymmetric_profile_is_stable() {
    // Table V, A1 = 0.7, A2 = 0.4: leaning back stays under 0.8598.
    assert_eq!(verdict(0.7, 0.4).verdict, Verdict::Stable);
}

#[test]
fn braking_well_above_the_forward_limit_tips_forward() {
    let out = verdict(0.4, 1.2);
    assert_eq!(out.verdict, Verdict::TipOver, "{out:?}");
    assert_eq!(out.max_tilt_edge, Some(Edge::Front));
    // Speeding up above the backward limit (0.8598) lifts the block backward.
    let out = verdict(1.0, 0.4);
    assert_ne!(out.verdict, Verdict::Stable, "{out:?}");
}
