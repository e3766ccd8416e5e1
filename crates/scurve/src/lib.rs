//! Exact n-th order asymmetric s-curve motion profiles.
//!
//! An order-`n` s-curve (paper section III-A/B) is a piecewise polynomial
//! with `2^n - 1` segments whose top layer `n` is piecewise constant with the
//! values `+M, 0, -M` in the recursive pulse pattern of eq. 7
//! (`n = 3`: `+J, 0, -J, 0, -J, 0, +J`), and whose every lower layer is the
//! exact integral of the layer above, starting from rest at position 0
//! (eqs. 15-17). Integrals over any interval follow eq. 18. Layer 0 is the
//! position, layer 1 the velocity, layer 2 the acceleration, and so on.
//!
//! The profile is *asymmetric*: the speed-up section (rest to cruise) and the
//! braking section (cruise to rest) have their own hold durations, so their
//! peaks of layers `2..n-1` differ, while the top magnitude is shared.
//!
//! What is here:
//! - [`Polynomial`]: dense polynomials (Horner evaluation, derivative,
//!   antiderivative, definite integral, arithmetic, real roots in an interval).
//! - [`PiecewisePolynomial`]: sorted knots with local-time pieces, `O(log m)`
//!   lookup, derivative, the continuous antiderivative of eq. 17, the
//!   integral of eq. 18, and extreme values.
//! - [`SCurve`]: the profile itself, built from all segment durations or from
//!   the paper's free durations ([`FreeDurations`]); queried with
//!   [`SCurve::state_at`], [`SCurve::peak`], and sampled at a fixed rate into
//!   a caller-owned buffer with [`SCurve::sample_into`].
//! - [`constraint_quantities`]: the final value of every layer, the peaks
//!   reached in each section and the total duration, each with its exact
//!   gradient with respect to the free durations and the top magnitude, by
//!   running the same construction on [`Dual`] numbers.
//! - [`quantities_with_hessians`]: the same quantities of a mirrored profile
//!   in closed form (the block recursion of the paper's pulse pattern,
//!   eq. 7), with exact gradients and Hessians, for Newton-type optimizers
//!   (eq. 22).
//!
//! Units are SI: seconds for durations, metres (or radians) for position.
//!
//! # Example
//! ```
//! use waiter_scurve::{SCurve, Section, State};
//! // A 3rd-order (jerk-limited) profile from its 7 segment durations.
//! let profile = SCurve::from_durations(3, 9.0, &[0.05, 0.6, 0.05, 0.4, 0.05, 0.6, 0.05])?;
//! let mid = profile.state_at(0.3);
//! assert!((mid.acceleration() - 0.45).abs() < 1e-12); // J * T01
//! let mut samples = vec![State::default(); profile.sample_count(1000.0)?];
//! profile.sample_into(1000.0, &mut samples)?;
//! assert_eq!(samples.last().map(|s| s.time), Some(profile.duration()));
//! assert!(profile.final_state().velocity().abs() < 1e-12);
//! assert!((profile.peak(2, Section::Braking)? - 0.45).abs() < 1e-12);
//! # Ok::<(), waiter_scurve::ScurveError>(())
//! ```
//!
//! # Limitations
//! - Orders `1..=7` ([`MAX_ORDER`]); an order-1 profile jumps to its velocity
//!   at `t = 0` (it is velocity-limited only, not rest-to-rest).
//! - Profiles start from rest at position 0; start and end states other than
//!   rest are not represented.
//! - Gradients are provided for mirrored profiles (the paper's free
//!   durations), not for arbitrary per-segment durations; Hessians only with
//!   respect to the durations (not the top magnitude).
//! - Real roots of even multiplicity are reported only where a polynomial is
//!   exactly zero; extrema are unaffected (they are sign changes of the slope).

mod curvature;
mod error;
mod piecewise;
mod polynomial;
mod profile;
mod scalar;
pub mod sensitivity;

pub use curvature::{quantities_with_hessians, CurvedQuantities, SecondOrder, MAX_FREE_DURATIONS};
pub use error::ScurveError;
pub use piecewise::{Extremum, PiecewisePolynomial};
pub use polynomial::{bracketed_root, Polynomial};
pub use profile::{
    section_free_count, section_recursion, segment_count, top_pattern, FreeDurations, SCurve,
    Section, State, MAX_LAYERS, MAX_ORDER,
};
pub use scalar::{Dual, Scalar};
pub use sensitivity::{constraint_quantities, ConstraintQuantities, Sensitive, Variable};
