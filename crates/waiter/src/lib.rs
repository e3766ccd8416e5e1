//! The waiter pipeline: payload -> stability limits -> minimum-time s-curve
//! -> Cartesian tray path -> joint velocities -> verification -> output.
//!
//! This crate will compose the four focused crates into the `waiter` command
//! line and the joint-velocity streams for a velocity-controlled Panda. It is
//! laid out by the workspace foundation and is filled by its own issues; it
//! has no API yet.
//!
//! # Limitations
//! - No functionality yet: nothing here should be depended on.
#![warn(missing_docs)]
