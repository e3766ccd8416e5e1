//! Malformed or unsupported URDF: typed errors naming the problem.

use waiter_kinematics::{panda, Chain, KinematicsError};

fn arm(joint_type: &str, origin: &str, axis: &str) -> String {
    format!(
        r#"<robot name="r"><link name="base"/><link name="a"/><link name="tip"/>
        <joint name="j1" type="{joint_type}"><origin {origin}/><parent link="base"/><child link="a"/>
          <axis xyz="{axis}"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <joint name="j2" type="fixed"><parent link="a"/><child link="tip"/></joint></robot>"#
    )
}

#[test]
fn typed_errors() {
    let ok = arm("revolute", r#"xyz="0 0 1""#, "0 0 1");
    assert_eq!(Chain::from_urdf_str(&ok, "base", "tip").unwrap().dof(), 1);
    assert!(matches!(
        Chain::from_urdf_str("<robot", "base", "tip"),
        Err(KinematicsError::Urdf { .. })
    ));
    assert!(matches!(
        Chain::from_urdf_str(&ok, "base", "hand").unwrap_err(),
        KinematicsError::MissingLink { ref name } if name == "hand"
    ));
    assert!(matches!(
        Chain::from_urdf_str(&ok, "tip", "base"),
        Err(KinematicsError::NoPath { .. })
    ));
    for kind in ["floating", "planar"] {
        let e =
            Chain::from_urdf_str(&arm(kind, r#"xyz="0 0 1""#, "0 0 1"), "base", "tip").unwrap_err();
        assert!(
            matches!(e, KinematicsError::UnsupportedJoint { ref joint, .. } if joint == "j1"),
            "{e}"
        );
    }
    let e = Chain::from_urdf_str(&arm("revolute", r#"xyz="0 NaN 1""#, "0 0 1"), "base", "tip")
        .unwrap_err();
    assert!(
        matches!(
            e,
            KinematicsError::NonFinite {
                field: "origin xyz[1]",
                ..
            }
        ),
        "{e}"
    );
    let e = Chain::from_urdf_str(&arm("revolute", r#"xyz="0 0 1""#, "0 0 0"), "base", "tip")
        .unwrap_err();
    assert!(
        matches!(e, KinematicsError::ZeroAxis { ref joint } if joint == "j1"),
        "{e}"
    );
    let branching = r#"<robot name="r"><link name="base"/><link name="a"/><link name="b"/>
        <joint name="j1" type="fixed"><parent link="base"/><child link="a"/></joint>
        <joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#;
    assert!(matches!(
        Chain::from_urdf_str(branching, "base", "a"),
        Err(KinematicsError::BranchingPath { .. })
    ));
    // Inverted limits.
    let inverted = ok.replace(r#"lower="-1" upper="1""#, r#"lower="1" upper="-1""#);
    assert!(matches!(
        Chain::from_urdf_str(&inverted, "base", "tip"),
        Err(KinematicsError::InvalidLimit { .. })
    ));
    // FK input checks.
    let chain = Chain::from_urdf_str(&ok, "base", "tip").unwrap();
    assert!(matches!(
        chain.tip_pose(&[f64::INFINITY]),
        Err(KinematicsError::InvalidInput {
            what: "q",
            index: 0,
            ..
        })
    ));
    assert!(matches!(
        chain.tip_pose(&[0.0, 1.0]),
        Err(KinematicsError::Dimension { .. })
    ));
    // The limits side file.
    let flange = Chain::from_urdf_str(panda::URDF, panda::BASE, panda::FLANGE).unwrap();
    assert!(matches!(
        flange.with_limits_json(r#"{"joints": [{"name": "nope", "acceleration": 1, "jerk": 1}]}"#),
        Err(KinematicsError::LimitsFile { .. })
    ));
    assert!(matches!(
        flange.with_limits_json(r#"{"joints": []}"#),
        Err(KinematicsError::LimitsFile { ref message }) if message.contains("panda_joint1")
    ));
    assert!(matches!(
        flange.with_limits_json(
            &panda::LIMITS_JSON.replace("\"acceleration\": 15,", "\"acceleration\": -15,")
        ),
        Err(KinematicsError::InvalidLimit { .. })
    ));
    assert!(matches!(
        flange.with_limits_json(r#"{"joints": [], "extra": 1}"#),
        Err(KinematicsError::LimitsFile { .. })
    ));
    let e = Chain::from_urdf_file(std::path::Path::new("/nonexistent.urdf"), "a", "b").unwrap_err();
    assert!(matches!(e, KinematicsError::Io { .. }), "{e}");
    // the operating system's error is kept as the source, not flattened
    let source = std::error::Error::source(&e).and_then(|s| s.downcast_ref::<std::io::Error>());
    assert_eq!(
        source.map(std::io::Error::kind),
        Some(std::io::ErrorKind::NotFound)
    );
}
