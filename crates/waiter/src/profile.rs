//! `waiter profile`: plan one s-curve and describe or sample it.

use std::io::Write;
use std::path::Path;

use serde_json::{json, Value};
use waiter_mintime::{
    divide_and_concur, minimum_time, optimize, Method, Objective, OptimizeSettings, Request,
    Solution,
};
use waiter_scurve::{SCurve, State};

use crate::error::{Result, WaiterError};
use crate::output::{write_atomically, write_error};

/// The default sampling rate (Hz): the Panda's 1 kHz control loop.
pub const DEFAULT_RATE: f64 = 1000.0;

/// The longest profile `waiter profile` plans (s): an hour. A longer one
/// (a velocity of 1e-300 m/s, a distance of 1e300 m) is refused as invalid
/// input rather than described.
pub const MAX_PROFILE_DURATION: f64 = 3600.0;

/// The most samples `waiter profile --samples` writes: 1,000,000 rows
/// (1,000 s at 1 kHz, about 100 MB of CSV).
pub const MAX_SAMPLES: usize = 1_000_000;

/// Refuse a profile longer than [`MAX_PROFILE_DURATION`].
///
/// # Errors
/// [`WaiterError::InvalidArgument`] naming the duration.
pub fn check_duration(solution: &Solution) -> Result<()> {
    let duration = solution.duration();
    if duration.is_finite() && duration <= MAX_PROFILE_DURATION {
        Ok(())
    } else {
        Err(WaiterError::InvalidArgument {
            name: "profile_duration",
            value: format!("a profile of {duration:.3e} s"),
            reason: format!(
                "profiles are limited to {MAX_PROFILE_DURATION} s: check the magnitudes"
            ),
        })
    }
}

/// Plan `request` with `method`; `effort_weight` selects eq. 24's
/// time/effort objective (`optimize` only; the total duration otherwise).
///
/// # Errors
/// [`WaiterError::Mintime`], and [`WaiterError::InvalidArgument`] for an
/// effort weight with another method.
pub fn plan_profile(
    request: &Request,
    method: Method,
    effort_weight: Option<f64>,
) -> Result<Solution> {
    if effort_weight.is_some() && method != Method::Optimize {
        return Err(WaiterError::InvalidArgument {
            name: "effort_weight",
            value: effort_weight.map(crate::error::short).unwrap_or_default(),
            reason: "only the optimize method has a time/effort weight".into(),
        });
    }
    Ok(match method {
        Method::MinimumTime => minimum_time(request)?,
        Method::DivideAndConcur => divide_and_concur(request)?,
        Method::Optimize => {
            let objective = match effort_weight {
                Some(weight) => Objective::TimeEffort { weight },
                None => Objective::TotalDuration,
            };
            optimize(
                request,
                &OptimizeSettings {
                    objective,
                    ..OptimizeSettings::default()
                },
            )?
        }
    })
}

/// Parse a method name as the command line spells it.
///
/// # Errors
/// [`WaiterError::InvalidArgument`] naming the accepted spellings.
pub fn parse_method(name: &str) -> Result<Method> {
    match name {
        "minimum-time" => Ok(Method::MinimumTime),
        "divide-and-concur" => Ok(Method::DivideAndConcur),
        "optimize" => Ok(Method::Optimize),
        other => Err(WaiterError::InvalidArgument {
            name: "method",
            value: other.into(),
            reason: "expected minimum-time, divide-and-concur or optimize".into(),
        }),
    }
}

/// The `waiter profile --json` object.
pub fn profile_json(solution: &Solution) -> Value {
    let mut object = json!({
        "order": solution.profile.order(),
        "method": solution.method.name(),
        "duration": solution.duration(),
        "durations": solution.profile.durations(),
        "reached": {
            "velocity": solution.reached.velocity,
            "speed_up": solution.reached.speed_up,
            "braking": solution.reached.braking,
        },
    });
    if let (Some(iterations), Some(map)) = (solution.iterations, object.as_object_mut()) {
        map.insert("iterations".into(), json!(iterations));
    }
    object
}

/// Check a sampling rate.
///
/// # Errors
/// [`WaiterError::InvalidArgument`] unless finite and positive.
pub fn check_rate(rate: f64) -> Result<f64> {
    if rate.is_finite() && rate > 0.0 {
        Ok(rate)
    } else {
        Err(WaiterError::InvalidArgument {
            name: "rate",
            value: crate::error::short(rate),
            reason: "must be finite and > 0 (Hz)".into(),
        })
    }
}

/// Write the samples CSV of `profile` at `rate` Hz to `path`, atomically:
/// header `t,p,v,a,j` for order 3, `t,x0,...,xn` otherwise; one row at
/// `t = k / rate` for every `k / rate < duration`, then one at the end.
///
/// # Errors
/// [`WaiterError::InvalidArgument`] for a bad rate, [`WaiterError::Io`].
pub fn write_samples_csv(profile: &SCurve, rate: f64, path: &Path) -> Result<()> {
    check_rate(rate)?;
    // Count in floating point first: sample_count of an absurd rate or
    // duration must not reach the allocator.
    let wanted = profile.duration() * rate;
    if !(wanted.is_finite() && wanted < MAX_SAMPLES as f64) {
        return Err(WaiterError::InvalidArgument {
            name: "rate",
            value: crate::error::short(rate),
            reason: format!(
                "{wanted:.3e} samples of a {:.3e} s profile: at most {MAX_SAMPLES} are written",
                profile.duration()
            ),
        });
    }
    let count = profile
        .sample_count(rate)
        .map_err(waiter_mintime::MintimeError::from)?;
    let mut states = vec![State::default(); count];
    profile
        .sample_into(rate, &mut states)
        .map_err(waiter_mintime::MintimeError::from)?;
    let order = profile.order();
    write_atomically(path, |w: &mut dyn Write| {
        let err = write_error(path);
        let header = if order == 3 {
            "t,p,v,a,j".to_string()
        } else {
            let mut h = String::from("t");
            for k in 0..=order {
                h.push_str(&format!(",x{k}"));
            }
            h
        };
        writeln!(w, "{header}").map_err(&err)?;
        for state in &states {
            write!(w, "{}", state.time).map_err(&err)?;
            for value in state.values() {
                write!(w, ",{value}").map_err(&err)?;
            }
            writeln!(w).map_err(&err)?;
        }
        Ok(())
    })
}
