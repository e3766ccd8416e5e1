//! The pipeline (paper section IV): payload -> tray limits along each
//! segment -> minimum-time profiles -> the level tray path through the via
//! points, blended ([`crate::path`]) -> closed-loop resolved rate at 1 kHz
//! -> joint-velocity stream -> independent verification.

//!
//! The entry points: [`plan`], [`plan_scaled`], [`plan_fit`]. A level
//! request goes to [`crate::level`], a tilting one to
//! [`crate::tilt_search`]; the request and plan types are
//! [`crate::request`]'s, re-exported here.

pub use crate::level::start_of;
pub use crate::request::*;

use crate::error::{CheckFailure, Result, WaiterError};
use crate::robot::Robot;

/// Plan, generate and verify at the requested caps times `scale`.
///
/// # Errors
/// [`WaiterError::InvalidArgument`] / payload / planner / kinematics errors;
/// [`WaiterError::Verification`] naming the failed check, joint and tick.
pub fn plan_scaled(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
    scale: f64,
) -> Result<Plan> {
    request.validate()?;
    settings.validate()?;
    if let Some(mount) = request.tray.as_ref().and_then(|t| t.mount.as_ref()) {
        if !robot.is_mounted(mount) {
            return Err(WaiterError::InvalidArgument {
                name: "tray",
                value: format!("mount on `{}`", mount.tip),
                reason: "the robot's tray frame is not where the tray file mounts it: plan with \
                         `robot.with_mount(&mount)` (the command line does)"
                    .into(),
            });
        }
    }
    if let Some((joint, "velocity")) = robot.unknown_limit() {
        return Err(WaiterError::InvalidArgument {
            name: "urdf",
            value: format!("joint `{joint}` without a velocity limit"),
            reason: "a stream is checked against every joint's velocity limit: give the joint \
                     `<limit velocity=\"...\"/>` (> 0) in the URDF"
                .into(),
        });
    }
    if let Some((joint, what)) = robot.unknown_limit() {
        // a check that cannot be done is refused, never skipped
        return Err(WaiterError::InvalidArgument {
            name: "limits",
            value: format!("missing (joint `{joint}` has no {what} limit)"),
            reason: "a stream is checked against every joint's velocity, acceleration and jerk \
                     limits, and a URDF holds no acceleration or jerk limits: give them in a \
                     limits file (the format of robots/panda/limits.json)"
                .into(),
        });
    }
    if request.tilt.is_some() {
        return crate::tilt_search::plan_tilted(robot, request, settings, scale);
    }
    crate::level::plan_level(robot, request, settings, scale)
}

/// Plan at the requested caps.
///
/// # Errors
/// As [`plan_scaled`].
pub fn plan(robot: &Robot, request: &PlanRequest, settings: &PlanSettings) -> Result<Plan> {
    plan_scaled(robot, request, settings, 1.0)
}

/// The coarse scales `--fit` tries, largest first: 1, 0.95, ... 0.05.
pub fn fit_scales() -> impl Iterator<Item = f64> {
    (0..20).map(|i| 1.0 - 0.05 * i as f64)
}

/// Bisection steps `--fit` takes between the last failing and the first
/// passing coarse scale (the reported scale is within 0.05 / 2^8 = 2e-4
/// of the largest passing one, on the safe side).
pub const FIT_BISECTIONS: usize = 8;

/// `--fit`: the largest scale of the caps (velocity, accelerations, jerk)
/// at which every check passes, found on [`fit_scales`] and refined by
/// [`FIT_BISECTIONS`] bisections; `progress` is told each scale tried.
///
/// # Errors
/// [`WaiterError::FitFailed`] with the last failure; any non-verification
/// error at once.
pub fn plan_fit(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
    mut progress: impl FnMut(f64),
) -> Result<Plan> {
    if request.tilt.is_some() {
        // the tilting search already finds the fastest caps that verify
        progress(1.0);
        let level_request = PlanRequest {
            tilt: None,
            order: 3,
            ..request.clone()
        };
        let tilted = match plan_scaled(robot, request, settings, 1.0) {
            Ok(tilted) => tilted,
            // neither a tilting nor the level plan verifies at full caps:
            // the fitted level plan, if there is one
            Err(failure) if failure.exit_code() == crate::error::EXIT_INFEASIBLE => {
                let mut level =
                    plan_fit(robot, &level_request, settings, progress).map_err(|_| failure)?;
                if let Some(tilt) = request.tilt {
                    level.tilt_declined = Some(crate::tilt::TiltDeclined {
                        max_tilt_cap: tilt.max_tilt,
                        level_duration: level.path.duration(),
                        tilted_duration: f64::INFINITY,
                        evaluations: 0,
                        screened: 0,
                        pruned: 0,
                        search_ticks: 0,
                        search_cut: false,
                    });
                }
                return Ok(level);
            }
            Err(other) => return Err(other),
        };
        let Some(report) = tilted.tilt.clone() else {
            return Ok(tilted); // the level plan at full caps won
        };
        if report.level_duration.is_some() {
            return Ok(tilted);
        }
        // The level tray does not verify at full caps: its fitted plan is
        // the one to beat, so that --tilt is never slower than without.
        return match plan_fit(robot, &level_request, settings, progress) {
            Ok(mut level) if level.duration() < tilted.duration() => {
                level.tilt_declined = Some(crate::tilt::TiltDeclined {
                    max_tilt_cap: report.max_tilt_cap,
                    level_duration: level.path.duration(),
                    tilted_duration: tilted.path.duration(),
                    evaluations: report.evaluations,
                    screened: report.screened,
                    pruned: report.pruned,
                    search_ticks: report.search_ticks,
                    search_cut: report.search_cut,
                });
                Ok(level)
            }
            Ok(level) => {
                let mut tilted = tilted;
                if let Some(report) = tilted.tilt.as_mut() {
                    report.level_duration = Some(level.duration());
                }
                Ok(tilted)
            }
            Err(_) => Ok(tilted),
        };
    }
    let mut last = None;
    let mut smallest = 1.0;
    let mut failing = None;
    for scale in fit_scales() {
        progress(scale);
        smallest = scale;
        match plan_scaled(robot, request, settings, scale) {
            Ok(mut passing) => {
                if let Some(mut bad) = failing {
                    let mut good = scale;
                    for _ in 0..FIT_BISECTIONS {
                        let mid = 0.5 * (good + bad);
                        progress(mid);
                        match plan_scaled(robot, request, settings, mid) {
                            Ok(plan) => {
                                good = mid;
                                passing = plan;
                            }
                            Err(WaiterError::Verification(_)) => bad = mid,
                            Err(other) => return Err(other),
                        }
                    }
                }
                return Ok(passing);
            }
            Err(WaiterError::Verification(failure)) => {
                last = Some(failure);
                failing = Some(scale);
            }
            Err(other) => return Err(other),
        }
    }
    Err(WaiterError::FitFailed {
        smallest,
        last: last.unwrap_or(CheckFailure {
            check: "fit",
            joint: None,
            tick: 0,
            value: 0.0,
            limit: 0.0,
            segment: None,
            object: None,
            share: None,
        }),
    })
}
