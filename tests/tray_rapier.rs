//! Issue 26 against rapier3d, on a level tray speeding up at 0.9x and 1.1x
//! of the model's limits: an uncertain payload's robust limit (the box
//! whose centre of mass may sit anywhere in `c +- [dx, dy, dz]`, carried at
//! its worst vertex: it stays, then tips; the nominal box stays at 1.1x),
//! and every object of the shipped tray at the limit the tray judges it by
//! (each stays at 0.9x and tips or slides at 1.1x).

mod common;

use common::rapier::{carry, scaled, Body, Outcome, GRAVITY};
use nalgebra::{Matrix3, Vector3};
use waiter_stability::{LimitSettings, Payload, Uncertainty};

/// A level tray along +x: the acceleration `a` ramped up smoothly over
/// 0.1 s and held to 0.5 s, then ramped to a gentle braking (0.3 a, far
/// within the front edge's limit) until the tray is at rest; position (m)
/// and orientation at time `t`, integrated at 0.1 ms.
fn speeding_up(a: f64) -> impl Fn(f64) -> (Vector3<f64>, Matrix3<f64>) {
    let step = 1e-4;
    let smooth = |u: f64| {
        let u = u.clamp(0.0, 1.0);
        u * u * (3.0 - 2.0 * u)
    };
    let (mut x, mut v) = (0.0, 0.0);
    let mut positions = vec![0.0];
    for k in 0..30_000 {
        let t = k as f64 * step;
        let acceleration = if t < 0.5 {
            a * smooth(t / 0.1)
        } else if v > 0.0 {
            a - 1.3 * a * smooth((t - 0.5) / 0.1)
        } else {
            0.0
        };
        v = (v + acceleration * step).max(0.0);
        x += v * step;
        positions.push(x);
    }
    move |t: f64| {
        let k = ((t / step) as usize).min(positions.len() - 1);
        (Vector3::new(positions[k], 0.0, 0.0), Matrix3::identity())
    }
}

#[test]
fn rapier_tips_the_worst_vertex_where_the_robust_limit_says() {
    let (b, w, h) = (0.05, 0.03, 0.1);
    let (dx, dz) = (0.01, 0.02);
    let boxed = Payload::from_json(&format!(
        r#"{{"name": "box", "parts": [{{"box": {{"size": [{}, {}, {}]}}, "mass": 1.0, "position": [0, 0, {h}]}}]}}"#,
        2.0 * b,
        2.0 * w,
        2.0 * h
    ))
    .unwrap();
    let uncertain = boxed
        .with_uncertainty(Uncertainty {
            com: [dx, 0.0, dz],
            ..Uncertainty::default()
        })
        .unwrap();
    let exact = LimitSettings {
        margin: 1.0,
        gravity: GRAVITY,
        ..LimitSettings::default()
    };
    let robust = uncertain
        .limits([1.0, 0.0], &exact)
        .unwrap()
        .limits
        .speed_up;
    assert!((robust - GRAVITY * (b - dx) / (h + dz)).abs() < 1e-9);
    // speeding up along +x tips the box backward, about its rear edge: the
    // worst centre of mass sits dx towards it and dz higher
    let worst = Body::Block {
        rear: b - dx,
        front: b + dx,
        side: w,
        height: h + dz,
    };
    let nominal = Body::Block {
        rear: b,
        front: b,
        side: w,
        height: h,
    };
    let run = |body: Body, share: f64| {
        carry(
            body,
            1.5,
            &Matrix3::identity(),
            2.5,
            speeding_up(share * robust),
        )
        .0
    };
    assert_eq!(run(worst, 0.9), Outcome::Stays);
    assert_eq!(run(worst, 1.1), Outcome::Tips);
    assert_eq!(run(nominal, 1.1), Outcome::Stays);
}

#[test]
fn rapier_agrees_with_every_object_of_the_shipped_tray() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/robots/trays/two-glasses-and-block.json"
    );
    let tray = waiter::tray::Tray::load(std::path::Path::new(path)).unwrap();
    let exact = LimitSettings {
        margin: 1.0,
        gravity: GRAVITY,
        ..LimitSettings::default()
    };
    // along the tray's x: each object at its own static limit there
    let report = tray.limits([1.0, 0.0], &exact).unwrap();
    for (object, judged) in tray.objects.iter().zip(&report.objects) {
        let limit = judged.report.limits.speed_up;
        let mu = object.payload.friction().unwrap_or(1.5);
        let body = match object.payload.geometry().map(|g| g.parts()[0].shape) {
            // the plywood block as its balance condition sees it, at 3x
            // (rapier resolves a 21 mm footprint, not a 7 mm one; the same
            // static limits)
            _ if object.name == "block" => scaled(3.0),
            Some(waiter_stability::Shape::Cylinder { radius, height }) => {
                Body::Cylinder { radius, height }
            }
            other => panic!("{}: {other:?}", object.name),
        };
        let run = |share: f64| {
            carry(
                body,
                mu,
                &Matrix3::identity(),
                2.5,
                speeding_up(share * limit),
            )
            .0
        };
        assert_eq!(run(0.9), Outcome::Stays, "{} at 0.9x {limit}", object.name);
        assert_ne!(run(1.1), Outcome::Stays, "{} at 1.1x {limit}", object.name);
    }
}
