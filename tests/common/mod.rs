//! Helpers shared by the workspace tests.
#![allow(dead_code)]

pub mod rapier;
pub mod replay;
