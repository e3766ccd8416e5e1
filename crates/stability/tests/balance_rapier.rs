//! An independent physics check of the balance condition: rapier3d, a
//! rigid-body engine with contact and Coulomb friction, carries a block on
//! a kinematically driven tray at 0.9x and 1.1x of the static limit that
//! `waiter-stability`'s balance condition gives, along and across the
//! payload's `x` axis. The block must stay put below the limit and tip or
//! slide above it, as the condition says.

use rapier3d::prelude::*;
use waiter_stability::{Imbalance, LimitSettings, Payload, TrayMotion};

const GRAVITY: f64 = 9.81;
/// Seconds at rest before the tray moves (the contact settles).
const SETTLE: f64 = 0.3;
/// Jerk of the ramp up to the held acceleration (m/s^3).
const RAMP_JERK: f64 = 20.0;
/// How long the acceleration is held (s).
const HOLD: f64 = 1.0;
/// The block counts as tipped past this rotation (rad).
const TIPPED: f64 = 0.05;
/// The block counts as sliding past this slip relative to the tray (m).
const SLID: f64 = 0.005;

/// A box resting on the tray in rapier: footprint `[-rear, front]` along
/// the payload's x and `[-side, side]` along y around the centre of mass's
/// ground point, centre of mass at height `h`, box height `2 h`, uniform
/// inertia of that box about the centre of mass.
#[derive(Clone, Copy, Debug)]
struct RapierBlock {
    rear: f64,
    front: f64,
    side: f64,
    height: f64,
    friction: f64,
}

#[derive(Debug, PartialEq, Eq, Clone, Copy)]
enum Outcome {
    Stays,
    Tips,
    Slides,
}

/// Drive the tray along `direction` (payload frame = world frame here) at
/// `acceleration` after a jerk-limited ramp; what does the block do?
fn simulate(block: RapierBlock, direction: [f64; 2], acceleration: f64) -> Outcome {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -GRAVITY as f32);
    world.integration_parameters.dt = 5e-4;
    let (tray, _) = world.insert(
        RigidBodyBuilder::kinematic_position_based().translation(Vector::new(0.0, 0.0, -0.01)),
        ColliderBuilder::cuboid(1.0, 1.0, 0.01)
            .friction(block.friction as f32)
            .restitution(0.0),
    );
    let length = block.rear + block.front;
    let centre_x = 0.5 * (block.front - block.rear);
    let h = block.height;
    // The collider is centred on the box; the centre of mass sits at the
    // origin's x, y and at height h: local offset (-centre_x, 0, 0).
    let (lx, ly, lz) = (length, 2.0 * block.side, 2.0 * h);
    let mass = 0.1f32;
    let inertia = Vector::new(
        (mass as f64 * (ly * ly + lz * lz) / 12.0) as f32,
        (mass as f64 * (lx * lx + lz * lz) / 12.0) as f32,
        (mass as f64 * (lx * lx + ly * ly) / 12.0) as f32,
    );
    let collider = ColliderBuilder::cuboid((0.5 * lx) as f32, (0.5 * ly) as f32, (0.5 * lz) as f32)
        .friction(block.friction as f32)
        .restitution(0.0)
        .mass_properties(MassProperties::new(
            Vector::new(-centre_x as f32, 0.0, 0.0),
            mass,
            inertia,
        ));
    let (body, _) = world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(centre_x as f32, 0.0, h as f32))
            .can_sleep(false),
        collider,
    );
    let dt = world.integration_parameters.dt as f64;
    let ramp = acceleration / RAMP_JERK;
    let end = SETTLE + ramp + HOLD;
    let travelled = |t: f64| -> f64 {
        let t = t - SETTLE;
        if t <= 0.0 {
            0.0
        } else if t <= ramp {
            RAMP_JERK * t * t * t / 6.0
        } else {
            let (p, v) = (
                RAMP_JERK * ramp.powi(3) / 6.0,
                0.5 * RAMP_JERK * ramp * ramp,
            );
            let s = t - ramp;
            p + v * s + 0.5 * acceleration * s * s
        }
    };
    let steps = (end / dt).ceil() as usize;
    let mut offset0 = None;
    for k in 0..steps {
        let t = (k + 1) as f64 * dt;
        let s = travelled(t);
        world.bodies[tray].set_next_kinematic_translation(Vector::new(
            (s * direction[0]) as f32,
            (s * direction[1]) as f32,
            -0.01,
        ));
        world.step();
        let b = &world.bodies[body];
        let angle = b.rotation().to_scaled_axis().length() as f64;
        if angle > TIPPED {
            return Outcome::Tips;
        }
        let tray_at = world.bodies[tray].translation();
        let rel = b.translation() - tray_at;
        let offset = [rel.x as f64, rel.y as f64];
        if t >= SETTLE {
            let o0 = *offset0.get_or_insert(offset);
            if (offset[0] - o0[0]).hypot(offset[1] - o0[1]) > SLID {
                return Outcome::Slides;
            }
        }
    }
    Outcome::Stays
}

/// The balance condition's verdict on a level tray at `acceleration`
/// along `direction` (payload frame), judged at the static limits.
fn model(payload: &Payload, direction: [f64; 2], acceleration: f64) -> Outcome {
    let balance = payload.balance(&LimitSettings::default()).unwrap();
    let a = [
        acceleration * direction[0],
        acceleration * direction[1],
        0.0,
    ];
    let state = balance.evaluate(&TrayMotion::level(a, GRAVITY)).unwrap();
    match state.within(1.0) {
        Ok(()) => Outcome::Stays,
        Err(Imbalance::TipsOver) => Outcome::Tips,
        Err(Imbalance::Slides) => Outcome::Slides,
        Err(Imbalance::LiftsOff) => panic!("a level tray never lifts the block"),
    }
}

/// The static limit along `direction`: where the condition first fails.
fn static_limit(payload: &Payload, direction: [f64; 2]) -> f64 {
    let settings = LimitSettings {
        margin: 1.0,
        ..LimitSettings::default()
    };
    payload
        .limits(direction, &settings)
        .unwrap()
        .limits
        .speed_up
}

/// The rapier block with the payload's support region: levers `h reach / g`
/// along +-x and +-y from the balance condition, the geometry's centre of
/// mass height, and a friction coefficient.
fn rapier_block(payload: &Payload, friction: f64) -> RapierBlock {
    let balance = payload.balance(&LimitSettings::default()).unwrap();
    let h = balance.mass_distribution().unwrap().centre_of_mass[2];
    let lever = |u: [f64; 2]| balance.region().reach(u).unwrap().critical * h / GRAVITY;
    let side = lever([0.0, 1.0]);
    assert!((side - lever([0.0, -1.0])).abs() < 1e-12);
    RapierBlock {
        // Speeding up along +x tips the block about its rear edge.
        rear: lever([1.0, 0.0]),
        front: lever([-1.0, 0.0]),
        side,
        height: h,
        friction,
    }
}

fn check(name: &str, payload: &Payload, block: RapierBlock, expected_above: Outcome) {
    for direction in [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]] {
        let limit = static_limit(payload, direction);
        for factor in [0.9, 1.1] {
            let a = factor * limit;
            let predicted = model(payload, direction, a);
            let simulated = simulate(block, direction, a);
            eprintln!(
                "{name} along {direction:?}: {factor} x {limit:.4} m/s^2: model {predicted:?}, rapier {simulated:?}"
            );
            assert_eq!(
                predicted, simulated,
                "{name} along {direction:?} at {factor}x"
            );
            if factor > 1.0 && direction == [1.0, 0.0] {
                assert_eq!(predicted, expected_above, "{name}");
            }
        }
    }
}

#[test]
fn plywood_equivalent_block_tips_above_its_limits_and_stays_below() {
    let plywood =
        Payload::from_json(include_str!("../../../robots/payloads/plywood-block.json")).unwrap();
    // No friction in the file: the condition does not judge sliding, so the
    // simulated block gets a friction high enough never to slide first.
    let block = rapier_block(&plywood, 1.5);
    // The trials set the levers along x (Table III), the box sideways.
    assert!((block.rear * GRAVITY / block.height - 0.8597).abs() < 1e-3);
    check("plywood", &plywood, block, Outcome::Tips);
}

#[test]
fn tall_box_tips_above_its_limit_and_stays_below() {
    let tall = Payload::from_json(
        r#"{"name": "tall box", "friction": 0.9, "parts": [
            {"box": {"size": [0.04, 0.04, 0.2]}, "mass": 0.3, "position": [0, 0, 0.1]}]}"#,
    )
    .unwrap();
    let block = rapier_block(&tall, 0.9);
    assert!((block.side - 0.02).abs() < 1e-12);
    check("tall box", &tall, block, Outcome::Tips);
}

#[test]
fn low_friction_box_slides_above_its_limit_and_stays_below() {
    let flat = Payload::from_json(
        r#"{"name": "low-friction box", "friction": 0.2, "parts": [
            {"box": {"size": [0.1, 0.1, 0.05]}, "mass": 0.2, "position": [0, 0, 0.025]}]}"#,
    )
    .unwrap();
    let block = rapier_block(&flat, 0.2);
    check("low-friction box", &flat, block, Outcome::Slides);
}
