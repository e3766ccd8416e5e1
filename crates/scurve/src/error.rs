//! The crate's error type.

/// Everything that can be wrong with an input to this crate.
///
/// Every variant names the offending value, so a caller can report exactly
/// which field of its request was rejected.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScurveError {
    /// The profile order is outside `1..=MAX_ORDER`.
    #[error("order {order} is not supported: it must be in 1..={max}")]
    UnsupportedOrder {
        /// The requested order.
        order: usize,
        /// The largest supported order, [`crate::MAX_ORDER`].
        max: usize,
    },
    /// A segment duration is negative, NaN or infinite.
    #[error("duration {index} is {} s: durations must be finite and >= 0", short(.value))]
    InvalidDuration {
        /// The position of the duration in the list it was given in.
        index: usize,
        /// The rejected value in seconds.
        value: f64,
    },
    /// The number of durations does not fit the order.
    #[error("expected {expected} durations, got {got}")]
    DurationCount {
        /// How many the order requires.
        expected: usize,
        /// How many were given.
        got: usize,
    },
    /// The top-layer magnitude is not a finite positive number.
    #[error("top-layer magnitude is {}: it must be finite and > 0", short(.value))]
    InvalidTop {
        /// The rejected magnitude.
        value: f64,
    },
    /// A knot is non-finite or smaller than the one before it.
    #[error("knot {index} is {}: knots must be finite and non-decreasing", short(.value))]
    InvalidKnot {
        /// The knot's position.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A piecewise polynomial needs one more knot than it has pieces.
    #[error("{knots} knots do not bound {pieces} pieces (need pieces + 1, at least 2)")]
    KnotCount {
        /// Knots given.
        knots: usize,
        /// Pieces given.
        pieces: usize,
    },
    /// A sample rate that is not a finite positive number.
    #[error("sample rate {} Hz must be finite and > 0", short(.value))]
    InvalidRate {
        /// The rejected rate in hertz.
        value: f64,
    },
    /// A caller-owned buffer too small for the samples asked for.
    #[error("buffer holds {got} samples but {needed} are needed")]
    BufferTooSmall {
        /// Samples the call writes.
        needed: usize,
        /// Capacity of the buffer given.
        got: usize,
    },
    /// A layer index above the profile's order.
    #[error("layer {layer} does not exist in an order-{order} profile")]
    NoSuchLayer {
        /// The requested layer (0 = position).
        layer: usize,
        /// The profile's order.
        order: usize,
    },
    /// An interval that is empty, reversed or not finite.
    #[error("interval [{start}, {end}] is reversed or not finite")]
    InvalidInterval {
        /// Its start.
        start: f64,
        /// Its end.
        end: f64,
    },
}

/// A number as messages show it: the shorter of its round-trip and its
/// scientific form (`0.3`, `1e300`, `5e-324`, never hundreds of digits).
pub(crate) fn short(value: &f64) -> String {
    let (plain, scientific) = (value.to_string(), format!("{value:e}"));
    std::cmp::min_by_key(plain, scientific, String::len)
}
