//! The pipeline's error type and its exit statuses.

use waiter_kinematics::KinematicsError;
use waiter_mintime::MintimeError;
use waiter_stability::StabilityError;

/// Exit status for an I/O or internal failure.
pub const EXIT_IO: u8 = 1;

/// Exit status for invalid input.
pub const EXIT_INVALID: u8 = 2;

/// Exit status for an infeasible request or a failed verification.
pub const EXIT_INFEASIBLE: u8 = 3;

/// A check of [`crate::verify`] that a stream failed.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckFailure {
    /// The check's name (`tray position`, `joint velocity`, ...).
    pub check: &'static str,
    /// The joint (1-based), when the check is per joint.
    pub joint: Option<usize>,
    /// The tick (0-based command index).
    pub tick: usize,
    /// The offending value.
    pub value: f64,
    /// The limit it broke.
    pub limit: f64,
    /// The path segment (1-based) moving at that tick, for a path of more
    /// than one segment.
    pub segment: Option<usize>,
    /// The object of a tray that failed the check (a payload check of a
    /// plan with a tray); `None` otherwise.
    pub object: Option<String>,
    /// The share of the joint's limit a joint check held the commands to,
    /// when below 1 ([`crate::verify::VerifySettings::joint_share`]: a plan
    /// for the closed loop keeps room for the tracker); `limit` is that
    /// share of the joint's own limit.
    pub share: Option<f64>,
}

impl std::fmt::Display for CheckFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.describe(f)?;
        if let Some(object) = &self.object {
            write!(f, " (object `{object}`)")?;
        }
        match self.segment {
            Some(segment) => write!(f, " (segment {segment})"),
            None => Ok(()),
        }
    }
}

impl CheckFailure {
    fn describe(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.check.ends_with("rocking simulation") {
            return write!(
                f,
                "{} from tick {} (max tilt {:.3e} rad)",
                self.check, self.tick, self.value
            );
        }
        if self.check == "payload lifts off" {
            return write!(
                f,
                "{} at tick {}: normal load {:.4e} m/s^2",
                self.check, self.tick, self.value
            );
        }
        if self.check == "payload tips over" || self.check == "payload slides" {
            return write!(
                f,
                "{} at tick {}: load {:.4} of its static limit, above the {:.4} allowed (the safety margin)",
                self.check, self.tick, self.value, self.limit
            );
        }
        write!(f, "{} check failed", self.check)?;
        if let Some(j) = self.joint {
            write!(f, " on joint {j}")?;
        }
        write!(
            f,
            " at tick {}: {:.6e} against the limit {:.6e}",
            self.tick, self.value, self.limit
        )?;
        match self.share {
            Some(share) => write!(
                f,
                " ({:.0}% of the joint's {:.6e}, room kept for the closed loop's corrections)",
                100.0 * share,
                self.limit / share
            ),
            None => Ok(()),
        }
    }
}

/// Everything that can go wrong in the pipeline.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WaiterError {
    /// A payload or stability error.
    #[error(transparent)]
    Stability(#[from] StabilityError),
    /// A planning error.
    #[error(transparent)]
    Mintime(#[from] MintimeError),
    /// A kinematics error.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// An argument is out of range.
    #[error("{name} is {value}: {reason}")]
    InvalidArgument {
        /// The field of the request or setting (`velocity`, `displacement`,
        /// `rate`, ...); the command line names its flag instead.
        name: &'static str,
        /// What was given.
        value: String,
        /// What is wrong.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{path}: cannot {action}: {source}")]
    Io {
        /// The path (for a write: the file asked for, not its temporary).
        path: String,
        /// What failed: `read`, `write`, `create` or `draw`.
        action: &'static str,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The planned stream failed a verification check; nothing was written.
    #[error("verification failed: {0}")]
    Verification(CheckFailure),
    /// A task file is not valid JSON for the schema.
    #[error("task file: {source}")]
    Task {
        /// serde_json's error, with line and column.
        #[source]
        source: serde_json::Error,
    },
    /// A point of the path cannot be reached by inverse kinematics.
    #[error("the end of segment {segment} cannot be reached: {source}")]
    Unreachable {
        /// The segment (1-based) that ends there.
        segment: usize,
        /// The inverse-kinematics error.
        #[source]
        source: KinematicsError,
    },
    /// The move would take longer than a stream may last.
    #[error("the move would take {duration:.1} s, longer than the {limit} s a stream may last (are the payload's limits tiny?)")]
    TooLong {
        /// The profile's duration (s).
        duration: f64,
        /// [`crate::plan::MAX_STREAM_DURATION`].
        limit: f64,
    },
    /// A motion asked of the closed loop (a re-target) fails a check along
    /// it; the tracker goes on as before.
    #[error("{what} refused: {reason}")]
    Refused {
        /// What was asked (`target [0, 0.75, 0]`).
        what: String,
        /// The check it fails, and where.
        reason: String,
    },
    /// A simulated loop lost the payload or ended off its target.
    #[error("{0}")]
    Unsafe(String),
    /// `--fit` found no scale at which every check passes.
    #[error("no scale down to {smallest:.2} passes verification: {last}")]
    FitFailed {
        /// The smallest scale tried.
        smallest: f64,
        /// The failure at that scale.
        last: CheckFailure,
    },
}

impl WaiterError {
    /// The command line's exit status: 1 for an I/O or internal failure, 2
    /// for invalid input, 3 for an infeasible request or a failed
    /// verification.
    pub fn exit_code(&self) -> u8 {
        match self {
            WaiterError::Io { .. } => EXIT_IO,
            WaiterError::Kinematics(KinematicsError::Io { .. }) => EXIT_IO,
            WaiterError::Mintime(
                MintimeError::Infeasible { .. }
                | MintimeError::NotConverged { .. }
                | MintimeError::Solver { .. },
            ) => EXIT_INFEASIBLE,
            WaiterError::Kinematics(KinematicsError::NotConverged { .. }) => EXIT_INFEASIBLE,
            WaiterError::Verification(_)
            | WaiterError::Unreachable { .. }
            | WaiterError::FitFailed { .. }
            | WaiterError::Refused { .. }
            | WaiterError::Unsafe(_)
            | WaiterError::TooLong { .. } => EXIT_INFEASIBLE,
            _ => EXIT_INVALID,
        }
    }
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, WaiterError>;

/// A number as messages show it: the shorter of its round-trip and its
/// scientific form (`0.3`, `1e300`, `5e-324`, never hundreds of digits).
pub fn short(value: f64) -> String {
    let (plain, scientific) = (value.to_string(), format!("{value:e}"));
    std::cmp::min_by_key(plain, scientific, String::len)
}

/// `value` if finite and positive, else [`WaiterError::InvalidArgument`]
/// naming `field`.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(WaiterError::InvalidArgument {
            name: field,
            value: short(value),
            reason: "must be finite and > 0".into(),
        })
    }
}

/// `error`, when a payload known along one axis is asked for another
/// direction, as invalid input naming the payload, the segment (when one
/// is known) and how far off its axis the move runs; any other error as it
/// is. For object `tray_entry` of a tray file it names the tray's entry
/// (whose `yaw` turns it); `None` for a plan's one payload.
pub(crate) fn name_uncovered_in(
    error: WaiterError,
    payload: &waiter_stability::Payload,
    segment: Option<usize>,
    tray_entry: Option<&str>,
) -> WaiterError {
    match error {
        WaiterError::Stability(waiter_stability::StabilityError::DirectionNotCovered { x, y }) => {
            let off = y.abs().atan2(x.abs()).to_degrees();
            WaiterError::InvalidArgument {
                name: if tray_entry.is_some() {
                    "tray"
                } else {
                    "payload"
                },
                value: format!(
                    "`{}`, known along its x axis only (tipping trials, no parts)",
                    tray_entry.unwrap_or(payload.name())
                ),
                reason: format!(
                    "{} runs {} degrees off that axis (direction ({}, {}) in the payload \
                     frame), where nothing bounds its tipping: give the payload `parts`, or move \
                     along its x axis ({})",
                    segment.map_or("the move".to_string(), |s| format!("segment {s}")),
                    if off >= 0.01 {
                        format!("{off:.2}")
                    } else {
                        format!("{off:.2e}")
                    },
                    format_args!("{x:.6}"),
                    format_args!("{y:.6}"),
                    if tray_entry.is_some() {
                        "its entry's yaw in the tray file"
                    } else {
                        "--payload-yaw 0 or pi"
                    }
                ),
            }
        }
        other => other,
    }
}
