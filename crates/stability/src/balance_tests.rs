//! Unit tests of the balance condition.

use super::*;

fn square(b: f64, h: f64, g: f64) -> SupportRegion {
    let lines = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]
        .map(|normal| SupportLine {
            normal,
            critical: g * b / h,
            source: LimitSource::Geometry,
        })
        .to_vec();
    SupportRegion::new(lines, g).unwrap()
}

#[test]
fn gauge_and_reach_of_a_square() {
    let r = square(0.05, 0.1, 9.81);
    assert!((r.gauge([0.25, 0.0]) - 0.5).abs() < 1e-15);
    assert!((r.gauge([0.25, -0.5]) - 1.0).abs() < 1e-15);
    assert_eq!(r.gauge([0.0, 0.0]), 0.0);
    assert!(r.gauge([f64::NAN, 0.0]).is_nan());
    let d = 30f64.to_radians();
    let reach = r.reach([d.cos(), d.sin()]).unwrap();
    assert!((reach.critical - 9.81 * 0.5 / d.cos()).abs() < 1e-14);
    assert_eq!(reach.source, Some(LimitSource::Geometry));
    assert!(r.reach([0.0, 0.0]).is_err());
}

#[test]
fn an_unbounded_direction_has_infinite_reach() {
    let strip = SupportRegion::new(
        vec![SupportLine {
            normal: [2.0, 0.0],
            critical: 1.0,
            source: LimitSource::Trials,
        }],
        9.81,
    )
    .unwrap();
    assert_eq!(strip.lines()[0].normal, [1.0, 0.0]);
    assert!(strip.reach([0.0, 1.0]).unwrap().critical.is_infinite());
    assert!(strip.reach([-1.0, 0.0]).unwrap().source.is_none());
}

#[test]
fn bad_lines_are_refused() {
    let bad = |normal: [f64; 2], critical: f64| {
        SupportRegion::new(
            vec![SupportLine {
                normal,
                critical,
                source: LimitSource::Geometry,
            }],
            9.81,
        )
    };
    assert!(bad([0.0, 0.0], 1.0).is_err());
    assert!(bad([f64::NAN, 1.0], 1.0).is_err());
    assert!(bad([1.0, 0.0], -1.0).is_err());
    assert!(SupportRegion::new(vec![], 0.0).is_err());
}

#[test]
fn vertical_acceleration_scales_the_load_and_free_fall_lifts_off() {
    let b = BalanceCondition::new(square(0.05, 0.1, 9.81), Some(0.5), None).unwrap();
    let up = b
        .evaluate(&TrayMotion::level([1.0, 0.0, 9.81], 9.81))
        .unwrap();
    // (g + a_z) = 2 g: half the load of a level tray.
    assert!((up.load[0] - 1.0 / (2.0 * 9.81)).abs() < 1e-15);
    let fall = b
        .evaluate(&TrayMotion::level([0.0, 0.0, -9.81], 9.81))
        .unwrap();
    assert_eq!(fall.within(1.0), Err(Imbalance::LiftsOff));
    let nan = b
        .evaluate(&TrayMotion::level([f64::NAN, 0.0, 0.0], 9.81))
        .unwrap();
    assert!(nan.within(1.0).is_err());
}

#[test]
fn a_rotating_tray_needs_the_mass_distribution() {
    let b = BalanceCondition::new(square(0.05, 0.1, 9.81), None, None).unwrap();
    let spin = TrayMotion {
        angular_velocity: [0.0, 0.0, 1.0],
        ..TrayMotion::level([0.0; 3], 9.81)
    };
    assert!(matches!(
        b.evaluate(&spin),
        Err(StabilityError::MassUnknown { .. })
    ));
}

#[test]
fn from_world_rotates_gravity_into_the_payload_frame() {
    // Payload frame tilted by 0.1 rad about world x.
    let (s, c) = 0.1f64.sin_cos();
    let r = [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]];
    let m = TrayMotion::from_world(&r, [0.0; 3], [0.0; 3], [0.0; 3], 9.81);
    assert!((m.gravity[1] + 9.81 * s).abs() < 1e-15);
    assert!((m.gravity[2] + 9.81 * c).abs() < 1e-15);
    // At rest on that tilt the load is tan(0.1) sideways.
    let b = BalanceCondition::new(square(0.05, 0.1, 9.81), None, None).unwrap();
    let state = b.evaluate(&m).unwrap();
    assert!((state.load[1] - 0.1f64.tan()).abs() < 1e-15);
}
