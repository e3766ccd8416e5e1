//! Tray acceleration limits: tipping, sliding, drag and a safety margin
//! (eqs. 2, 5, 6 and the drag correction of section II-C).

use serde::Serialize;

use crate::error::{check, non_negative, positive, Result};

/// The smallest safety margin accepted: 1e-3 (a thousandth of the static
/// limits; below it the caps leave what a profile can plan in floating
/// point).
pub const MIN_SAFETY_MARGIN: f64 = 1e-3;

/// The default safety margin: the paper's plywood block stayed still up to
/// 0.4 m/s^2 against a static braking limit of 0.5603 m/s^2 (Table IV vs
/// Table III), 0.714 of it; we keep 0.7.
pub const DEFAULT_SAFETY_MARGIN: f64 = 0.7;

/// Sea-level air density (kg/m^3), the default for aerodynamic drag.
pub const AIR_DENSITY: f64 = 1.225;

/// Which statistic of the inclined-plane trials sets the tipping angle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TrialStatistic {
    /// Table III's averages (the paper's choice). Default.
    #[default]
    Mean,
    /// The smallest trial angle.
    MostConservative,
}

/// Aerodynamic drag on the payload, which lowers the tipping limit by
/// `F_drag / m` (section II-C).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Drag {
    /// No drag. Default.
    #[default]
    None,
    /// A given drag force (N).
    Force(f64),
    /// `F = 0.5 rho C_d A v^2` at the motion's peak speed.
    Aerodynamic {
        /// Air density `rho` (kg/m^3); [`AIR_DENSITY`] at sea level.
        air_density: f64,
        /// Drag coefficient `C_d` (dimensionless).
        drag_coefficient: f64,
        /// Frontal area `A` (m^2).
        frontal_area: f64,
        /// Peak tray speed `v` (m/s).
        peak_speed: f64,
    },
}

impl Drag {
    /// The drag force (N).
    ///
    /// # Errors
    /// [`crate::StabilityError::InvalidValue`] for a negative or non-finite
    /// parameter.
    pub fn force(&self) -> Result<f64> {
        match *self {
            Drag::None => Ok(0.0),
            Drag::Force(f) => non_negative("drag force", f),
            Drag::Aerodynamic {
                air_density,
                drag_coefficient,
                frontal_area,
                peak_speed,
            } => {
                non_negative("air_density", air_density)?;
                non_negative("drag_coefficient", drag_coefficient)?;
                non_negative("frontal_area", frontal_area)?;
                non_negative("peak_speed", peak_speed)?;
                Ok(0.5 * air_density * drag_coefficient * frontal_area * peak_speed * peak_speed)
            }
        }
    }
}

/// Settings for [`crate::Payload::limits`]; plain data with documented
/// defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitSettings {
    /// Gravitational acceleration (m/s^2). Default [`crate::PAPER_GRAVITY`].
    pub gravity: f64,
    /// Fraction of the smallest static limit the planner may use, in
    /// `(0, 1]`. Default [`DEFAULT_SAFETY_MARGIN`].
    pub margin: f64,
    /// How trials become a tipping angle. Default [`TrialStatistic::Mean`].
    pub trial_statistic: TrialStatistic,
    /// Drag correction. Default [`Drag::None`].
    pub drag: Drag,
}

impl Default for LimitSettings {
    fn default() -> Self {
        Self {
            gravity: crate::PAPER_GRAVITY,
            margin: DEFAULT_SAFETY_MARGIN,
            trial_statistic: TrialStatistic::Mean,
            drag: Drag::None,
        }
    }
}

impl LimitSettings {
    /// Check every field.
    ///
    /// # Errors
    /// [`crate::StabilityError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<()> {
        positive("gravity", self.gravity)?;
        check(
            "margin",
            self.margin,
            self.margin >= MIN_SAFETY_MARGIN && self.margin <= 1.0,
            "in [1e-3, 1]",
        )?;
        self.drag.force()?;
        Ok(())
    }
}

/// Where a tipping angle came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LimitSource {
    /// Inclined-plane trials.
    Trials,
    /// The payload's geometry.
    Geometry,
}

/// The static tipping limit of one section of the move.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TippingLimit {
    /// Stability-margin angle `theta*` (rad), `tan(theta*) = b / h` (eq. 5).
    pub tipping_angle: f64,
    /// `g tan(theta*)` (m/s^2), eq. 6; for trials the mean (or minimum) of
    /// the per-trial accelerations, as Table III.
    pub critical_acceleration: f64,
    /// Trials or geometry.
    pub source: LimitSource,
}

/// The accelerations the planner may use along a move (m/s^2, both
/// positive): `speed_up` while accelerating (the object leans back),
/// `braking` while decelerating (it leans forward).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TrayLimits {
    /// Speed-up acceleration limit (m/s^2).
    pub speed_up: f64,
    /// Braking deceleration limit (m/s^2).
    pub braking: f64,
}

/// Everything [`crate::Payload::limits`] finds for one move direction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LimitReport {
    /// Tipping while speeding up (about the rear edge).
    pub speed_up: TippingLimit,
    /// Tipping while braking (about the front edge).
    pub braking: TippingLimit,
    /// `g mu` (eq. 2 in eq. 6), `None` without a friction coefficient.
    pub sliding_acceleration: Option<f64>,
    /// `F_drag / m` subtracted from the tipping limits (m/s^2).
    pub drag_deceleration: f64,
    /// `margin * min(tipping - drag, sliding)`, never negative.
    pub limits: TrayLimits,
    /// Eq. 1 from the footprint and projection; `None` without parts.
    pub stability_index: Option<f64>,
}

/// Combine the static limits of one direction as the crate documents.
pub(crate) fn combine(tipping: f64, sliding: Option<f64>, drag: f64, margin: f64) -> f64 {
    let mut limit = tipping - drag;
    if let Some(s) = sliding {
        limit = limit.min(s);
    }
    (margin * limit).max(0.0)
}
