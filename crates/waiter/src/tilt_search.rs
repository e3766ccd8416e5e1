//! The tilting tray's planner, a layer above the level planner
//! ([`crate::level`]): the minimum-time search over the tilt's
//! compensation, jerk share and higher caps against the robot's limits
//! (issue 15), each candidate bounded from below by its path's duration
//! before it is streamed and verified. The tilt's geometry and settings
//! are [`crate::tilt`]'s.

use crate::error::{Result, WaiterError};
use crate::request::{Plan, PlanRequest, PlanSettings, Redundancy, TiltCaps};
use crate::robot::Robot;
use crate::tilt::*;

/// The snap grid's ratio: sqrt(2).
const SNAP_STEP: f64 = std::f64::consts::SQRT_2;

/// Bisections of the snap on either side of the best grid point (to
/// within `2^(1/8)`, 9%).
const SNAP_REFINEMENTS: usize = 2;

/// The most halvings (or doublings) of a cap in search of one that
/// verifies (or fails).
const HALVINGS: usize = 12;

/// A cap raised must shorten the path by this share to count (1e-4, a
/// tenth of a tick over a second): a cap
/// that no longer binds stops growing.
const DURATION_GAIN: f64 = 1e-4;

/// The largest joint usage of a verified plan (velocity, acceleration,
/// jerk), with what and which joint.
fn joint_binding(plan: &Plan) -> Binding {
    let usage = &plan.verification.joint_limit_usage;
    let mut best = Binding {
        constraint: "joint velocity".into(),
        joint: None,
        usage: 0.0,
    };
    for (name, values) in [
        ("joint velocity", &usage.velocity),
        ("joint acceleration", &usage.acceleration),
        ("joint jerk", &usage.jerk),
    ] {
        for (i, &u) in values.iter().enumerate() {
            if u > best.usage {
                best = Binding {
                    constraint: name.into(),
                    joint: Some(i + 1),
                    usage: u,
                };
            }
        }
    }
    best
}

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

struct Search<'a> {
    robot: &'a Robot,
    request: &'a PlanRequest,
    settings: &'a PlanSettings,
    scale: f64,
    evaluations: usize,
    last_failure: Option<WaiterError>,
    /// Ticks streamed and verified so far.
    ticks: usize,
    /// The search has used [`TILT_SEARCH_TICKS`]: every further candidate
    /// is skipped.
    exhausted: bool,
}

impl Search<'_> {
    /// The verified plan at `caps` with every joint within
    /// [`JOINT_USAGE_TARGET`]; `None` when it fails verification, or when
    /// the candidate does not fit in what is left of
    /// [`TILT_SEARCH_TICKS`].
    fn try_caps(&mut self, caps: &TiltCaps) -> Result<Option<Plan>> {
        if self.exhausted {
            return Ok(None);
        }
        let stage = match crate::level::path_stage(self.robot, self.request, self.scale, Some(caps))
        {
            Ok(stage) => stage,
            Err(WaiterError::Mintime(_)) => return Ok(None),
            Err(other) => return Err(other),
        };
        let ticks = (stage.path.duration() * self.settings.rate).ceil();
        if !(ticks.is_finite() && self.ticks as f64 + ticks <= TILT_SEARCH_TICKS as f64) {
            self.exhausted = true;
            return Ok(None);
        }
        self.ticks += ticks as usize;
        self.evaluations += 1;
        match crate::level::plan_from_stage(
            self.robot,
            self.request,
            self.settings,
            self.scale,
            Some(caps),
            stage,
        ) {
            Ok(plan) => {
                let joints = joint_binding(&plan);
                if joints.usage <= JOINT_USAGE_TARGET {
                    Ok(Some(plan))
                } else {
                    self.last_failure =
                        Some(WaiterError::Verification(crate::error::CheckFailure {
                            check: "joint usage target",
                            joint: joints.joint,
                            tick: 0,
                            value: joints.usage,
                            limit: JOINT_USAGE_TARGET,
                            segment: None,
                        }));
                    Ok(None)
                }
            }
            Err(WaiterError::Verification(failure)) => {
                self.last_failure = Some(WaiterError::Verification(failure));
                Ok(None)
            }
            Err(other) => Err(other),
        }
    }

    /// The shortest verified plan at snap `snap` over the crackle: the
    /// largest crackle that verifies, from `crackle` (halved until one
    /// verifies), doubled while it shortens the path, then bisected on a
    /// log scale below the first failure. `None` when no crackle down to
    /// `crackle / 2^HALVINGS` verifies.
    fn best_crackle(
        &mut self,
        template: &TiltCaps,
        snap: f64,
        crackle: f64,
        limit: Option<f64>,
    ) -> Result<Option<(TiltCaps, Plan)>> {
        let mut trial = TiltCaps {
            higher: [snap, limit.map_or(crackle, |l| crackle.min(l))],
            ..*template
        };
        let mut best = None;
        for _ in 0..HALVINGS {
            if let Some(plan) = self.try_caps(&trial)? {
                best = Some((trial, plan));
                break;
            }
            trial.higher[1] *= 0.5;
        }
        let Some(mut best) = best else {
            return Ok(None);
        };
        let mut good = best.0.higher[1];
        let mut bad = None;
        for _ in 0..HALVINGS {
            let next = limit.map_or(good * 2.0, |l| (good * 2.0).min(l));
            if next <= good {
                break;
            }
            trial.higher[1] = next;
            match self.try_caps(&trial)? {
                Some(plan) if faster(&plan, &best.1) => {
                    good = next;
                    best = (trial, plan);
                }
                Some(_) => break, // no faster: the crackle no longer binds
                None => {
                    bad = Some(next);
                    break;
                }
            }
        }
        if let Some(mut bad) = bad {
            for _ in 0..TILT_BISECTIONS {
                let mid = (good * bad).sqrt();
                trial.higher[1] = mid;
                match self.try_caps(&trial)? {
                    Some(plan) => {
                        good = mid;
                        if faster(&plan, &best.1) {
                            best = (trial, plan);
                        }
                    }
                    None => bad = mid,
                }
            }
        }
        Ok(Some(best))
    }
}

/// `plan` is shorter than `than` by more than [`DURATION_GAIN`].
fn faster(plan: &Plan, than: &Plan) -> bool {
    plan.path.duration() < than.path.duration() * (1.0 - DURATION_GAIN)
}

impl Search<'_> {
    /// The shortest verified plan at the template's jerk and compensation:
    /// the snap on a geometric grid ([`SNAP_STEP`]) from the default growth
    /// `J^2 / A` (halved until some crackle verifies), each snap with its
    /// best crackle ([`Search::best_crackle`]); up while the path gets
    /// shorter, else down, then bisected between the best snap and its
    /// neighbours.
    fn best_snap(
        &mut self,
        template: &TiltCaps,
        acceleration: f64,
        tilt: &Tilt,
    ) -> Result<Option<(TiltCaps, Plan)>> {
        let ratio = template.jerk / acceleration;
        let start = template.jerk * ratio;
        let mut snap = tilt.snap.map_or(start, |s| s.min(start));
        let mut crackle = snap * ratio;
        let mut here: Option<(TiltCaps, Plan)> = None;
        for _ in 0..HALVINGS {
            if let Some(found) = self.best_crackle(template, snap, crackle, tilt.crackle)? {
                crackle = found.0.higher[1];
                here = Some(found);
                break;
            }
            snap *= 0.5;
            crackle *= 0.25;
        }
        let Some(mut here) = here else {
            return Ok(None);
        };
        let capped = |s: f64| tilt.snap.map_or(s, |cap| s.min(cap));
        let (mut below, mut above) = (None, None);
        for up in [true, false] {
            for _ in 0..HALVINGS {
                let next = capped(if up {
                    snap * SNAP_STEP
                } else {
                    snap / SNAP_STEP
                });
                if next == snap {
                    break;
                }
                match self.best_crackle(template, next, crackle, tilt.crackle)? {
                    Some(found) if faster(&found.1, &here.1) => {
                        if up {
                            below = Some(snap);
                        } else {
                            above = Some(snap);
                        }
                        snap = next;
                        crackle = found.0.higher[1];
                        here = found;
                    }
                    _ => {
                        if up {
                            above = Some(next);
                        } else {
                            below = Some(next);
                        }
                        break;
                    }
                }
            }
            if below.is_some() {
                break; // it went up: no need to look down
            }
        }
        for side in [below, above] {
            let Some(mut other) = side else { continue };
            for _ in 0..SNAP_REFINEMENTS {
                let mid = (snap * other).sqrt();
                match self.best_crackle(template, mid, crackle, tilt.crackle)? {
                    Some(found) if faster(&found.1, &here.1) => {
                        other = snap;
                        snap = mid;
                        crackle = found.0.higher[1];
                        here = found;
                    }
                    _ => other = mid,
                }
            }
        }
        Ok(Some(here))
    }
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
    let balance = request.payload.balance(&settings)?;
    let g = settings.gravity;
    let tipping = balance
        .region()
        .lines()
        .iter()
        .map(|l| l.critical)
        .fold(f64::INFINITY, f64::min);
    let sliding = balance.friction().map_or(f64::INFINITY, |mu| mu * g);
    Ok(PAYLOAD_SHARE * (settings.margin * tipping.min(sliding) / g).atan())
}

/// Minimum time against the robot for a tilting tray (the request has
/// `tilt` set). For each compensation of [`COMPENSATIONS`] (or the one
/// asked for) and each jerk of [`JERK_SHARES`] times the jerk cap, the
/// snap and crackle are searched ([`Search::best_snap`]) for the shortest
/// plan that verifies with every joint within [`JOINT_USAGE_TARGET`]; the
/// shortest of all is kept, with its [`TiltReport`] and the level tray's
/// duration ([`plan_level_duration`]). The jerks are walked while they
/// gain (the first miss ends them), the compensations until two misses.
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
    let mut search = Search {
        robot,
        request,
        settings,
        scale,
        evaluations: 0,
        last_failure: None,
        ticks: 0,
        exhausted: false,
    };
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
    let level = level_plan(robot, request, caller_settings, scale);
    let level_time = level.as_ref().map_or(f64::INFINITY, |p| p.path.duration());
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
    let mut pruned = 0;
    let mut bounds_seen = f64::INFINITY;
    let mut best: Option<(TiltCaps, Plan)> = None;
    let better = |here: &(TiltCaps, Plan), best: &Option<(TiltCaps, Plan)>| {
        best.as_ref().is_none_or(|(_, b)| faster(&here.1, b))
    };
    let mut misses = 0;
    for &compensation in compensations {
        let angle = load_angle(tilt.max_tilt, compensation, residual);
        let acceleration = gravity * angle.tan();
        let mut best_here: Option<(TiltCaps, Plan)> = None;
        for share in JERK_SHARES {
            // the time to beat: the level plan's, or the best tilted one's
            let to_beat = best
                .as_ref()
                .map_or(level_time, |(_, b)| b.path.duration().min(level_time));
            let bound = match lower_bound(compensation, angle, jerk_cap * share) {
                Ok(bound) => bound,
                // caps no profile meets (a payload the angle cannot move)
                Err(e) if e.exit_code() == crate::error::EXIT_INVALID => return Err(e),
                Err(_) => f64::INFINITY,
            };
            bounds_seen = bounds_seen.min(bound);
            if bound >= to_beat * (1.0 - DURATION_GAIN) {
                // a lower jerk only lengthens the bound
                pruned +=
                    JERK_SHARES.len() - JERK_SHARES.iter().position(|&s| s == share).unwrap_or(0);
                break;
            }
            let template = TiltCaps {
                compensation,
                load_angle: angle,
                jerk: jerk_cap * share,
                higher: [0.0; 2],
            };
            match search.best_snap(&template, acceleration, &tilt)? {
                Some(here) if better(&here, &best_here) => best_here = Some(here),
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
    let tilted_wins = best
        .as_ref()
        .is_some_and(|(_, b)| b.path.duration() < level_time * (1.0 - DURATION_GAIN));
    if !tilted_wins {
        if let Ok(mut plan) = level {
            plan.tilt_declined = Some(TiltDeclined {
                max_tilt_cap: tilt.max_tilt,
                level_duration: plan.path.duration(),
                tilted_duration: best
                    .as_ref()
                    .map_or(bounds_seen, |(_, b)| b.path.duration()),
                evaluations: search.evaluations,
                pruned,
                search_ticks: search.ticks,
                search_cut: search.exhausted,
            });
            return Ok(plan);
        }
    }
    let Some((caps, mut plan)) = best else {
        return Err(search.last_failure.unwrap_or(WaiterError::InvalidArgument {
            name: "tilt",
            value: crate::error::short(tilt.max_tilt),
            reason: "no tilting plan was tried".into(),
        }));
    };
    plan.tilt = Some(TiltReport {
        max_tilt_cap: tilt.max_tilt,
        max_rad: plan.verification.max_tray_tilt_rad,
        level_duration: level.ok().map(|p| p.duration()),
        compensation: caps.compensation,
        acceleration: (gravity * caps.load_angle.tan()).min(request.accel.unwrap_or(f64::INFINITY)),
        jerk: caps.jerk,
        snap: caps.higher[0],
        crackle: caps.higher[1],
        binding: binding(&plan, request, jerk_cap),
        joint_binding: joint_binding(&plan),
        evaluations: search.evaluations,
        search_ticks: search.ticks,
        search_cut: search.exhausted,
    });
    Ok(plan)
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
