//! Property tests with fixed seeds: limits and the rocking verdict.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use waiter_stability::{
    simulate, Block, LimitSettings, Part, Payload, RockingSettings, Shape, Verdict, PAPER_GRAVITY,
};

fn runner(seed: u8) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases: 128,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]),
    )
}

/// A base box with a weight on top somewhere over it.
fn payload() -> impl Strategy<Value = Payload> {
    (
        0.01..0.3f64,
        0.01..0.3f64,
        0.01..0.3f64,
        0.01..2.0f64,
        -0.5..0.5f64,
        -0.5..0.5f64,
        0.0..2.0f64,
        prop::option::of(0.05..1.5f64),
    )
        .prop_map(|(lx, ly, lz, m, fx, fy, weight, friction)| {
            let mut parts = vec![Part {
                shape: Shape::Box { size: [lx, ly, lz] },
                mass: m,
                position: [0.0, 0.0, 0.5 * lz],
            }];
            if weight > 0.01 {
                parts.push(Part {
                    shape: Shape::Cylinder {
                        radius: 0.2 * lx.min(ly),
                        height: 0.5 * lz,
                    },
                    mass: weight,
                    position: [fx * lx, fy * ly, 1.25 * lz],
                });
            }
            Payload::new("random", friction, None, Some(parts), None).unwrap()
        })
}

#[test]
fn limits_are_finite_non_negative_and_shrink_with_the_margin() {
    runner(4)
        .run(
            &(
                payload(),
                0.0..std::f64::consts::TAU,
                0.01..1.0f64,
                0.01..1.0f64,
            ),
            |(p, angle, m1, m2)| {
                let (lo, hi) = if m1 < m2 { (m1, m2) } else { (m2, m1) };
                let dir = [angle.cos(), angle.sin()];
                let at = |margin| {
                    p.limits(
                        dir,
                        &LimitSettings {
                            margin,
                            ..Default::default()
                        },
                    )
                    .unwrap()
                };
                let (a, b) = (at(lo), at(hi));
                for l in [
                    a.limits.speed_up,
                    a.limits.braking,
                    b.limits.speed_up,
                    b.limits.braking,
                ] {
                    prop_assert!(l.is_finite() && l >= 0.0);
                }
                prop_assert!(a.limits.speed_up <= b.limits.speed_up);
                prop_assert!(a.limits.braking <= b.limits.braking);
                prop_assert!(b.limits.speed_up <= b.speed_up.critical_acceleration + 1e-12);
                let k = b.stability_index.unwrap();
                prop_assert!((0.0..=1f64.tanh() + 1e-12).contains(&k));
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn never_stable_once_the_static_limit_is_exceeded() {
    let levels = prop::collection::vec(-1.5..1.5f64, 5);
    runner(5)
        .run(
            &(0.02..0.2f64, 0.002..0.05f64, 0.002..0.05f64, levels),
            |(h, rear, front, levels)| {
                let block = Block::uniform(h, rear, front, 1.0);
                let (up, down) = (
                    block.critical_speed_up(PAPER_GRAVITY),
                    block.critical_braking(PAPER_GRAVITY),
                );
                // Piecewise-constant acceleration in units of the limits.
                let accel: Vec<f64> = levels
                    .iter()
                    .map(|&l| if l >= 0.0 { l * up } else { l * down })
                    .collect();
                let a = |t: f64| accel[((t / 0.02) as usize).min(4)];
                let settings = RockingSettings {
                    settle_time: 0.2,
                    ..Default::default()
                };
                let out = simulate(&block, a, 0.1, &settings).unwrap();
                let exceeded = levels.iter().any(|&l| l.abs() > 1.0);
                prop_assert_eq!(out.verdict == Verdict::Stable, !exceeded);
                prop_assert!(out.max_tilt.is_finite() && out.max_tilt >= 0.0);
                Ok(())
            },
        )
        .unwrap();
}
