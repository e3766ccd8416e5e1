//! The library names the field of a request or setting that is wrong
//! (`velocity`, `payload_yaw`); the command line names its flag
//! (`--velocity`, `--payload-yaw`).

use waiter::error::WaiterError;

/// The flag that sets the library field `field`: `--` and the field with
/// `-` for `_`, but for the fields whose flag has another name.
pub fn flag(field: &str) -> String {
    match field {
        // Errors raised by the command line itself already name a flag.
        flag if flag.starts_with("--") => flag.into(),
        "points" => "--move/--via".into(),
        "task_points" => "the task file's points".into(),
        "profile_duration" => "--distance/--velocity".into(),
        "samples" => "--rate".into(),
        "target" => "--to".into(),
        other => format!("--{}", other.replace('_', "-")),
    }
}

/// The message the command line prints for `error`: the library's, with a
/// field of an [`WaiterError::InvalidArgument`] named by its flag.
pub fn message(error: &WaiterError) -> String {
    match error {
        WaiterError::InvalidArgument {
            name,
            value,
            reason,
        } => format!("{} is {value}: {reason}", flag(name)),
        // the safety margin is checked by the stability crate
        WaiterError::Stability(waiter_stability::StabilityError::InvalidValue {
            field, ..
        }) if field == "margin" => format!("--{error}"),
        // the optimizer's weight is one option of the command line
        WaiterError::Mintime(waiter_mintime::MintimeError::InvalidField {
            field: waiter_mintime::Field::EffortWeight,
            ..
        }) => format!("--effort-weight: {error}"),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_map_to_flags() {
        assert_eq!(flag("payload_yaw"), "--payload-yaw");
        assert_eq!(flag("points"), "--move/--via");
        assert_eq!(flag("velocity"), "--velocity");
        let e = WaiterError::InvalidArgument {
            name: "max_start_tilt",
            value: "-1".into(),
            reason: "must be in [0, pi/2) rad".into(),
        };
        assert_eq!(
            message(&e),
            "--max-start-tilt is -1: must be in [0, pi/2) rad"
        );
        assert_eq!(
            e.to_string(),
            "max_start_tilt is -1: must be in [0, pi/2) rad"
        );
    }
}
