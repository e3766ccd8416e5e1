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
    let without = objects_without_friction(plan);
    let sliding = without.is_empty();
    json!({
        "joint_limits": ["position", "velocity", "acceleration", "jerk"],
        "tipping": true,
        "lift_off": true,
        "rocking": true,
        "sliding": sliding,
        "not_judged": if sliding { vec![] } else {
            vec![not_sliding(plan, &without)]
        },
    })
}

/// The objects whose sliding is not judged (no friction coefficient).
fn objects_without_friction(plan: &Plan) -> Vec<&str> {
    plan.objects
        .iter()
        .filter(|o| o.max_sliding_usage.is_none())
        .map(|o| o.name.as_str())
        .collect()
}

/// Why sliding is not judged.
fn not_sliding(plan: &Plan, without: &[&str]) -> String {
    if plan.carried.len() == 1 {
        "sliding: the payload gives no friction coefficient (--friction MU)".into()
    } else {
        format!(
            "sliding of {}: no friction coefficient (the payload's `friction`, or the tray entry's)",
            without.join(", ")
        )
    }
}

/// [`judged_json`] as the text summary's line.
pub fn judged_text(plan: &Plan) -> String {
    let without = objects_without_friction(plan);
    let sliding = if without.is_empty() {
        "sliding".to_string()
    } else if plan.carried.len() == 1 {
        "NOT sliding (the payload gives no friction coefficient: --friction MU)".into()
    } else {
        format!("NOT {}", not_sliding(plan, &without))
    };
    format!(
        "joint position, velocity, acceleration and jerk limits; tipping, lift-off and rocking; {sliding}"
    )
}

/// The summary's `objects`: each object's limits along the first segment,
/// which limits it sets (`binding`), and its largest tipping and sliding
/// usage over the stream.
pub fn objects_json(plan: &Plan) -> Value {
    Value::Array(
        plan.objects
            .iter()
            .map(|o| {
                let mut binding = Vec::new();
                if o.binds_speed_up {
                    binding.push("speed_up");
                }
                if o.binds_braking {
                    binding.push("braking");
                }
                let mut value = json!({
                    "name": o.name,
                    "limits": {"speed_up": o.limits.speed_up, "braking": o.limits.braking},
                    "binding": binding,
                    "max_tipping_usage": o.max_tipping_usage,
                    "max_sliding_usage": o.max_sliding_usage,
                    "max_tilt_rad": o.max_tilt_rad,
                });
                // an uncertain object: what its uncertainty costs
                if let (Some(nominal), Some(map)) = (&o.nominal_limits, value.as_object_mut()) {
                    map.insert(
                        "uncertainty".into(),
                        crate::stability::robust_margin_json(&o.limits, nominal),
                    );
                }
                value
            })
            .collect(),
    )
}

/// The objects that set the plan's speed-up and braking limits along the
/// first segment (the same one twice when one sets both).
pub fn binding_objects(plan: &Plan) -> (&str, &str) {
    let find = |pick: fn(&crate::carried::PlannedObject) -> bool| {
        plan.objects
            .iter()
            .find(|o| pick(o))
            .map_or("", |o| o.name.as_str())
    };
    (find(|o| o.binds_speed_up), find(|o| o.binds_braking))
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
        "objects": objects_json(plan),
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
