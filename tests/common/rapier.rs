//! rapier3d, an independent rigid-body engine: a payload carried on a
//! kinematic tray that follows a given pose trajectory, and whether it
//! stays, tips or slides (shared by the tilting-tray and the closed-loop
//! tests).

use nalgebra::{Matrix3, Vector3};
use rapier3d::prelude::*;
use waiter_stability::{LimitSettings, Payload};

/// Gravity (m/s^2).
pub const GRAVITY: f64 = 9.81;

/// A shipped payload by name.
pub fn payload(name: &str) -> Payload {
    let path = format!("{}/robots/payloads/{name}.json", env!("CARGO_MANIFEST_DIR"));
    Payload::from_json(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Seconds at rest before the tray moves (the contact settles).
pub const SETTLE: f64 = 0.3;
/// rapier's length unit (m): its geometric tolerances (the 5 mm slop, the
/// 2 cm prediction distance at 1 m) scale with it. The plywood block's
/// support levers are 2.7 and 4.2 mm, below the default slop: at 1 cm the
/// slop is 50 um. (At 1 m the block rocks off a tilting tray that the
/// model and rapier at 5 mm and 2 cm both find safe; 0.5 cm and 2 cm give
/// the same verdicts as 1 cm.)
pub const LENGTH_UNIT: f32 = 0.01;
/// Seconds after the plan ends that the tray is held still.
pub const AFTER: f64 = 0.5;
/// The object counts as tipped past this rotation relative to the tray
/// (rad).
pub const TIPPED: f64 = 0.05;
/// It counts as sliding past this slip relative to the tray (m).
pub const SLID: f64 = 0.005;

#[derive(Debug, PartialEq, Eq, Clone, Copy)]
pub enum Outcome {
    Stays,
    Tips,
    Slides,
}

/// What the simulated object is: a box with the payload's support levers
/// (the plywood-equivalent block), or a cylinder.
#[derive(Clone, Copy, Debug)]
pub enum Body {
    /// Footprint `[-rear, front] x [-side, side]` around the centre of
    /// mass's ground point (payload frame), centre of mass at `height`.
    Block {
        rear: f64,
        front: f64,
        side: f64,
        height: f64,
    },
    /// A solid cylinder standing on its base.
    Cylinder { radius: f64, height: f64 },
}

pub fn to_glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

pub fn to_rotation(r: &Matrix3<f64>) -> Rotation {
    let m = Matrix::from_cols(
        Vector::new(r[(0, 0)] as f32, r[(1, 0)] as f32, r[(2, 0)] as f32),
        Vector::new(r[(0, 1)] as f32, r[(1, 1)] as f32, r[(2, 1)] as f32),
        Vector::new(r[(0, 2)] as f32, r[(1, 2)] as f32, r[(2, 2)] as f32),
    );
    Rotation::from_mat3(&m).normalize()
}

/// Carry `body` (friction `mu`) on a kinematic tray whose pose at path time
/// `t` is `pose(t)`, for `duration` s of path time. The body starts at rest
/// on the tray in the payload frame `in_tray` (the tray frame's origin on
/// the surface).
pub fn carry(
    body: Body,
    mu: f64,
    in_tray: &Matrix3<f64>,
    duration: f64,
    pose: impl Fn(f64) -> (Vector3<f64>, Matrix3<f64>),
) -> (Outcome, f64, f64) {
    carry_with_jump(body, mu, in_tray, duration, pose, None, true)
}

/// [`carry`], and at path time `jump.0` the tray and the object on it
/// moved together by the rigid motion `x -> R x + p` (`jump.1 = (p, R)`,
/// base frame): a bump of the arm, which the engine must not see as a
/// teleport of the tray alone. With `stop_early` false the whole motion is
/// carried and the largest turn and slip measured over it.
pub fn carry_with_jump(
    body: Body,
    mu: f64,
    in_tray: &Matrix3<f64>,
    duration: f64,
    pose: impl Fn(f64) -> (Vector3<f64>, Matrix3<f64>),
    jump: Option<(f64, waiter::simulate::RigidMotion)>,
    stop_early: bool,
) -> (Outcome, f64, f64) {
    let mut world = world(5e-4);
    let dt = world.integration_parameters.dt as f64;
    let (p0, r0) = pose(0.0);
    let tray = kinematic_tray(&mut world, (p0, r0), 0.3, mu, None);
    // the payload frame in the world at the start
    let frame = r0 * in_tray;
    let (collider, centre) = collider(body, None);
    let (object, _) = world.insert(
        RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(
                to_glam(&(p0 + frame * centre)),
                to_rotation(&frame),
            ))
            .can_sleep(false),
        collider.friction(mu as f32).restitution(0.0),
    );
    let base = -to_glam(&centre);
    let relative = |world: &PhysicsWorld| relative(world, tray, object);
    let steps = ((SETTLE + duration + AFTER) / dt).ceil() as usize;
    let mut start = None;
    let (mut largest_turn, mut largest_slip) = (0.0f64, 0.0f64);
    let mut jumped = false;
    let mut outcome = None;
    for k in 0..steps {
        let time = (k + 1) as f64 * dt;
        if let Some((at, (shift, turn))) = jump.filter(|(at, _)| !jumped && time - SETTLE >= *at) {
            let _ = at;
            jumped = true;
            let q = to_rotation(&turn);
            let move_body = |b: &mut RigidBody| {
                let t = b.translation();
                let moved = turn * Vector3::new(t.x as f64, t.y as f64, t.z as f64) + shift;
                let rotation = (q * *b.rotation()).normalize();
                let (v, w) = (b.linvel(), b.angvel());
                b.set_position(Pose::from_parts(to_glam(&moved), rotation), true);
                b.set_linvel(q * v, true);
                b.set_angvel(q * w, true);
            };
            move_body(&mut world.bodies[tray]);
            move_body(&mut world.bodies[object]);
        }
        if !step_tray(
            &mut world,
            tray,
            pose((time - SETTLE).clamp(0.0, duration)),
            time,
        ) {
            continue;
        }
        let (rotation, offset) = relative(&world);
        let (rotation0, offset0) = *start.get_or_insert((rotation, offset));
        let turned = (rotation0.inverse() * rotation).to_scaled_axis().length() as f64;
        largest_turn = largest_turn.max(turned);
        if turned > TIPPED {
            if stop_early {
                return (Outcome::Tips, largest_turn, largest_slip);
            }
            outcome = outcome.or(Some(Outcome::Tips));
        }
        // the slip of the object's base centre (not of its centre, which
        // moves as it rocks)
        let slip = (offset - offset0) + (rotation * base - rotation0 * base);
        let slip = (slip.x as f64).hypot(slip.y as f64);
        largest_slip = largest_slip.max(slip);
        if slip > SLID {
            if stop_early {
                return (Outcome::Slides, largest_turn, largest_slip);
            }
            outcome = outcome.or(Some(Outcome::Slides));
        }
    }
    (
        outcome.unwrap_or(Outcome::Stays),
        largest_turn,
        largest_slip,
    )
}

/// The plywood block as the balance condition sees it: the support levers
/// along +-x and +-y from its region, its centre of mass height.
pub fn plywood_equivalent() -> Body {
    let balance = payload("plywood-block")
        .balance(&LimitSettings::default())
        .unwrap();
    let h = balance.mass_distribution().unwrap().centre_of_mass[2];
    let lever = |u: [f64; 2]| balance.region().reach(u).unwrap().critical * h / GRAVITY;
    Body::Block {
        rear: lever([1.0, 0.0]),
        front: lever([-1.0, 0.0]),
        side: lever([0.0, 1.0]),
        height: h,
    }
}

/// The plywood-equivalent block (its support levers and centre-of-mass
/// height from the payload's balance condition) scaled by `k`: the same
/// static tipping limits. On a level tray rapier resolves the contacts of
/// the 3x block (21 mm long) but not those of the 1x one (7 mm): that one
/// falls over even on the planned default move, which the balance
/// condition and the rocking model find safe (usage 0.70, no rocking). A
/// tilting tray turns about the 1x block's centre of mass: it is carried
/// at 1x.
pub fn scaled(k: f64) -> Body {
    match plywood_equivalent() {
        Body::Block {
            rear,
            front,
            side,
            height,
        } => Body::Block {
            rear: rear * k,
            front: front * k,
            side: side * k,
            height: height * k,
        },
        other => other,
    }
}

/// [`carry_set`]'s time step (s): 0.1 ms.
pub const SET_STEP: f64 = 1e-4;
/// [`carry_set`]'s contact stiffness, as the natural frequency of rapier's
/// soft contact (Hz; its default is 30): at 30 Hz a standing object sinks
/// and leans by up to 1 mrad at rest, as much as a brief overload rocks it
/// at 1.1x. From 500 to 5,000 Hz the set's verdicts are the same and an
/// object at rest turns below 20 urad.
pub const SET_CONTACT_HZ: f32 = 1000.0;
/// [`carry_set`] moves its world back by the tray's position once the tray
/// is this far (m) from the origin.
const RECENTRE: f32 = 0.01;
/// A brief overload (a plan played faster, above its limits for a few
/// milliseconds) rocks an object without tipping it over: it counts as
/// rocked past this turn relative to the tray (rad), 10x what it turns at
/// rest under [`carry_set`]'s contacts (under 20 urad). (The flute on its
/// tilting plan played faster turns 6 urad at 1.0 of its limit, 76 at
/// 1.04, 314 at 1.08 and 1-4 mrad from 1.1 until it tips: an erratic
/// response, which 1 mrad would have cut at 1.12.)
pub const ROCKED: f64 = 2e-4;
/// ... and as slipped past this slip (m), 5x the largest slip of a lone
/// object under a brief load it holds (under 40 um; a stack's lower object
/// carrying the upper slips up to 0.1 mm on a held load at 0.9).
pub const SLIPPED: f64 = 2e-4;

/// One object of a set carried by [`carry_set`].
#[derive(Clone, Copy, Debug)]
pub struct Placed {
    /// Its shape.
    pub body: Body,
    /// Its mass (kg).
    pub mass: f64,
    /// Its friction coefficient (a contact combines the two colliders'
    /// by [`carry_set`]'s rule: the tray's is 10 under `Min`, 0 under
    /// `Max`, so that an object on the tray has its own).
    pub mu: f64,
    /// Its frame in the tray frame: the centre of its base (m) ...
    pub at: Vector3<f64>,
    /// ... and its heading (rad).
    pub heading: f64,
}

/// `object`'s rotation and offset in the frame of `tray`.
fn relative(
    world: &PhysicsWorld,
    tray: RigidBodyHandle,
    object: RigidBodyHandle,
) -> (Rotation, Vector) {
    let t = &world.bodies[tray];
    let o = &world.bodies[object];
    let rotation = t.rotation().inverse() * *o.rotation();
    let offset = t.rotation().inverse() * (o.translation() - t.translation());
    (rotation, offset)
}

/// Move the kinematic `tray` to `pose` and step the world; `false` while
/// the contact is settling (before [`SETTLE`]).
fn step_tray(
    world: &mut PhysicsWorld,
    tray: RigidBodyHandle,
    pose: (Vector3<f64>, Matrix3<f64>),
    time: f64,
) -> bool {
    world.bodies[tray]
        .set_next_kinematic_position(Pose::from_parts(to_glam(&pose.0), to_rotation(&pose.1)));
    world.step();
    time >= SETTLE
}

/// A world with gravity along `-z` at rapier's [`LENGTH_UNIT`], stepping
/// at `dt` (s).
fn world(dt: f64) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -GRAVITY as f32);
    world.integration_parameters.dt = dt as f32;
    world.integration_parameters.length_unit = LENGTH_UNIT;
    world
}

/// The kinematic tray at `pose`: a slab of half-width `half` (m) with its
/// top at the tray frame's origin, friction `mu` (combined by `rule`).
fn kinematic_tray(
    world: &mut PhysicsWorld,
    pose: (Vector3<f64>, Matrix3<f64>),
    half: f32,
    mu: f64,
    rule: Option<CoefficientCombineRule>,
) -> RigidBodyHandle {
    let collider = ColliderBuilder::cuboid(half, half, 0.01)
        .translation(Vector::new(0.0, 0.0, -0.01))
        .friction(mu as f32)
        .restitution(0.0);
    let collider = match rule {
        Some(rule) => collider.friction_combine_rule(rule),
        None => collider,
    };
    world
        .insert(
            RigidBodyBuilder::kinematic_position_based()
                .pose(Pose::from_parts(to_glam(&pose.0), to_rotation(&pose.1))),
            collider,
        )
        .0
}

/// The collider of `body` of `mass` (kg; `None`: a block of 0.1 kg, a
/// cylinder of density 500 kg/m^3), and the offset of its centre of mass
/// from the body's base centre.
fn collider(body: Body, mass: Option<f64>) -> (ColliderBuilder, Vector3<f64>) {
    match body {
        Body::Block {
            rear,
            front,
            side,
            height,
        } => {
            let mass = mass.unwrap_or(0.1f32 as f64);
            let (lx, ly, lz) = (rear + front, 2.0 * side, 2.0 * height);
            let centre_x = 0.5 * (front - rear);
            let inertia = Vector::new(
                (mass * (ly * ly + lz * lz) / 12.0) as f32,
                (mass * (lx * lx + lz * lz) / 12.0) as f32,
                (mass * (lx * lx + ly * ly) / 12.0) as f32,
            );
            (
                ColliderBuilder::cuboid((0.5 * lx) as f32, (0.5 * ly) as f32, (0.5 * lz) as f32)
                    .mass_properties(MassProperties::new(
                        Vector::new(-centre_x as f32, 0.0, 0.0),
                        mass as f32,
                        inertia,
                    )),
                Vector3::new(centre_x, 0.0, height),
            )
        }
        Body::Cylinder { radius, height } => {
            let volume = std::f64::consts::PI * radius * radius * height;
            (
                // rapier's cylinders stand along their y axis: turned to z
                ColliderBuilder::cylinder((0.5 * height) as f32, radius as f32)
                    .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0))
                    .density(mass.map_or(500.0, |m| (m / volume) as f32)),
                Vector3::new(0.0, 0.0, 0.5 * height),
            )
        }
    }
}

/// Carry every object of `set` at once on a kinematic tray whose pose at
/// path time `t` is `pose(t)` (an object may stand on another: place it on
/// that one's top), for `duration` s of path time; each object's outcome
/// relative to the tray (turn past [`TIPPED`], slip past [`SLID`]), with
/// its largest turn and slip. `rule` combines two colliders' friction
/// coefficients (`Min`: a cup of 0.3 on a saucer of 0.5; `Max`: a cup of 1
/// on a saucer of 0.5).
pub fn carry_set(
    set: &[Placed],
    rule: CoefficientCombineRule,
    duration: f64,
    pose: impl Fn(f64) -> (Vector3<f64>, Matrix3<f64>),
) -> Vec<(Outcome, f64, f64)> {
    // 0.1 ms: with rapier's default contacts, at 0.5 ms a flute 1.6 cm off
    // the axis a tilting tray turns about rocked off at 0.85 of its static
    // limit, where at 0.2 and 0.1 ms it stayed
    let mut world = world(SET_STEP);
    // rapier keeps a contact's points while the pair moves less than 0.5 mm
    // (at the 1 cm length unit): on a tilting tray those stale points rock a
    // slender object off from 0.88 of its static limit (the flute, in a
    // plan played faster), where with fresh ones it stays to 1.05 and tips
    // from 1.2
    world.integration_parameters.contact_recycling = false;
    // rapier caps a body's speed at 400 length units per second (4 m/s at
    // 1 cm): a tray faster than that would leave its objects behind
    world.integration_parameters.normalized_max_linear_velocity = 1e5;
    world
        .integration_parameters
        .contact_softness
        .natural_frequency = SET_CONTACT_HZ;
    world
        .integration_parameters
        .static_contact_softness
        .natural_frequency = SET_CONTACT_HZ;
    let dt = world.integration_parameters.dt as f64;
    // the world's origin follows the tray (see the loop): rapier integrates
    // in f32, whose rounding of every step's displacement drifted objects on
    // a tray 2 m from the origin by 4 mm in 3 s
    let mut origin = pose(0.0).0;
    let (_, r0) = pose(0.0);
    let p0 = Vector3::zeros();
    let tray_mu = if rule == CoefficientCombineRule::Max {
        0.0
    } else {
        10.0
    };
    let tray = kinematic_tray(&mut world, (p0, r0), 0.5, tray_mu, Some(rule));
    let mut objects = Vec::with_capacity(set.len());
    for o in set {
        let (collider, centre) = collider(o.body, Some(o.mass));
        let frame = r0
            * Matrix3::from(nalgebra::Rotation3::from_axis_angle(
                &Vector3::z_axis(),
                o.heading,
            ));
        let (handle, _) = world.insert(
            RigidBodyBuilder::dynamic()
                .pose(Pose::from_parts(
                    to_glam(&(p0 + r0 * o.at + frame * centre)),
                    to_rotation(&frame),
                ))
                .can_sleep(false),
            collider
                .friction(o.mu as f32)
                .friction_combine_rule(rule)
                .restitution(0.0),
        );
        objects.push((handle, -to_glam(&centre)));
    }
    let relative = |world: &PhysicsWorld, object| relative(world, tray, object);
    let steps = ((SETTLE + duration + AFTER) / dt).ceil() as usize;
    let mut start = vec![None; set.len()];
    let mut results = vec![(Outcome::Stays, 0.0f64, 0.0f64); set.len()];
    for k in 0..steps {
        let time = (k + 1) as f64 * dt;
        let (p, r) = pose((time - SETTLE).clamp(0.0, duration));
        let settled = step_tray(&mut world, tray, (p - origin, r), time);
        // the world moved back by the tray's position (a translation of
        // everything: the same physics), to keep every body near the origin
        let shift = world.bodies[tray].translation();
        if shift.length() > RECENTRE {
            for (_, body) in world.bodies.iter_mut() {
                let moved = body.translation() - shift;
                let rotation = *body.rotation();
                body.set_position(Pose::from_parts(moved, rotation), false);
            }
            origin += Vector3::new(shift.x as f64, shift.y as f64, shift.z as f64);
        }
        if !settled {
            continue;
        }
        for (i, (handle, base)) in objects.iter().enumerate() {
            let (rotation, offset) = relative(&world, *handle);
            let (rotation0, offset0): (Rotation, Vector) =
                *start[i].get_or_insert((rotation, offset));
            let turned = (rotation0.inverse() * rotation).to_scaled_axis().length() as f64;
            let slip = (offset - offset0) + (rotation * *base - rotation0 * *base);
            let slip = (slip.x as f64).hypot(slip.y as f64);
            let result = &mut results[i];
            result.1 = result.1.max(turned);
            result.2 = result.2.max(slip);
            if result.0 == Outcome::Stays {
                if turned > TIPPED {
                    result.0 = Outcome::Tips;
                } else if slip > SLID {
                    result.0 = Outcome::Slides;
                }
            }
        }
    }
    results
}
