//! The crate's error type.

/// Everything that can go wrong when computing limits or simulating rocking.
///
/// Variants that reject a value name it by its path in the payload schema
/// (for example `parts[1].mass`) or by the argument's name.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StabilityError {
    /// A number that must be finite and within a range is not.
    #[error("{field} is {}: it must be finite and {requirement}", short(.value))]
    InvalidValue {
        /// Which value (schema path or argument name).
        field: String,
        /// The rejected value.
        value: f64,
        /// What it must be, e.g. `"> 0"`.
        requirement: &'static str,
    },
    /// The contact area of eq. 1 exceeds the projected area.
    #[error("contact area {contact} m^2 exceeds the projected area {projected} m^2")]
    ContactExceedsProjected {
        /// The contact area `A_b` (m^2).
        contact: f64,
        /// The projected area `A_p` (m^2).
        projected: f64,
    },
    /// A payload needs tipping trials, parts, or both.
    #[error("payload `{name}` has neither `tipping_trials` nor `parts`")]
    NoDescription {
        /// The payload's name.
        name: String,
    },
    /// A list of trials is empty.
    #[error("{field} is empty: give at least one trial angle")]
    NoTrials {
        /// `tipping_trials.backward` or `tipping_trials.forward`.
        field: String,
    },
    /// A part must be exactly one of `box` or `cylinder`.
    #[error("{field} must have exactly one of `box` or `cylinder`")]
    PartShape {
        /// The part's path, e.g. `parts[0]`.
        field: String,
    },
    /// No part's bottom face lies on the tray (`z = 0`).
    #[error("no part of payload `{name}` touches the tray (a bottom face at z = 0)")]
    NoSupport {
        /// The payload's name.
        name: String,
    },
    /// A part reaches below the tray surface.
    #[error("{field} reaches below the tray surface (bottom at z = {bottom} m)")]
    BelowTray {
        /// The part's path.
        field: String,
        /// The z of its bottom face (m).
        bottom: f64,
    },
    /// Two parts overlap.
    #[error("parts[{first}] and parts[{second}] overlap")]
    PartsOverlap {
        /// Index of the first part.
        first: usize,
        /// Index of the second part.
        second: usize,
    },
    /// The centre of mass is not above the support footprint: the object
    /// falls over at rest.
    #[error("the centre of mass ({x}, {y}) m is outside the support footprint")]
    CentreOfMassOutsideSupport {
        /// Centre of mass x in the payload frame (m).
        x: f64,
        /// Centre of mass y in the payload frame (m).
        y: f64,
    },
    /// Tipping limits are asked for a direction that neither the trials
    /// (measured along the payload's x axis) nor any geometry cover.
    #[error(
        "direction ({x:.6}, {y:.6}) is not along the trials' x axis and the payload has no parts"
    )]
    DirectionNotCovered {
        /// Direction x component.
        x: f64,
        /// Direction y component.
        y: f64,
    },
    /// A quantity needs the payload's mass, which only parts provide.
    #[error("{what} needs the payload's mass: give `parts`")]
    MassUnknown {
        /// What needed it.
        what: &'static str,
    },
    /// A rocking block needs the footprint length, which parts or
    /// `footprint_length` provide.
    #[error("the rocking block needs the footprint length: give `parts` or `footprint_length`")]
    FootprintUnknown,
    /// The payload file is not valid JSON for the schema.
    #[error("payload JSON: {source}")]
    Json {
        /// serde_json's error, with line and column.
        #[source]
        source: serde_json::Error,
    },
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, StabilityError>;

pub(crate) fn check(field: &str, value: f64, ok: bool, requirement: &'static str) -> Result<f64> {
    if value.is_finite() && ok {
        Ok(value)
    } else {
        Err(StabilityError::InvalidValue {
            field: field.to_string(),
            value,
            requirement,
        })
    }
}

pub(crate) fn positive(field: &str, value: f64) -> Result<f64> {
    check(field, value, value > 0.0, "> 0")
}

pub(crate) fn non_negative(field: &str, value: f64) -> Result<f64> {
    check(field, value, value >= 0.0, ">= 0")
}

pub(crate) fn finite(field: &str, value: f64) -> Result<f64> {
    check(field, value, true, "a number")
}

/// A number as messages show it: the shorter of its round-trip and its
/// scientific form (`0.3`, `1e300`, `5e-324`, never hundreds of digits).
pub(crate) fn short(value: &f64) -> String {
    let (plain, scientific) = (value.to_string(), format!("{value:e}"));
    std::cmp::min_by_key(plain, scientific, String::len)
}
