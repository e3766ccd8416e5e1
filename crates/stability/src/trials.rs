//! Inclined-plane trials (section II-B, eqs. 2, 5, 6; Table III).

use serde::{Deserialize, Serialize};

use crate::error::{check, Result, StabilityError};

/// The gravitational acceleration the paper uses, 9.81 m/s^2.
pub const PAPER_GRAVITY: f64 = 9.81;

/// Stability-margin angles measured on an inclined plane (radians), raised
/// until the object tips, along the payload's `x` axis.
///
/// `backward`: the object tips towards `-x` (as it does when the tray speeds
/// up along `+x`); `forward`: towards `+x` (braking along `+x`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TippingTrials {
    /// Angles at the onset of tipping backward (rad).
    pub backward: Vec<f64>,
    /// Angles at the onset of tipping forward (rad).
    pub forward: Vec<f64>,
}

/// One direction's trials reduced as Table III does.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrialSummary {
    /// Per-trial critical acceleration `g tan(theta)` (eq. 6), m/s^2.
    pub accelerations: Vec<f64>,
    /// The mean trial angle (rad), Table III's "Average" angle.
    pub mean_angle: f64,
    /// The mean of the per-trial accelerations (m/s^2), Table III's
    /// "Average" acceleration.
    pub mean_acceleration: f64,
    /// Sample standard deviation of the per-trial accelerations (m/s^2);
    /// 0 for a single trial.
    pub spread: f64,
    /// The smallest trial angle (rad): the most conservative trial.
    pub min_angle: f64,
    /// Its acceleration (m/s^2).
    pub min_acceleration: f64,
}

impl TrialSummary {
    /// Reduce `angles` (rad, each in `(0, pi/2)`) with gravity `g` (m/s^2).
    ///
    /// # Errors
    /// [`StabilityError::NoTrials`] for an empty list,
    /// [`StabilityError::InvalidValue`] naming `field[i]` for an angle
    /// outside `(0, pi/2)` or a bad `g`.
    pub fn from_angles(field: &str, angles: &[f64], gravity: f64) -> Result<Self> {
        check("gravity", gravity, gravity > 0.0, "> 0")?;
        if angles.is_empty() {
            return Err(StabilityError::NoTrials {
                field: field.to_string(),
            });
        }
        for (i, &angle) in angles.iter().enumerate() {
            check(
                &format!("{field}[{i}]"),
                angle,
                angle > 0.0 && angle < std::f64::consts::FRAC_PI_2,
                "in (0, pi/2) rad",
            )?;
        }
        let n = angles.len() as f64;
        let accelerations: Vec<f64> = angles.iter().map(|a| gravity * a.tan()).collect();
        let mean_angle = angles.iter().sum::<f64>() / n;
        let mean_acceleration = accelerations.iter().sum::<f64>() / n;
        let spread = if angles.len() > 1 {
            (accelerations
                .iter()
                .map(|a| (a - mean_acceleration).powi(2))
                .sum::<f64>()
                / (n - 1.0))
                .sqrt()
        } else {
            0.0
        };
        let min_angle = angles.iter().copied().fold(f64::INFINITY, f64::min);
        Ok(Self {
            accelerations,
            mean_angle,
            mean_acceleration,
            spread,
            min_angle,
            min_acceleration: gravity * min_angle.tan(),
        })
    }
}

impl TippingTrials {
    /// Summaries of the backward and the forward trials.
    ///
    /// # Errors
    /// As [`TrialSummary::from_angles`].
    pub fn summarize(&self, gravity: f64) -> Result<(TrialSummary, TrialSummary)> {
        Ok((
            TrialSummary::from_angles("tipping_trials.backward", &self.backward, gravity)?,
            TrialSummary::from_angles("tipping_trials.forward", &self.forward, gravity)?,
        ))
    }
}
