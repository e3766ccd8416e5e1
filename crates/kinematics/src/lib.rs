//! URDF-driven kinematics of a serial arm (the Franka Emika Panda by default).
//!
//! This crate will own URDF loading, forward kinematics, the geometric
//! Jacobian, inverse kinematics and resolved-rate control used to turn the
//! tray's motion into joint velocities (paper section IV). It is laid out by
//! the workspace foundation and is filled by its own issue; it has no API yet.
//!
//! # Limitations
//! - No functionality yet: nothing here should be depended on.
#![warn(missing_docs)]
