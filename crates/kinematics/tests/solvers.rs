//! Inverse kinematics round trips and the resolved-rate step.

mod common;

use common::Rng;
use nalgebra::{Isometry3, Matrix6xX, Vector6};
use waiter_kinematics::{
    manipulability, panda, IkSettings, InverseKinematics, KinematicsError, ResolvedRate,
    ResolvedRateSettings, READY,
};

#[test]
fn ik_round_trips_from_nearby_seeds() {
    let tray = panda::tray_chain().unwrap();
    let mut ik = InverseKinematics::new(&tray, IkSettings::default()).unwrap();
    let mut rng = Rng(11);
    let (mut converged, mut total_iterations) = (0, 0);
    let mut q = [0.0; 7];
    let trials = 1000;
    for _ in 0..trials {
        let truth = rng.configuration(&tray, 0.0);
        let target = tray.tip_pose(&truth).unwrap();
        let seed: Vec<f64> = truth.iter().map(|v| v + rng.uniform(-0.3, 0.3)).collect();
        match ik.solve(&tray, &target, &seed, &mut q) {
            Ok(report) => {
                assert!(report.position_error <= 1e-9 && report.orientation_error <= 1e-9);
                assert!(tray.within_limits(&q));
                // The residual is what it says.
                let reached = tray.tip_pose(&q).unwrap();
                assert!((reached.translation.vector - target.translation.vector).norm() <= 1e-9);
                assert!(reached.rotation.angle_to(&target.rotation) <= 1e-8);
                converged += 1;
                total_iterations += report.iterations;
            }
            Err(KinematicsError::NotConverged { .. }) => assert!(tray.within_limits(&q)),
            Err(other) => panic!("unexpected error {other}"),
        }
    }
    let rate = converged as f64 / trials as f64;
    println!(
        "IK: {converged}/{trials} converged, mean {} iterations",
        total_iterations / converged
    );
    assert!(rate >= 0.995, "converged {converged} of {trials}");
}

#[test]
fn ik_failures_are_typed() {
    let tray = panda::tray_chain().unwrap();
    let mut ik = InverseKinematics::new(&tray, IkSettings::default()).unwrap();
    let mut q = [0.0; 7];
    // Beyond the chain's reach (the sum of its offsets, 1.369 m): refused
    // before iterating.
    let far = Isometry3::translation(2.0, 0.0, 0.5);
    match ik.solve(&tray, &far, &READY, &mut q).unwrap_err() {
        KinematicsError::OutOfReach {
            distance, reach, ..
        } => {
            assert!((distance - 2.0f64.hypot(0.5)).abs() < 1e-12);
            assert!((reach - tray.reach()).abs() < 1e-15 && reach > 1.3 && reach < 1.4);
        }
        other => panic!("{other}"),
    }
    // Within that bound but past the shoulder: iterated, not converged.
    let beyond = Isometry3::translation(1.2, 0.0, 0.4);
    match ik.solve(&tray, &beyond, &READY, &mut q).unwrap_err() {
        KinematicsError::NotConverged { position_error, .. } => assert!(position_error > 0.1),
        other => panic!("{other}"),
    }
    assert!(tray.within_limits(&q));
    let nan = Isometry3::translation(f64::NAN, 0.0, 0.5);
    assert!(matches!(
        ik.solve(&tray, &nan, &READY, &mut q),
        Err(KinematicsError::InvalidInput { what: "target", .. })
    ));
    assert!(matches!(
        ik.solve(&tray, &far, &READY[..6], &mut q),
        Err(KinematicsError::Dimension { what: "seed", .. })
    ));
    let bad = IkSettings {
        position_tolerance: -1.0,
        ..Default::default()
    };
    assert!(matches!(
        InverseKinematics::new(&tray, bad),
        Err(KinematicsError::InvalidSetting {
            field: "position_tolerance",
            ..
        })
    ));
}

#[test]
fn resolved_rate_reproduces_the_twist_and_the_null_space_does_not_change_it() {
    let tray = panda::tray_chain().unwrap();
    let mut plain = ResolvedRate::new(
        &tray,
        ResolvedRateSettings {
            posture_gain: 0.0,
            ..Default::default()
        },
    )
    .unwrap();
    let mut posture = ResolvedRate::new(&tray, ResolvedRateSettings::default()).unwrap();
    let rest = READY;
    let mut rng = Rng(21);
    let mut j = Matrix6xX::zeros(7);
    let (mut dq0, mut dq1) = ([0.0; 7], [0.0; 7]);
    let mut checked = 0;
    let mut min_w = f64::INFINITY;
    for _ in 0..1000 {
        let q = rng.configuration(&tray, 0.05);
        let twist = Vector6::from_fn(|_, _| rng.uniform(-0.5, 0.5));
        let r0 = plain.step(&tray, &q, &twist, &rest, &mut dq0).unwrap();
        posture.step(&tray, &q, &twist, &rest, &mut dq1).unwrap();
        tray.jacobian_into(&q, &mut j).unwrap();
        let w = manipulability(&j);
        assert!((r0.manipulability - w).abs() <= 1e-9 * w.max(1e-3));
        min_w = min_w.min(w);
        if r0.damping > 0.0 {
            continue;
        }
        checked += 1;
        let scale = 1.0 + dq0.iter().chain(&dq1).map(|v| v.abs()).fold(0.0, f64::max);
        for dq in [&dq0, &dq1] {
            let achieved = &j * nalgebra::DVector::from_column_slice(dq);
            for r in 0..6 {
                assert!(
                    (achieved[r] - twist[r]).abs() <= 1e-9 * scale,
                    "{achieved} vs {twist}"
                );
            }
        }
        // The posture term moved the joints (unless already at rest).
        assert!(dq0.iter().zip(&dq1).any(|(a, b)| (a - b).abs() > 1e-6));
    }
    println!("resolved rate: {checked} of 1000 undamped, min manipulability {min_w:.2e}");
    assert!(checked >= 900, "{checked}");
}

#[test]
fn resolved_rate_damps_at_a_singularity() {
    let tray = panda::tray_chain().unwrap();
    let mut rate = ResolvedRate::new(&tray, ResolvedRateSettings::default()).unwrap();
    // Stretched straight up: joints 2, 4, 6 aligned (q4 at its upper limit -0.0698
    // is nearly straight); manipulability is tiny.
    let q = [0.0, 0.0, 0.0, -0.0698, 0.0, 0.0, 0.0];
    let twist = Vector6::new(0.0, 0.0, 0.1, 0.0, 0.0, 0.0);
    let mut dq = [0.0; 7];
    let report = rate.step(&tray, &q, &twist, &READY, &mut dq).unwrap();
    assert!(report.manipulability < 1e-3, "{}", report.manipulability);
    assert!(report.damping > 0.0);
    assert!(
        dq.iter().all(|v| v.is_finite() && v.abs() < 100.0),
        "{dq:?}"
    );
    assert!(matches!(
        rate.step(&tray, &q[..5], &twist, &READY, &mut dq),
        Err(KinematicsError::Dimension { what: "q", .. })
    ));
}

/// The joint-scaled resolution against an independent one: `S (J S)^+
/// twist` by nalgebra's SVD pseudo-inverse, `S = diag(s)`, over 500 random
/// configurations and twists (undamped ones): the same joint velocities,
/// the twist reproduced, and a weighted norm no larger than the
/// minimum-norm solution's.
#[test]
fn the_joint_scaled_resolution_is_the_weighted_minimum_norm() {
    let tray = panda::tray_chain().unwrap();
    let settings = ResolvedRateSettings {
        posture_gain: 0.0,
        ..Default::default()
    };
    let scales = [1.0, 0.6, 0.8, 1.0, 1.2, 1.6, 1.6];
    let mut weighted = ResolvedRate::with_scales(&tray, settings, &scales).unwrap();
    let mut plain = ResolvedRate::new(&tray, settings).unwrap();
    let mut rng = Rng(33);
    let mut j = Matrix6xX::zeros(7);
    let (mut dq, mut dq_plain) = ([0.0; 7], [0.0; 7]);
    let mut checked = 0;
    for _ in 0..500 {
        let q = rng.configuration(&tray, 0.05);
        let twist = Vector6::from_fn(|_, _| rng.uniform(-0.5, 0.5));
        let report = weighted.step(&tray, &q, &twist, &q, &mut dq).unwrap();
        let report_plain = plain.step(&tray, &q, &twist, &q, &mut dq_plain).unwrap();
        if report.damping > 0.0 || report_plain.damping > 0.0 {
            continue;
        }
        checked += 1;
        tray.jacobian_into(&q, &mut j).unwrap();
        let s = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&scales));
        let js = nalgebra::DMatrix::from_column_slice(6, 7, j.as_slice()) * &s;
        let pinv = js.clone().pseudo_inverse(1e-12).unwrap();
        let expected = &s * (pinv * nalgebra::DVector::from_column_slice(twist.as_slice()));
        let scale = 1.0 + expected.amax();
        for i in 0..7 {
            assert!(
                (dq[i] - expected[i]).abs() <= 1e-8 * scale,
                "{dq:?} against {expected}"
            );
        }
        let achieved = &j * nalgebra::DVector::from_column_slice(&dq);
        assert!((achieved - twist).amax() <= 1e-9 * scale);
        let norm = |v: &[f64; 7]| {
            v.iter()
                .zip(&scales)
                .map(|(d, s)| (d / s).powi(2))
                .sum::<f64>()
        };
        assert!(norm(&dq) <= norm(&dq_plain) * (1.0 + 1e-9));
    }
    assert!(checked >= 450, "{checked}");
    // bad scales are typed errors
    for bad in [
        [1.0; 6].as_slice(),
        &[1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0],
        &[f64::NAN; 7],
    ] {
        assert!(ResolvedRate::with_scales(&tray, settings, bad).is_err());
    }
}
