//! URDF-driven kinematics of serial arms, with the Franka Emika Panda
//! compiled in (paper section IV: the tray's Cartesian velocity becomes joint
//! velocities through the arm's inverse kinematics).
//!
//! - [`Chain`]: loaded with `urdf-rs` between a base and a tip link
//!   (revolute, continuous, prismatic, fixed joints; any axis; `xyz`/`rpy`
//!   origins), immutable; joint state is passed in.
//! - Forward kinematics: [`Chain::tip_pose`] (an nalgebra `Isometry3`),
//!   [`Chain::link_frames_into`] (every link frame into the caller's buffer)
//!   and [`Chain::jacobian_into`] (the 6 x n geometric Jacobian, linear rows
//!   then angular, base frame). None allocates.
//! - [`InverseKinematics`]: a full pose by damped least squares
//!   (Levenberg-Marquardt) within the joint limits; a fixed-size Cholesky on
//!   `J J^T + lambda^2 I` on the stack; typed
//!   [`KinematicsError::NotConverged`] with the residual.
//! - [`ResolvedRate`]: `dq = J+ twist + (I - J+ J) z` with
//!   manipulability-based damping and a rest-posture secondary task.
//! - [`panda`]: `robots/panda/panda.urdf` and its acceleration/jerk limits.
//!
//! Units: metres, radians, seconds.
//!
//! ```
//! use waiter_kinematics::{panda, InverseKinematics, IkSettings, READY};
//! let tray = panda::tray_chain()?;
//! let start = tray.tip_pose(&READY)?;
//! // 10 cm to the side, same orientation.
//! let mut target = start;
//! target.translation.vector.y += 0.1;
//! let mut ik = InverseKinematics::new(&tray, IkSettings::default())?;
//! let mut q = [0.0; 7];
//! let report = ik.solve(&tray, &target, &READY, &mut q)?;
//! assert!(report.position_error < 1e-9 && tray.within_limits(&q));
//! # Ok::<(), waiter_kinematics::KinematicsError>(())
//! ```
//!
//! # Limitations
//! - Serial chains only (one path from base to tip); no collision checks,
//!   no dynamics.
//! - IK is local: it converges from a nearby seed, not globally; there is
//!   no restart strategy.
//! - The damped resolved rate trades exactness for bounded velocities only
//!   below the manipulability threshold; the null-space term is exact only
//!   without damping.
//! - The Panda files are compiled in from `robots/panda/` by a path outside
//!   the crate: publishing the crate needs them copied in.

mod chain;
mod error;
mod ik;
mod normal;
pub mod panda;
mod rate;
mod urdf;
pub use urdf::{MAX_JOINT_ACCELERATION, MAX_JOINT_JERK, MIN_JOINT_LIMIT};

pub use chain::{orientation_error, rotation_log, Chain, Frame, Joint, JointKind, JointLimits};
pub use error::{KinematicsError, Result};
pub use ik::{IkReport, IkSettings, InverseKinematics};
pub use rate::{manipulability, RateReport, ResolvedRate, ResolvedRateSettings};

/// The Panda's "ready" pose `[0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4]` (rad).
pub const READY: [f64; 7] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];
