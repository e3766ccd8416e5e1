//! Minimum-time asymmetric s-curves (paper section III-B/C, Algorithms 1-2).
//!
//! This crate will own divide-and-concur (Algorithm 1, eqs. 19-21), the
//! optimization of eqs. 22-24 solved with Clarabel, and the exact minimum
//! time profile. It is laid out by the workspace foundation and is filled by
//! its own issue; it has no API yet.
//!
//! # Limitations
//! - No functionality yet: nothing here should be depended on.
#![warn(missing_docs)]
