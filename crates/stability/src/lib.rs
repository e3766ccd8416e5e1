//! Stability of a payload on a moving tray (paper section II, eqs. 1-6).
//!
//! This crate will own the stability index `k = tanh(A_b / A_p)` (eq. 1),
//! the tipping and sliding limits `a <= g tan(theta*)` (eqs. 2-6), payload
//! models and a rocking simulation. It is laid out by the workspace
//! foundation and is filled by its own issue; it has no API yet.
//!
//! # Limitations
//! - No functionality yet: nothing here should be depended on.
#![warn(missing_docs)]
