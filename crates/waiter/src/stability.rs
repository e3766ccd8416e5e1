//! `waiter stability`: a payload's limits along a move direction.

use serde_json::{json, Value};
use waiter_stability::{LimitReport, LimitSettings, Payload, TrayLimits};

use crate::error::Result;

/// `robots/payloads/plywood-block.json`: the paper's plywood block (Table II
/// size and mass, Table III trials), compiled in.
pub const PLYWOOD_BLOCK: &str = include_str!("../../../robots/payloads/plywood-block.json");

/// Load a payload file, or the compiled-in plywood block for `None`.
///
/// # Errors
/// [`crate::error::WaiterError::Io`], [`crate::error::WaiterError::Stability`] naming the field.
pub fn load_payload(path: Option<&std::path::Path>) -> Result<Payload> {
    match path {
        None => Ok(Payload::from_json(PLYWOOD_BLOCK)?),
        Some(path) => Ok(Payload::from_json(&crate::output::read_text(path)?)?),
    }
}

/// The limits of `payload` along `direction` (payload frame) with `margin`.
///
/// # Errors
/// [`crate::error::WaiterError::Stability`].
pub fn limits(payload: &Payload, direction: [f64; 2], margin: Option<f64>) -> Result<LimitReport> {
    let mut settings = LimitSettings::default();
    if let Some(m) = margin {
        settings.margin = m;
    }
    Ok(payload.limits(direction, &settings)?)
}

/// An uncertain payload's robust margin: `{"nominal_limits": {speed_up,
/// braking}, "robust_limits": {...}, "robust_share": {...}}`, the share
/// being robust over nominal (1 = the uncertainty costs nothing).
pub fn robust_margin_json(robust: &TrayLimits, nominal: &TrayLimits) -> Value {
    let share = |r: f64, n: f64| if n > 0.0 { r / n } else { 1.0 };
    json!({
        "nominal_limits": {"speed_up": nominal.speed_up, "braking": nominal.braking},
        "robust_limits": {"speed_up": robust.speed_up, "braking": robust.braking},
        "robust_share": {
            "speed_up": share(robust.speed_up, nominal.speed_up),
            "braking": share(robust.braking, nominal.braking),
        },
    })
}

/// The `waiter stability --json` object.
pub fn stability_json(report: &LimitReport) -> Value {
    json!({
        "speed_up": {
            "tipping_angle": report.speed_up.tipping_angle,
            "critical_acceleration": report.speed_up.critical_acceleration,
            "source": report.speed_up.source,
        },
        "braking": {
            "tipping_angle": report.braking.tipping_angle,
            "critical_acceleration": report.braking.critical_acceleration,
            "source": report.braking.source,
        },
        "sliding_acceleration": report.sliding_acceleration,
        "drag_deceleration": report.drag_deceleration,
        "limits": {"speed_up": report.limits.speed_up, "braking": report.limits.braking},
        "stability_index": report.stability_index,
    })
}
