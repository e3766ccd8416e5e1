//! The JSON summary of a plan (`waiter plan --json`), in the library so that
//! every front end (the command line, the Python module) prints the same.

use serde_json::{json, Value};

use crate::plan::Plan;
use crate::profile::profile_json;

/// The path part of the summary: absolute points, blend, length, the
/// distances to the via points.
pub fn path_json(plan: &Plan) -> Value {
    let path = &plan.path;
    // sampled at 10 kHz of the path's own time: the jerk is piecewise
    // constant, its norm in a blend that of two segments' jerks summed
    let n = (path.duration() * 1e4).ceil().max(1.0) as usize;
    let max_jerk_norm = (0..n)
        .map(|k| {
            path.state_at(path.duration() * (k as f64 + 0.5) / n as f64)
                .jerk
                .norm()
        })
        .fold(0.0, f64::max);
    json!({
        "points": path.points().iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>(),
        "blend": path.blend(),
        "length": path.length(),
        "via_deviation_m": plan.verification.via_deviation_m,
        "max_jerk_norm": max_jerk_norm,
        "segments": path.segments().iter().map(|s| json!({
            "start_time": s.start_time,
            "duration": s.duration(),
            "length": s.length,
            "direction": [s.direction.x, s.direction.y, s.direction.z],
            "limits": {"speed_up": s.limits.speed_up, "braking": s.limits.braking},
        })).collect::<Vec<_>>(),
    })
}

/// What verification judged and what it could not, plainly: every joint
/// limit a plan is made with is known ([`crate::plan::plan`] refuses a
/// robot without one), so those four are always judged; tipping, lift-off
/// and the rocking block too; sliding only with a friction coefficient.
pub fn judged_json(plan: &Plan) -> Value {
    let sliding = plan.verification.balance.max_sliding_usage.is_some();
    json!({
        "joint_limits": ["position", "velocity", "acceleration", "jerk"],
        "tipping": true,
        "lift_off": true,
        "rocking": true,
        "sliding": sliding,
        "not_judged": if sliding { vec![] } else {
            vec!["sliding: the payload gives no friction coefficient (--friction MU)"]
        },
    })
}

/// [`judged_json`] as the text summary's line.
pub fn judged_text(plan: &Plan) -> String {
    let sliding = if plan.verification.balance.max_sliding_usage.is_some() {
        "sliding"
    } else {
        "NOT sliding (the payload gives no friction coefficient: --friction MU)"
    };
    format!(
        "joint position, velocity, acceleration and jerk limits; tipping, lift-off and rocking; {sliding}"
    )
}

/// The `waiter plan --json` summary.
pub fn plan_json(plan: &Plan) -> Value {
    let v = &plan.verification;
    let mut summary = json!({
        "duration": plan.duration(),
        "ticks": plan.ticks(),
        "limits": {"speed_up": plan.limits.speed_up, "braking": plan.limits.braking},
        "profile": profile_json(&plan.solution),
        "verification": {
            "max_position_error_m": v.max_position_error_m,
            "max_orientation_error_rad": v.max_orientation_error_rad,
            "joint_limit_usage": v.joint_limit_usage,
            "max_tray_acceleration": v.max_tray_acceleration,
            "max_tray_deceleration": v.max_tray_deceleration,
            "balance": v.balance,
            "payload": v.payload,
            "max_tilt_rad": v.max_tilt_rad,
            "max_tray_tilt_rad": v.max_tray_tilt_rad,
            "judged": judged_json(plan),
        },
        "fit_scale": plan.fit_scale,
        "path": path_json(plan),
        "stop_and_go_duration": plan.path.stop_and_go_duration(),
    });
    // an uncertain payload: what the uncertainty costs (the robust limits
    // over the nominal ones, along the first segment)
    if let (Some(nominal), Some(map)) = (&plan.nominal_limits, summary.as_object_mut()) {
        map.insert(
            "uncertainty".into(),
            crate::stability::robust_margin_json(&plan.limit_report.limits, nominal),
        );
    }
    // a tilting plan: what its search found (the tilt, the caps it chose,
    // the binding constraint) and the level tray's duration
    if let (Some(tilt), Some(map)) = (&plan.tilt, summary.as_object_mut()) {
        map.insert(
            "tilt".into(),
            serde_json::to_value(tilt).unwrap_or(Value::Null),
        );
    }
    // a tilting request the level tray answered faster: say so
    if let (Some(declined), Some(map)) = (&plan.tilt_declined, summary.as_object_mut()) {
        let mut value = serde_json::to_value(declined).unwrap_or(Value::Null);
        if let Some(object) = value.as_object_mut() {
            let why = if declined.tilted_duration.is_finite() {
                "the level tray is faster"
            } else {
                "no tilting plan verifies"
            };
            object.insert("declined".into(), json!(why));
        }
        map.insert("tilt".into(), value);
    }
    summary
}
