//! The Franka Emika Panda of `robots/panda/`, compiled in.

use crate::chain::Chain;
use crate::error::Result;

/// `robots/panda/panda.urdf`: the kinematic model with a tray on the flange.
pub const URDF: &str = include_str!("../../../robots/panda/panda.urdf");

/// `robots/panda/limits.json`: per-joint acceleration and jerk limits.
pub const LIMITS_JSON: &str = include_str!("../../../robots/panda/limits.json");

/// The base link.
pub const BASE: &str = "panda_link0";

/// The flange link.
pub const FLANGE: &str = "panda_link8";

/// The tray link: its frame is on the tray's top surface, `z` up and `x`
/// along the base `x` axis at [`crate::READY`].
pub const TRAY: &str = "tray";

/// The Panda's joint names.
pub const JOINT_NAMES: [&str; 7] = [
    "panda_joint1",
    "panda_joint2",
    "panda_joint3",
    "panda_joint4",
    "panda_joint5",
    "panda_joint6",
    "panda_joint7",
];

/// The chain from the base to the flange, with all limits.
///
/// # Errors
/// Only if the compiled-in files were broken (a test guards them).
pub fn flange_chain() -> Result<Chain> {
    Chain::from_urdf_str(URDF, BASE, FLANGE)?.with_limits_json(LIMITS_JSON)
}

/// The chain from the base to the tray's top surface, with all limits.
///
/// # Errors
/// Only if the compiled-in files were broken (a test guards them).
pub fn tray_chain() -> Result<Chain> {
    Chain::from_urdf_str(URDF, BASE, TRAY)?.with_limits_json(LIMITS_JSON)
}
