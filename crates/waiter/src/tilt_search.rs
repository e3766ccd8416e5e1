//! The tilting tray's planner, a layer above the level planner
//! ([`crate::level`]): the minimum-time search over the tilt's
//! compensation, jerk share and higher caps against the robot's limits
//! (issue 15), each candidate bounded from below by its path's duration,
//! screened rather than streamed (the `tilt_candidates` module, issue 25),
//! and only the winner streamed and verified. The tilt's geometry and
//! settings are [`crate::tilt`]'s.

use crate::error::{Result, WaiterError};
use crate::request::{Plan, PlanRequest, PlanSettings, Redundancy, TiltCaps};
use crate::robot::Robot;
use crate::tilt::*;
use crate::tilt_candidates::{joint_binding, Screened, Search, DURATION_GAIN};

/// Screen-and-stream rounds at the end: the shortest candidate streamed
/// and verified, screened again about it when it fails.
const VERIFY_ROUNDS: usize = 4;

/// A verified candidate whose joints have more than this share of their
/// limits left below [`JOINT_USAGE_TARGET`] is screened again about (it is
/// the base now, so the screen is exact there): 0.3%.
const VERIFIED_SLACK: f64 = 0.003;

/// The share a failing candidate's snap and crackle are lowered to when
/// what failed is not a joint limit (the screen predicts only those).
const LOWERED: f64 = 0.7;

/// The largest peak of profile layer `layer` (2 = acceleration, 3 =
/// jerk, 4 = snap) over the path's segments.
fn reached(plan: &Plan, layer: usize) -> f64 {
    plan.path
        .segments()
        .iter()
        .flat_map(|s| {
            let r = &s.solution.reached;
            [r.speed_up.get(layer - 2), r.braking.get(layer - 2)]
        })
        .flatten()
        .fold(0.0, |m: f64, &v| m.max(v))
}

/// The constraint closest to its limit, over the joints, the tilt cap, the
/// payload and the user's caps (the profile's peaks against them).
fn binding(plan: &Plan, request: &PlanRequest, jerk_cap: f64) -> Binding {
    let mut best = joint_binding(plan);
    let mut consider = |constraint: &str, usage: f64| {
        if usage > best.usage {
            best = Binding {
                constraint: constraint.into(),
                joint: None,
                usage,
            };
        }
    };
    if let Some(tilt) = &request.tilt {
        consider(
            "tray tilt",
            plan.verification.max_tray_tilt_rad / tilt.max_tilt,
        );
        if let Some(s) = tilt.snap {
            consider("snap cap", reached(plan, 4) / s);
        }
    }
    consider(
        "payload tipping",
        plan.verification.balance.max_tipping_usage / plan.verification.balance.bound,
    );
    consider("jerk cap", reached(plan, 3) / jerk_cap);
    let velocity = plan
        .path
        .segments()
        .iter()
        .map(|s| s.solution.reached.velocity)
        .fold(0.0, f64::max);
    consider("velocity cap", velocity / plan.velocity_cap);
    best
}

/// What one run of the search found: the verified winner (its caps and
/// plan), the candidates pruned by their bound, the smallest bound seen.
/// (The smallest bound is the best screened candidate's duration where the
/// search screened one: a tilting plan takes at least that long.)
type Outcome = (Option<(TiltCaps, Plan)>, usize, f64);

/// `plan` is shorter than `than` by more than [`DURATION_GAIN`].
fn faster(plan: &Plan, than: &Plan) -> bool {
    plan.path.duration() < than.path.duration() * (1.0 - DURATION_GAIN)
}

/// The angle of the load from the vertical (rad) a tray tilting by the
/// share `compensation` of it may allow: the tilt `k phi` within
/// `max_tilt` and what is left, `(1 - k) phi`, within `residual`.
pub fn load_angle(max_tilt: f64, compensation: f64, residual: f64) -> f64 {
    let tilt = max_tilt / compensation;
    if compensation < 1.0 {
        tilt.min(residual / (1.0 - compensation))
    } else {
        tilt
    }
}

/// The angle (rad) of the load from the tray normal the payload is left to
/// take when the tray tilts by less than the full load angle:
/// [`PAYLOAD_SHARE`] of `atan(r / g)`, `r` the smallest level-tray
/// acceleration that reaches the margin in any direction (tipping or
/// sliding).
///
/// # Errors
/// The payload's balance condition errors.
pub fn residual_angle(request: &PlanRequest) -> Result<f64> {
    let mut settings = waiter_stability::LimitSettings::default();
    if let Some(m) = request.margin {
        settings.margin = m;
    }
    // the payload, or the tightest of a tray's objects (each judged as
    // the plan judges it: a stack's lower object as the stack)
    let balances = match &request.tray {
        Some(tray) => tray
            .carried(&settings)?
            .into_iter()
            .map(|c| c.balance)
            .collect(),
        None => vec![request.payload.balance(&settings)?],
    };
    let g = settings.gravity;
    let smallest = balances
        .iter()
        .map(|b| crate::carried::smallest_limit(b, g))
        .fold(f64::INFINITY, f64::min);
    Ok(PAYLOAD_SHARE * (settings.margin * smallest / g).atan())
}

/// Minimum time against the robot for a tilting tray (the request has
/// `tilt` set). For each compensation of [`COMPENSATIONS`] (or the one
/// asked for) and each jerk of [`JERK_SHARES`] times the jerk cap, the
/// snap and crackle are line-searched on candidates screened on the arm's
/// linearization along a streamed one (the private `tilt_screen` and
/// `tilt_candidates` modules) for the shortest whose joints stay within the
/// tilt's `joint_share`; the shortest of all is streamed and verified
/// (screened again about it until it verifies), and kept with its
/// [`TiltReport`] and the level tray's duration. The jerks are walked while
/// no slower, the compensations until two misses; a candidate whose lower
/// bound does not beat the best so far is not searched. The level plan is
/// returned when the tilting one is not faster.
///
/// # Errors
/// [`WaiterError::InvalidArgument`] for a request without tilt or a
/// payload without parts; the last verification failure when no start
/// verifies (exit 3); any other planning error at once.
pub fn plan_tilted(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
    scale: f64,
) -> Result<Plan> {
    let tilt = request.tilt.ok_or_else(|| WaiterError::InvalidArgument {
        name: "tilt",
        value: "none".into(),
        reason: "plan_tilted needs a request with tilt".into(),
    })?;
    let jerk_cap = request.jerk * scale;
    let gravity = waiter_stability::LimitSettings::default().gravity;
    let residual = residual_angle(request)?;
    // the joints' limits share the rotation (unless the caller chose)
    let weighted = PlanSettings {
        redundancy: Some(settings.redundancy.unwrap_or(Redundancy::LimitWeighted)),
        ..*settings
    };
    let caller_settings = settings;
    let settings = &weighted;
    let mut search = Search::new(robot, request, settings, scale);
    let fixed = tilt.compensation.map(|k| [k]);
    let compensations: &[f64] = match &fixed {
        Some(k) => k,
        None => &COMPENSATIONS,
    };
    // The level tray first: a tilting candidate that cannot beat it is not
    // planned. A candidate's lower bound is the order-3 minimum time of
    // each segment at its caps (the velocity, the acceleration its load
    // angle allows, its jerk): an order-5 profile within the same caps is
    // a motion that problem admits, so it takes at least as long, and a
    // blended path at least as long as its longest segment.
    // (the level tray at the caller's settings: minimum-norm by default)
    // Its path stage only: the level plan is streamed and verified when it
    // is the answer.
    let level_request = PlanRequest {
        tilt: None,
        order: 3,
        ..request.clone()
    };
    let level_time = match crate::level::path_stage(robot, &level_request, scale, None) {
        Ok(stage) => {
            // a payload that refuses the move (known along another axis)
            // says so before any search
            for object in &stage.objects {
                object.first_limits(&stage.limit_settings)?;
            }
            stage.path.duration()
        }
        Err(e) if e.exit_code() == crate::error::EXIT_INVALID => return Err(e),
        Err(_) => f64::INFINITY,
    };
    let bound_request = PlanRequest {
        order: 3,
        ..request.clone()
    };
    let lower_bound = |compensation: f64, angle: f64, jerk: f64| -> Result<f64> {
        let caps = TiltCaps {
            compensation,
            load_angle: angle,
            jerk,
            higher: [0.0; 2],
        };
        let stage = crate::level::path_stage(robot, &bound_request, scale, Some(&caps))?;
        Ok(stage
            .path
            .segments()
            .iter()
            .map(|s| s.duration())
            .fold(0.0, f64::max))
    };
    // The search, against `level_time` (candidates whose bound cannot beat
    // it are not searched): the verified winner, the candidates pruned and
    // the smallest bound seen.
    let run = |search: &mut Search, level_time: f64| -> Result<Outcome> {
        let mut pruned = 0;
        let mut bounds_seen = f64::INFINITY;
        let mut best: Option<Screened> = None;
        let better =
            |here: &Screened, best: &Option<Screened>| best.is_none_or(|b| here.faster(&b));
        let mut misses = 0;
        let mut warm: Option<[f64; 2]> = None;
        for &compensation in compensations {
            let angle = load_angle(tilt.max_tilt, compensation, residual);
            let acceleration = gravity * angle.tan();
            let mut best_here: Option<Screened> = None;
            for share in JERK_SHARES {
                // the time to beat: the level plan's, or the best tilted one's
                let to_beat = best.map_or(level_time, |b| b.duration.min(level_time));
                let bound = match lower_bound(compensation, angle, jerk_cap * share) {
                    Ok(bound) => bound,
                    // caps no profile meets (a payload the angle cannot move)
                    Err(e) if e.exit_code() == crate::error::EXIT_INVALID => return Err(e),
                    Err(_) => f64::INFINITY,
                };
                bounds_seen = bounds_seen.min(bound);
                if bound >= to_beat * (1.0 - DURATION_GAIN) {
                    // a lower jerk only lengthens the bound
                    pruned += JERK_SHARES.len()
                        - JERK_SHARES.iter().position(|&s| s == share).unwrap_or(0);
                    break;
                }
                let template = TiltCaps {
                    compensation,
                    load_angle: angle,
                    jerk: jerk_cap * share,
                    higher: [0.0; 2],
                };
                // walked on while no slower: a jerk that does not bind gives the
                // same path, and a lower one may free the joints
                match search.best_at(&template, acceleration, &tilt, warm)? {
                    Some(here) if better(&here, &best_here) => {
                        warm = Some(here.caps.higher);
                        best_here = Some(here);
                    }
                    Some(here)
                        if best_here.is_some_and(|b| {
                            here.duration <= b.duration * (1.0 + DURATION_GAIN)
                        }) => {}
                    _ => {
                        if best_here.is_some() {
                            break;
                        }
                    }
                }
            }
            match best_here {
                Some(here) if better(&here, &best) => {
                    best = Some(here);
                    misses = 0;
                }
                _ => {
                    misses += 1;
                    if misses == 2 && best.is_some() {
                        break;
                    }
                }
            }
        }
        // The shortest screened candidate, streamed and verified in full; when
        // the stream's joints differ from the prediction, screened again about
        // it (it is now the base), and when something else fails (the payload,
        // the tilt), its caps lowered.
        let mut verified: Option<(TiltCaps, Plan)> = None;
        let mut candidate = best;
        for _ in 0..VERIFY_ROUNDS {
            let Some(tried) = candidate else { break };
            if tried.duration >= level_time * (1.0 - DURATION_GAIN) {
                break; // the level tray is faster: nothing to verify
            }
            let template = TiltCaps {
                higher: [0.0; 2],
                ..tried.caps
            };
            let acceleration = gravity * tried.caps.load_angle.tan();
            candidate = match search.stream(&tried.caps)? {
                Some(plan) => {
                    let slack = search.target - joint_binding(&plan).usage;
                    let improved = verified.as_ref().is_none_or(|(_, v)| faster(&plan, v));
                    if improved {
                        verified = Some((tried.caps, plan));
                    }
                    if !improved || slack < VERIFIED_SLACK {
                        break;
                    }
                    // verified with room left: screened again about it
                    search
                        .best_at(&template, acceleration, &tilt, Some(tried.caps.higher))?
                        .filter(|found| found.faster(&tried))
                }
                None => {
                    let joints = matches!(&search.last_failure,
                        Some(WaiterError::Verification(f)) if f.check.starts_with("joint"));
                    let again = if joints {
                        search.best_at(&template, acceleration, &tilt, Some(tried.caps.higher))?
                    } else {
                        None
                    };
                    match again {
                        Some(found) if found.caps != tried.caps => Some(found),
                        _ => {
                            let lowered = TiltCaps {
                                higher: tried.caps.higher.map(|h| h * LOWERED),
                                ..tried.caps
                            };
                            search.screen(&lowered)?
                        }
                    }
                }
            };
        }
        // no plan verified: the shortest a tilting one could be is the best
        // screened candidate's, or the bounds' where none was screened
        let shortest = match (&verified, best) {
            (None, Some(b)) => bounds_seen.max(b.duration),
            _ => bounds_seen,
        };
        Ok((verified, pruned, shortest))
    };
    let (mut verified, mut pruned, mut bounds_seen) = run(&mut search, level_time)?;
    let tilted_wins = verified
        .as_ref()
        .is_some_and(|(_, b)| b.path.duration() < level_time * (1.0 - DURATION_GAIN));
    // the level plan, streamed and verified only when it is the answer
    let mut level_verifies = level_time.is_finite();
    let mut level_failure = None;
    if !tilted_wins {
        match crate::level::plan_level(robot, &level_request, caller_settings, scale) {
            Ok(mut plan) => {
                plan.tilt_declined = Some(TiltDeclined {
                    max_tilt_cap: tilt.max_tilt,
                    level_duration: plan.path.duration(),
                    // the best verified one's; none verified: the bound or
                    // the best screened candidate, where the level tray beat
                    // it, else (one was faster, none verified) infinite
                    tilted_duration: match &verified {
                        Some((_, b)) => b.path.duration(),
                        None if bounds_seen >= level_time * (1.0 - DURATION_GAIN) => bounds_seen,
                        None => f64::INFINITY,
                    },
                    evaluations: search.evaluations,
                    screened: search.screened,
                    pruned,
                    search_ticks: search.ticks,
                    search_cut: search.exhausted,
                });
                return Ok(plan);
            }
            Err(failure) => {
                level_verifies = false;
                if verified.is_none() && level_time.is_finite() {
                    // The level tray does not verify at these caps, so it is
                    // no time to beat: the candidates it pruned are searched.
                    (verified, pruned, bounds_seen) = run(&mut search, f64::INFINITY)?;
                }
                level_failure = Some(failure);
            }
        }
    }
    let Some((caps, mut plan)) = verified else {
        // neither a tilting nor the level plan verifies: the level plan's
        // failure says why (the move unreachable, the arm's limits)
        return Err(level_failure.or(search.last_failure).unwrap_or(
            WaiterError::InvalidArgument {
                name: "max_tilt",
                value: crate::error::short(tilt.max_tilt),
                reason: format!(
                    "no tilting plan could be tried (the smallest bound {} s)",
                    crate::error::short(bounds_seen)
                ),
            },
        ));
    };
    plan.tilt = Some(TiltReport {
        max_tilt_cap: tilt.max_tilt,
        max_rad: plan.verification.max_tray_tilt_rad,
        level_duration: level_verifies.then(|| stream_duration(level_time, caller_settings.rate)),
        pruned,
        compensation: caps.compensation,
        acceleration: (gravity * caps.load_angle.tan()).min(request.accel.unwrap_or(f64::INFINITY)),
        jerk: caps.jerk,
        snap: caps.higher[0],
        crackle: caps.higher[1],
        binding: binding(&plan, request, jerk_cap),
        joint_binding: joint_binding(&plan),
        evaluations: search.evaluations,
        screened: search.screened,
        search_ticks: search.ticks,
        search_cut: search.exhausted,
    });
    Ok(plan)
}

/// The duration (s) of the stream of a path of `duration` (s) at `rate`
/// (Hz): the rest command, the path's ticks and two at rest, as
/// [`Plan::duration`] counts them.
fn stream_duration(duration: f64, rate: f64) -> f64 {
    let steps = (duration * rate - 1e-9).ceil().max(1.0);
    (steps + 2.0) * (1.0 / rate)
}

/// The same request planned with a level tray (order 3 as the paper plans
/// it), at the tilting search's settings.
fn level_plan(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
    scale: f64,
) -> Result<Plan> {
    let level = PlanRequest {
        tilt: None,
        order: 3,
        ..request.clone()
    };
    crate::level::plan_level(robot, &level, settings, scale)
}

/// The duration (s) of the same request planned with a level tray, for
/// comparison (order 3 as the paper plans it; `None` when a level tray
/// cannot do it).
pub fn plan_level_duration(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
) -> Option<f64> {
    level_plan(robot, request, settings, 1.0)
        .ok()
        .map(|p| p.duration())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tilt_screen::{screen, stream_usage, Linearization};

    /// The screen against the stream: a candidate's predicted joint usage
    /// on a base streamed at other caps, and its own stream's usage.
    #[test]
    fn the_screen_predicts_the_streamed_joint_usage() {
        let robot = Robot::panda().unwrap();
        let chain = robot.working_chain();
        let limits: Vec<_> = chain.joints().iter().map(|j| j.limits).collect();
        let request = PlanRequest {
            velocity: 1.0,
            jerk: 30.0,
            order: 5,
            tilt: Some(crate::tilt::Tilt::default()),
            ..PlanRequest::paper_default().unwrap()
        };
        let settings = PlanSettings {
            redundancy: Some(Redundancy::LimitWeighted),
            ..PlanSettings::default()
        };
        let residual = residual_angle(&request).unwrap();
        let caps = |k: f64, j: f64, s: f64, c: f64| TiltCaps {
            compensation: k,
            load_angle: load_angle(0.35, k, residual),
            jerk: j,
            higher: [s, c],
        };
        // streams `c` (recording into `record`) and screens it on `base`
        let run = |c: &TiltCaps,
                   base: Option<&Linearization>,
                   record: Option<&mut Linearization>| {
            let stage = crate::level::path_stage(&robot, &request, 1.0, Some(c)).unwrap();
            let (reference, _) = crate::level::stream_reference(
                &request,
                &settings,
                Some(c),
                &stage.start_frame,
                &stage.objects,
                &stage.limit_settings,
                &stage.path,
            )
            .unwrap();
            let predicted = base.map(|b| screen(b, &reference, &limits, f64::INFINITY));
            let (_, v) =
                crate::level::generate(chain, &stage.start, &reference, &settings, record).unwrap();
            (predicted, stream_usage(&v, &limits, reference.period))
        };
        let at = caps(1.0, 18.0, 140.0, 85_000.0);
        let mut base = Linearization::new(chain.dof());
        let (_, own) = run(&at, None, Some(&mut base));
        // exact at the base's own caps (the stream's feedback is in `n`)
        let (predicted, streamed) = run(&at, Some(&base), None);
        let predicted = predicted.unwrap();
        assert_eq!(streamed, own);
        assert!(
            (predicted.usage - own.usage).abs() < 1e-9,
            "{predicted:?} {own:?}"
        );
        assert!(own.usage > 0.9, "the base is near a joint limit: {own:?}");
        // within 1% of a limit near it, whatever moved: the snap, the
        // crackle, the jerk or the compensation
        let mut worst: f64 = 0.0;
        for other in [
            caps(1.0, 18.0, 120.0, 85_000.0),
            caps(1.0, 18.0, 165.0, 85_000.0),
            caps(1.0, 18.0, 140.0, 40_000.0),
            caps(1.0, 18.0, 140.0, 130_000.0),
            caps(1.0, 30.0, 140.0, 85_000.0),
            caps(1.0, 13.5, 140.0, 85_000.0),
            caps(0.8, 18.0, 140.0, 85_000.0),
        ] {
            let (predicted, streamed) = run(&other, Some(&base), None);
            let predicted = predicted.unwrap();
            for q in 0..3 {
                let error = (predicted.by_quantity[q] - streamed.by_quantity[q]).abs();
                worst = worst.max(error);
                assert!(
                    error < 0.01,
                    "{other:?} quantity {q}: {predicted:?} against {streamed:?}"
                );
            }
        }
        eprintln!("largest error of the screen near its base: {worst:.4} of a limit");
    }
}
