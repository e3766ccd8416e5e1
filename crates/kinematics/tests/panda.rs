//! The Panda model: the reference pose, the k crate, finite differences.

mod common;

use common::Rng;
use nalgebra::{Matrix6xX, Vector3};
use waiter_kinematics::{orientation_error, panda, Chain, READY};

const PANDA_URDF_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/panda/panda.urdf");

#[test]
fn ready_pose_flange_and_level_tray() {
    let flange = panda::flange_chain().unwrap();
    let pose = flange.tip_pose(&READY).unwrap();
    let p = pose.translation.vector;
    assert!((p - Vector3::new(0.307, 0.0, 0.590)).norm() < 1e-3, "{p}");
    let tray = panda::tray_chain().unwrap();
    let frame = tray.tip_frame(&READY).unwrap();
    // 0.05 m below the flange, z up, x along the base x axis.
    assert!((frame.translation - (p - Vector3::new(0.0, 0.0, 0.05))).norm() < 1e-15);
    assert!((frame.rotation - nalgebra::Matrix3::identity()).norm() < 1e-15);
    assert_eq!(tray.dof(), 7);
    assert_eq!(
        tray.joints()
            .iter()
            .map(|j| j.name.as_str())
            .collect::<Vec<_>>(),
        panda::JOINT_NAMES
    );
    assert_eq!(tray.joints()[3].limits.upper, -0.0698);
    assert_eq!(tray.joints()[5].limits.velocity, 2.61);
    assert_eq!(tray.joints()[1].limits.acceleration, 7.5);
    assert_eq!(tray.joints()[6].limits.jerk, 10000.0);
}

#[test]
fn forward_kinematics_agrees_with_the_k_crate() {
    let tray = panda::tray_chain().unwrap();
    let k_chain = k::Chain::<f64>::from_urdf_file(PANDA_URDF_PATH).unwrap();
    let k_arm = k::SerialChain::from_end(k_chain.find("panda_tray_joint").unwrap());
    assert_eq!(k_arm.dof(), 7);
    let mut rng = Rng(1);
    let mut worst_position = 0.0f64;
    let mut worst_rotation = 0.0f64;
    for _ in 0..1000 {
        let q = rng.configuration(&tray, 0.0);
        k_arm.set_joint_positions(&q).unwrap();
        let theirs = k_arm.end_transform();
        let ours = tray.tip_pose(&q).unwrap();
        let t = theirs.translation.vector;
        let dp = (0..3)
            .map(|i| (ours.translation.vector[i] - t[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        worst_position = worst_position.max(dp);
        let qt = theirs.rotation.coords;
        let qo = ours.rotation.coords;
        let dot: f64 = (0..4).map(|i| qo[i] * qt[i]).sum();
        worst_rotation = worst_rotation.max(2.0 * dot.abs().min(1.0).acos());
    }
    assert!(worst_position < 1e-12, "position {worst_position}");
    assert!(worst_rotation < 1e-7, "rotation {worst_rotation}");
}

#[test]
fn jacobian_matches_central_differences_of_fk() {
    let tray = panda::tray_chain().unwrap();
    let mut rng = Rng(2);
    let mut j = Matrix6xX::zeros(7);
    let h = 1e-6;
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        let q = rng.configuration(&tray, 0.0);
        let tip = tray.jacobian_into(&q, &mut j).unwrap();
        assert_eq!(tip, tray.tip_frame(&q).unwrap());
        for i in 0..7 {
            let (mut plus, mut minus) = (q.clone(), q.clone());
            plus[i] += h;
            minus[i] -= h;
            let fp = tray.tip_frame(&plus).unwrap();
            let fm = tray.tip_frame(&minus).unwrap();
            let linear = (fp.translation - fm.translation) / (2.0 * h);
            let angular = orientation_error(&fp.rotation, &fm.rotation) / (2.0 * h);
            for r in 0..3 {
                worst = worst.max((j[(r, i)] - linear[r]).abs());
                worst = worst.max((j[(r + 3, i)] - angular[r]).abs());
            }
        }
    }
    assert!(worst < 1e-7, "worst {worst}");
}

#[test]
fn link_frames_end_at_the_tip() {
    let tray = panda::tray_chain().unwrap();
    let names: Vec<&str> = tray.link_names().collect();
    assert_eq!(names.first(), Some(&"panda_link1"));
    assert_eq!(names.last(), Some(&"tray"));
    assert_eq!(names.len(), 9);
    let mut frames = vec![nalgebra::Isometry3::identity(); tray.link_count()];
    let q = [0.1, -0.5, 0.2, -2.0, 0.3, 1.8, 0.4];
    tray.link_frames_into(&q, &mut frames).unwrap();
    let tip = tray.tip_pose(&q).unwrap();
    assert!((frames[8].translation.vector - tip.translation.vector).norm() < 1e-15);
    let flange = panda::flange_chain().unwrap().tip_pose(&q).unwrap();
    assert!((frames[7].translation.vector - flange.translation.vector).norm() < 1e-15);
    // Link 1 sits 0.333 m up the base z axis, turned by q1.
    assert!((frames[0].translation.vector - Vector3::new(0.0, 0.0, 0.333)).norm() < 1e-15);
    assert!((frames[0].rotation.angle() - 0.1).abs() < 1e-12);
    let mut short = vec![nalgebra::Isometry3::identity(); 3];
    assert!(tray.link_frames_into(&q, &mut short).is_err());
}

/// A made-up arm with every supported joint type and odd axes, against `k`
/// and finite differences.
const ODD_ARM: &str = r#"<robot name="odd">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="d"/><link name="tool"/>
  <link name="side"/>
  <joint name="slide" type="prismatic">
    <origin xyz="0.1 0 0.2" rpy="0.1 0.2 0.3"/><parent link="base"/><child link="a"/>
    <axis xyz="1 1 0"/><limit lower="-0.5" upper="0.5" effort="1" velocity="1"/>
  </joint>
  <joint name="spin" type="continuous">
    <origin xyz="0 0.3 0" rpy="0 1.2 0"/><parent link="a"/><child link="b"/>
    <axis xyz="0 1 2"/><limit effort="1" velocity="3"/>
  </joint>
  <joint name="weld" type="fixed">
    <origin xyz="0.05 0.05 0.05" rpy="0.3 -0.2 0.1"/><parent link="b"/><child link="c"/>
  </joint>
  <joint name="hinge" type="revolute">
    <origin xyz="0.2 0 0.1" rpy="-0.4 0 0.7"/><parent link="c"/><child link="d"/>
    <axis xyz="-1 0.5 0.2"/><limit lower="-2" upper="2" effort="1" velocity="2"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <origin xyz="0 0 0.15" rpy="0 0 0"/><parent link="d"/><child link="tool"/>
  </joint>
  <joint name="side_joint" type="fixed">
    <origin xyz="1 0 0"/><parent link="a"/><child link="side"/>
  </joint>
</robot>"#;

#[test]
fn every_joint_type_and_axis_against_k_and_differences() {
    let arm = Chain::from_urdf_str(ODD_ARM, "base", "tool").unwrap();
    assert_eq!(arm.dof(), 3);
    assert!(arm.joints()[1].limits.upper.is_infinite());
    let dir = std::env::temp_dir().join(format!("waiter-odd-{}.urdf", std::process::id()));
    std::fs::write(&dir, ODD_ARM).unwrap();
    let k_chain = k::Chain::<f64>::from_urdf_file(&dir).unwrap();
    std::fs::remove_file(&dir).unwrap();
    let k_arm = k::SerialChain::from_end(k_chain.find("tool_joint").unwrap());
    let mut rng = Rng(3);
    let mut j = Matrix6xX::zeros(3);
    for _ in 0..200 {
        let q = vec![
            rng.uniform(-0.5, 0.5),
            rng.uniform(-6.0, 6.0),
            rng.uniform(-2.0, 2.0),
        ];
        k_arm.set_joint_positions(&q).unwrap();
        let theirs = k_arm.end_transform().translation.vector;
        let ours = arm.tip_pose(&q).unwrap().translation.vector;
        for i in 0..3 {
            assert!((ours[i] - theirs[i]).abs() < 1e-12);
        }
        arm.jacobian_into(&q, &mut j).unwrap();
        for i in 0..3 {
            let h = 1e-6;
            let (mut p, mut m) = (q.clone(), q.clone());
            p[i] += h;
            m[i] -= h;
            let fp = arm.tip_frame(&p).unwrap();
            let fm = arm.tip_frame(&m).unwrap();
            let lin = (fp.translation - fm.translation) / (2.0 * h);
            let ang = orientation_error(&fp.rotation, &fm.rotation) / (2.0 * h);
            for r in 0..3 {
                assert!((j[(r, i)] - lin[r]).abs() < 1e-7);
                assert!((j[(r + 3, i)] - ang[r]).abs() < 1e-7);
            }
        }
    }
    // The prismatic column has no angular part.
    assert_eq!(j.fixed_view::<3, 1>(3, 0).norm(), 0.0);
}

/// The velocity product `dJ/dt dq` against central differences of `J dq`
/// along `dq`, on the Panda and on the odd arm (a slide first, odd axes),
/// at seeded random configurations and velocities.
#[test]
fn velocity_product_against_differences() {
    use waiter_kinematics::{ResolvedRate, ResolvedRateSettings};
    let panda = waiter_kinematics::panda::tray_chain().unwrap();
    let odd = Chain::from_urdf_str(ODD_ARM, "base", "tool").unwrap();
    let mut seed = 0x5eed_u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for chain in [&panda, &odd] {
        let n = chain.dof();
        for _ in 0..50 {
            let q: Vec<f64> = chain
                .joints()
                .iter()
                .map(|j| {
                    let (lo, hi) = (j.limits.lower.max(-2.0), j.limits.upper.min(2.0));
                    lo + (hi - lo) * 0.5 * (next() + 1.0)
                })
                .collect();
            let dq: Vec<f64> = (0..n).map(|_| 2.0 * next()).collect();
            let mut rate = ResolvedRate::new(chain, ResolvedRateSettings::default()).unwrap();
            let damped = rate.linearize(chain, &q).unwrap().damping > 0.0;
            let product = rate.velocity_product(&dq).unwrap();
            let h = 1e-6;
            let twist_at = |sign: f64| {
                let shifted: Vec<f64> = q.iter().zip(&dq).map(|(q, v)| q + sign * h * v).collect();
                let mut r = ResolvedRate::new(chain, ResolvedRateSettings::default()).unwrap();
                r.linearize(chain, &shifted).unwrap();
                r.twist(&dq).unwrap()
            };
            let numeric = (twist_at(1.0) - twist_at(-1.0)) / (2.0 * h);
            assert!(
                (product - numeric).norm() < 1e-6 * (1.0 + numeric.norm()),
                "{} at {q:?}: {product} against {numeric}",
                chain.tip()
            );
            // the pseudo-inverse reproduces a twist the arm can make
            let twist = rate.twist(&dq).unwrap();
            let mut back = vec![0.0; n];
            rate.pseudo_inverse(&twist, &mut back).unwrap();
            if n >= 6 && !damped {
                assert!((rate.twist(&back).unwrap() - twist).norm() < 1e-9 * (1.0 + twist.norm()));
            }
            // the pseudo-inverse as a matrix gives the same joint velocities
            // (damped or not, weighted or not)
            let weighted = ResolvedRate::with_scales(
                chain,
                ResolvedRateSettings::default(),
                &(0..n).map(|i| 0.5 + 0.25 * i as f64).collect::<Vec<_>>(),
            )
            .unwrap();
            for mut r in [rate.clone(), weighted] {
                r.linearize(chain, &q).unwrap();
                let mut matrix = vec![0.0; n * 6];
                r.pseudo_inverse_matrix(&mut matrix).unwrap();
                r.pseudo_inverse(&twist, &mut back).unwrap();
                for (i, b) in back.iter().enumerate() {
                    let row: f64 = (0..6).map(|a| matrix[i * 6 + a] * twist[a]).sum();
                    assert!(
                        (row - b).abs() < 1e-9 * (1.0 + b.abs()),
                        "joint {i}: {row} {b}"
                    );
                }
                assert!(r.pseudo_inverse_matrix(&mut matrix[1..]).is_err());
            }
        }
    }
}
