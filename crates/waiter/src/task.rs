//! Task files: a path and its caps as JSON, for scripts (`waiter plan
//! --task FILE.json`). Every field is optional; unknown fields are refused.
//!
//! ```
//! use waiter::task::Task;
//! let task = Task::from_json(r#"{"points": [[0.25, 0, 0], [0.25, 0.25, 0.05]], "blend": 0.03}"#)?;
//! assert_eq!(task.points()?.unwrap(), vec![[0.25, 0.0, 0.0], [0.25, 0.25, 0.05]]);
//! # Ok::<(), waiter::error::WaiterError>(())
//! ```

use serde::Deserialize;
use serde_json::Value;

use crate::error::{Result, WaiterError};

/// The content of a task file (SI units, radians). Points are relative to
/// the start tray position in the base frame, the via points then the end,
/// each `[dx, dy]` or `[dx, dy, dz]`.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// The via points, then the end (m).
    pub points: Option<Vec<Vec<f64>>>,
    /// Blend radius (m).
    pub blend: Option<f64>,
    /// Velocity cap (m/s).
    pub velocity: Option<f64>,
    /// Jerk cap (m/s^3).
    pub jerk: Option<f64>,
    /// Speed-up override (m/s^2).
    pub accel: Option<f64>,
    /// Braking override (m/s^2).
    pub decel: Option<f64>,
    /// Safety margin, `(0, 1]`.
    pub margin: Option<f64>,
    /// Profile order.
    pub order: Option<usize>,
    /// `minimum-time`, `divide-and-concur` or `optimize`.
    pub method: Option<String>,
    /// Eq. 24's weight (optimize only).
    pub effort_weight: Option<f64>,
    /// The payload: a payload file's path (relative to the task file) or
    /// the payload JSON itself.
    pub payload: Option<Value>,
    /// Friction coefficient between the payload and the tray, overriding
    /// the payload's.
    pub friction: Option<f64>,
    /// Yaw of the payload's `+x` from the first segment (rad).
    pub payload_yaw: Option<f64>,
    /// The tray: a tray file's path (relative to the task file) or the tray
    /// file's JSON itself (its payload paths then relative to the task
    /// file); instead of `payload`, `friction` and `payload_yaw`.
    pub tray: Option<Value>,
    /// Start configuration (rad).
    pub start: Option<Vec<f64>>,
    /// The largest start tilt accepted (rad).
    pub max_start_tilt: Option<f64>,
}

impl Task {
    /// Parse a task file's text.
    ///
    /// # Errors
    /// [`WaiterError::Task`] with serde_json's error (line and column; an
    /// unknown field is named).
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|source| WaiterError::Task { source })
    }

    /// The points as `[dx, dy, dz]` (a missing `dz` is 0).
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] naming a point that does not have 2
    /// or 3 numbers, or an empty list (a task with `"points": []` has no
    /// move; leave the field out for the default one).
    pub fn points(&self) -> Result<Option<Vec<[f64; 3]>>> {
        if self.points.as_ref().is_some_and(Vec::is_empty) {
            return Err(WaiterError::InvalidArgument {
                name: "task_points",
                value: "[]".into(),
                reason: "a task's points hold at least the end; leave `points` out for the \
                         default move"
                    .into(),
            });
        }
        self.points
            .as_ref()
            .map(|points| points.iter().map(|p| point(p, "points")).collect())
            .transpose()
    }
}

/// `[dx, dy]` or `[dx, dy, dz]` as a 3D offset; `name` is the option or
/// field for the error.
///
/// # Errors
/// [`WaiterError::InvalidArgument`] for another count.
pub fn point(values: &[f64], name: &'static str) -> Result<[f64; 3]> {
    match values {
        [x, y] => Ok([*x, *y, 0.0]),
        [x, y, z] => Ok([*x, *y, *z]),
        _ => Err(WaiterError::InvalidArgument {
            name,
            value: match values.len() {
                1 => "1 number".into(),
                n => format!("{n} numbers"),
            },
            reason: "a point is 2 or 3 numbers: DX,DY or DX,DY,DZ (m)".into(),
        }),
    }
}
