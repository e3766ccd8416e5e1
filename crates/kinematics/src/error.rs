//! The crate's error type.

/// Everything that can go wrong when loading a chain or solving kinematics.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// The URDF text could not be parsed.
    #[error("URDF: {source}")]
    Urdf {
        /// The parser's error.
        #[source]
        source: urdf_rs::UrdfError,
    },
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A link named as base or tip is not in the URDF.
    #[error("link `{name}` is not in the URDF")]
    MissingLink {
        /// The link's name.
        name: String,
    },
    /// Two joints of the URDF have the same child link (not a tree).
    #[error("link `{link}` is the child of two joints, `{first}` and `{second}`")]
    BranchingPath {
        /// The link with two parents.
        link: String,
        /// One parent joint.
        first: String,
        /// The other.
        second: String,
    },
    /// The tip is not below the base in the URDF's tree.
    #[error("no chain from `{base}` down to `{tip}`")]
    NoPath {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// A floating, planar or spherical joint lies inside the chain.
    #[error("joint `{joint}` is {kind}: only revolute, continuous, prismatic and fixed joints are supported")]
    UnsupportedJoint {
        /// The joint's name.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A number in the model is NaN or infinite.
    #[error("{field} of joint `{joint}` is {}: it must be finite", short(.value))]
    NonFinite {
        /// The joint.
        joint: String,
        /// Which number (`origin xyz[1]`, `limit lower`, ...).
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A joint's axis has zero length.
    #[error("joint `{joint}` has a zero axis")]
    ZeroAxis {
        /// The joint.
        joint: String,
    },
    /// A joint's limits are inverted or non-positive where they must be positive.
    #[error("joint `{joint}`: {what} is {}: it must be {requirement}", short(.value))]
    InvalidLimit {
        /// The joint.
        joint: String,
        /// Which limit.
        what: &'static str,
        /// The value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// The side file of acceleration and jerk limits is malformed.
    #[error("joint limits file: {message}")]
    LimitsFile {
        /// What is wrong.
        message: String,
    },
    /// A slice has the wrong length.
    #[error("{what} has {found} entries, the chain needs {expected}")]
    Dimension {
        /// Which argument.
        what: &'static str,
        /// What the chain needs.
        expected: usize,
        /// What was given.
        found: usize,
    },
    /// An input number is NaN or infinite.
    #[error("{what}[{index}] is {}: it must be finite", short(.value))]
    InvalidInput {
        /// Which argument.
        what: &'static str,
        /// Index in it.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A setting is out of range.
    #[error("setting {field} is {}: it must be {requirement}", short(.value))]
    InvalidSetting {
        /// Which setting.
        field: &'static str,
        /// The value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// An inverse-kinematics target lies beyond anything the chain can
    /// reach from its base ([`crate::Chain::reach`]).
    #[error("the target is {distance:.6e} m from the base `{base}`: out of reach (the chain reaches at most {reach:.4} m)")]
    OutOfReach {
        /// The base link.
        base: String,
        /// Distance of the target from the base origin (m).
        distance: f64,
        /// [`crate::Chain::reach`] (m).
        reach: f64,
    },
    /// Inverse kinematics did not reach the tolerance.
    #[error("inverse kinematics did not converge in {iterations} iterations: residual {position_error:.3e} m, {orientation_error:.3e} rad")]
    NotConverged {
        /// Iterations run.
        iterations: usize,
        /// Remaining position error (m).
        position_error: f64,
        /// Remaining orientation error (rad).
        orientation_error: f64,
    },
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, KinematicsError>;

pub(crate) fn check_slice(what: &'static str, values: &[f64], expected: usize) -> Result<()> {
    if values.len() != expected {
        return Err(KinematicsError::Dimension {
            what,
            expected,
            found: values.len(),
        });
    }
    if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(KinematicsError::InvalidInput { what, index, value });
    }
    Ok(())
}

/// A number as messages show it: the shorter of its round-trip and its
/// scientific form (`0.3`, `1e300`, `5e-324`, never hundreds of digits).
pub(crate) fn short(value: &f64) -> String {
    let (plain, scientific) = (value.to_string(), format!("{value:e}"));
    std::cmp::min_by_key(plain, scientific, String::len)
}
