//! The rocking simulation against closed forms and conservation laws.

use waiter_stability::{
    simulate, simulate_observed, Block, Edge, RockingSettings, Verdict, PAPER_GRAVITY,
};

const G: f64 = PAPER_GRAVITY;

fn block() -> Block {
    // 4 cm x 16 cm uniform block, slightly off-centre centre of mass.
    Block::uniform(0.08, 0.022, 0.018, 0.3)
}

#[test]
fn no_lift_off_below_the_critical_acceleration() {
    let b = block();
    let settings = RockingSettings::default();
    let up = 0.999 * b.critical_speed_up(G);
    let down = 0.999 * b.critical_braking(G);
    let a = move |t: f64| if t < 0.5 { up } else { -down };
    let out = simulate(&b, a, 1.0, &settings).unwrap();
    assert_eq!(out.verdict, Verdict::Stable);
    assert_eq!(out.lift_off_time, None);
    assert_eq!(out.max_tilt, 0.0);
}

#[test]
fn step_above_critical_lifts_at_zero_and_follows_the_linearised_solution() {
    let b = block();
    let a = 1.2 * b.critical_speed_up(G);
    let settings = RockingSettings {
        settle_time: 0.0,
        ..Default::default()
    };
    let r = b.rear.hypot(b.height);
    let alpha = (b.rear / b.height).atan();
    let i_edge = b.inertia + b.mass * r * r;
    // phi'' = k0 + k1 phi for small phi.
    let k0 = b.mass * r * (a * alpha.cos() - G * alpha.sin()) / i_edge;
    let k1 = b.mass * r * (a * alpha.sin() + G * alpha.cos()) / i_edge;
    let mut worst = 0.0f64;
    let mut compared = 0;
    let out = simulate_observed(
        &b,
        |_| a,
        0.1,
        &settings,
        |s| {
            if s.time > 0.0 && s.tilt < 1e-4 {
                let linear = k0 / k1 * ((k1.sqrt() * s.time).cosh() - 1.0);
                worst = worst.max((s.tilt - linear).abs() / linear);
                compared += 1;
                assert_eq!(s.edge, Some(Edge::Rear));
            }
        },
    )
    .unwrap();
    assert_eq!(out.lift_off_time, Some(0.0));
    assert!(compared > 20, "{compared}");
    // The neglected terms are O(phi) <= 1e-4 relative.
    assert!(worst < 3e-4, "worst relative deviation {worst}");
}

#[test]
fn free_rocking_conserves_energy_between_impacts_and_loses_it_at_impacts() {
    let b = block();
    let pulse = 1.5 * b.critical_speed_up(G);
    let settings = RockingSettings {
        settle_time: 1.5,
        ..Default::default()
    };
    let mut segments: Vec<Vec<f64>> = Vec::new();
    let mut last_edge = None;
    let out = simulate_observed(
        &b,
        |_| pulse,
        0.05,
        &settings,
        |s| {
            if s.time <= 0.05 + 1e-12 {
                return;
            }
            let Some(edge) = s.edge else {
                last_edge = None;
                return;
            };
            if last_edge != Some(edge) || s.tilt == 0.0 {
                segments.push(Vec::new());
            }
            last_edge = Some(edge);
            segments
                .last_mut()
                .unwrap()
                .push(b.energy(edge, s.tilt, s.rate, G));
        },
    )
    .unwrap();
    assert_eq!(out.verdict, Verdict::Wobble, "{out:?}");
    assert!(out.impacts >= 3, "{out:?}");
    let mut worst = 0.0f64;
    for seg in segments.iter().filter(|s| s.len() > 10) {
        let e0 = seg[0];
        for e in seg {
            worst = worst.max((e - e0).abs() / e0.abs());
        }
    }
    assert!(worst < 1e-9, "energy drift {worst}");
    let starts: Vec<f64> = segments
        .iter()
        .filter(|s| s.len() > 10)
        .map(|s| s[0])
        .collect();
    assert!(starts.windows(2).all(|w| w[1] < w[0]), "{starts:?}");
}

#[test]
fn fourth_order_convergence_in_the_step() {
    let b = block();
    let peak = 1.4 * b.critical_speed_up(G);
    // A smooth pulse; it lifts the block at t = 0.16 asin(1 / 1.4) / pi.
    let a = move |t: f64| peak * (std::f64::consts::PI * t / 0.16).sin();
    let tilt_at = |step: f64| {
        let settings = RockingSettings {
            step,
            settle_time: 0.0,
            ..Default::default()
        };
        let mut tilt = None;
        let out = simulate_observed(&b, a, 0.16, &settings, |s| {
            if (s.time - 0.12).abs() < 1e-9 {
                tilt = Some(s.tilt);
            }
        })
        .unwrap();
        let lift = 0.16 * (1.0f64 / 1.4).asin() / std::f64::consts::PI;
        assert!((out.lift_off_time.unwrap() - lift).abs() < 1e-11);
        tilt.unwrap()
    };
    let reference = tilt_at(1e-5);
    assert!(reference > 1e-4, "{reference}");
    let coarse = (tilt_at(4e-3) - reference).abs();
    let fine = (tilt_at(2e-3) - reference).abs();
    assert!(coarse > 0.0 && fine > 0.0);
    // Halving the step divides the error by about 2^4 = 16.
    let ratio = coarse / fine;
    assert!(ratio > 12.0 && ratio < 20.0, "ratio {ratio}");
    // The default step is accurate to 1e-10 rad here.
    assert!((tilt_at(1e-4) - reference).abs() < 1e-10);
}

#[test]
fn long_hard_braking_tips_forward() {
    let b = block();
    let hard = -3.0 * b.critical_braking(G);
    let out = simulate(&b, |_| hard, 1.0, &RockingSettings::default()).unwrap();
    assert_eq!(out.verdict, Verdict::TipOver);
    assert_eq!(out.max_tilt_edge, Some(Edge::Front));
    assert!(out.tip_over_time.unwrap() < 1.0);
}

#[test]
fn sliding_flag_and_bad_input() {
    let b = block();
    let settings = RockingSettings {
        friction: Some(0.1),
        ..Default::default()
    };
    let out = simulate(&b, |_| 0.2 * G, 0.1, &settings).unwrap();
    assert!(out.slides);
    let out = simulate(&b, |_| 0.05 * G, 0.1, &settings).unwrap();
    assert!(!out.slides);
    let bad = Block { height: -1.0, ..b };
    assert!(simulate(&bad, |_| 0.0, 1.0, &settings).is_err());
    let bad_step = RockingSettings {
        step: 0.0,
        ..settings
    };
    assert!(simulate(&b, |_| 0.0, 1.0, &bad_step).is_err());
    assert!(simulate(&b, |_| 0.0, f64::NAN, &settings).is_err());
}
