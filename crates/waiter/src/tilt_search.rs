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
use crate::tilt_screen::{screen, JointUsage, Linearization};

/// The most halvings (or doublings) of a cap in search of one that
/// verifies (or fails).
const HALVINGS: usize = 12;

/// A screen stops once a predicted usage passes this share of a limit:
/// a candidate that far over is out, and its line search needs only to
/// know that.
const SCREEN_STOP: f64 = 2.0;

/// A line search ends when its bracket is this narrow (relative): 0.5%.
const LINE_TOLERANCE: f64 = 0.005;

/// The most candidates one line search screens.
const LINE_SCREENS: usize = 12;

/// Screen-and-stream rounds at the end: the shortest candidate streamed
/// and verified, screened again about it when it fails.
const VERIFY_ROUNDS: usize = 4;

/// The base is streamed again at a cold search's snap when the two snaps
/// differ by more than this ratio: 1.15 (the screen's error grows with the
/// distance from the base, about 1% at 1.8x).
const REBASE_RATIO: f64 = 1.15;

/// A verified candidate whose joints have more than this share of their
/// limits left below [`JOINT_USAGE_TARGET`] is screened again about (it is
/// the base now, so the screen is exact there): 0.3%.
const VERIFIED_SLACK: f64 = 0.003;

/// The share a failing candidate's snap and crackle are lowered to when
/// what failed is not a joint limit (the screen predicts only those).
const LOWERED: f64 = 0.7;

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

/// One candidate screened on the linearization: its caps, its path's
/// duration (s) and its predicted joint usage.
#[derive(Clone, Copy, Debug)]
struct Screened {
    caps: TiltCaps,
    duration: f64,
    usage: JointUsage,
}

impl Screened {
    /// Shorter than `than` by more than [`DURATION_GAIN`].
    fn faster(&self, than: &Screened) -> bool {
        self.duration < than.duration * (1.0 - DURATION_GAIN)
    }
}

/// Which predicted usages a line search holds to [`JOINT_USAGE_TARGET`].
#[derive(Clone, Copy, Debug, PartialEq)]
enum Held {
    /// Velocity and acceleration: what the snap moves.
    Motion,
    /// Jerk: what the crackle moves.
    Jerk,
    /// Velocity, acceleration and jerk.
    All,
}

impl Held {
    fn usage(self, u: &JointUsage) -> f64 {
        match self {
            Held::Motion => u.motion(),
            Held::Jerk => u.by_quantity[2],
            Held::All => u.usage,
        }
    }
}

struct Search<'a> {
    robot: &'a Robot,
    request: &'a PlanRequest,
    settings: &'a PlanSettings,
    scale: f64,
    limits: Vec<waiter_kinematics::JointLimits>,
    /// The arm's resolved rate along the last streamed candidate; `None`
    /// before the first.
    base: Option<Linearization>,
    /// The caps of the base's stream.
    base_caps: Option<TiltCaps>,
    /// Candidates streamed (and verified).
    evaluations: usize,
    /// Candidates screened on the linearization.
    screened: usize,
    /// Bases streamed without verification.
    rebased: usize,
    /// What the current base screened, by caps (a line search comes back
    /// to its bracket's ends).
    seen: Vec<Screened>,
    last_failure: Option<WaiterError>,
    /// Ticks streamed or screened so far.
    ticks: usize,
    /// The search has used [`TILT_SEARCH_TICKS`]: every further candidate
    /// is skipped.
    exhausted: bool,
}

impl Search<'_> {
    /// The path stage of `caps`; `None` when no profile meets them or the
    /// candidate does not fit in what is left of [`TILT_SEARCH_TICKS`].
    fn stage(&mut self, caps: &TiltCaps) -> Result<Option<crate::level::PathStage>> {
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
        Ok(Some(stage))
    }

    /// Stream and verify `caps` in full, recording the arm's resolved rate
    /// along it as the new base: the plan when it verifies with every joint
    /// within [`JOINT_USAGE_TARGET`].
    fn stream(&mut self, caps: &TiltCaps) -> Result<Option<Plan>> {
        let Some(stage) = self.stage(caps)? else {
            return Ok(None);
        };
        self.evaluations += 1;
        if std::env::var("TILT_DEBUG").is_ok() {
            eprintln!("STREAM k={} j={:.3} s={:.3} c={:.1}", caps.compensation, caps.jerk, caps.higher[0], caps.higher[1]);
        }
        let mut base = Linearization::new(self.limits.len());
        let result = crate::level::plan_from_stage(
            self.robot,
            self.request,
            self.settings,
            self.scale,
            Some(caps),
            stage,
            Some(&mut base),
        );
        if base.len() > 0 {
            self.base = Some(base);
            self.base_caps = Some(*caps);
            self.seen.clear();
        }
        match result {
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

    /// Stream `caps` (not verified) as the new base.
    fn rebase(&mut self, caps: &TiltCaps) -> Result<()> {
        let Some(stage) = self.stage(caps)? else {
            return Ok(());
        };
        let (reference, _) = crate::level::stream_reference(
            self.request,
            self.settings,
            Some(caps),
            &stage.start_frame,
            &stage.balance,
            &stage.limit_settings,
            &stage.first_horizontal,
            &stage.path,
        )?;
        let mut base = Linearization::new(self.limits.len());
        crate::level::generate(
            self.robot.working_chain(),
            &stage.start,
            &reference,
            self.settings,
            Some(&mut base),
        )?;
        self.rebased += 1;
        if base.len() > 0 {
            self.base = Some(base);
            self.base_caps = Some(*caps);
            self.seen.clear();
        }
        Ok(())
    }

    /// The candidate `caps` screened on the base (streamed first when there
    /// is none yet); `None` when no profile meets the caps or the budget is
    /// spent.
    fn screen(&mut self, caps: &TiltCaps) -> Result<Option<Screened>> {
        if self.base.is_none() {
            self.rebase(caps)?;
            if self.base.is_none() {
                return Ok(None);
            }
        }
        if let Some(found) = self.seen.iter().find(|s| s.caps == *caps) {
            return Ok(Some(*found));
        }
        let Some(stage) = self.stage(caps)? else {
            return Ok(None);
        };
        self.screened += 1;
        let (reference, _) = crate::level::stream_reference(
            self.request,
            self.settings,
            Some(caps),
            &stage.start_frame,
            &stage.balance,
            &stage.limit_settings,
            &stage.first_horizontal,
            &stage.path,
        )?;
        let base = self.base.as_ref().expect("a base");
        let usage = screen(base, &reference, &self.limits, SCREEN_STOP);
        if std::env::var("TILT_DEBUG").is_ok() {
            eprintln!("SCREEN k={} j={:.3} s={:.3} c={:.1} T={:.5} u={:.4} {:?}", caps.compensation, caps.jerk, caps.higher[0], caps.higher[1], stage.path.duration(), usage.usage, usage.by_quantity);
        }
        let found = Screened {
            caps: *caps,
            duration: stage.path.duration(),
            usage,
        };
        self.seen.push(found);
        Ok(Some(found))
    }

    /// The largest value `x` of one cap (`caps_at(x)` the candidate, `x`
    /// within `ceiling`) whose candidate screens within
    /// [`JOINT_USAGE_TARGET`] on the usages `held`, from `x0`: grown (or
    /// shrunk) by the usage's ratio to the target until it is bracketed,
    /// then by regula falsi on a log-log scale to within
    /// [`LINE_TOLERANCE`]. Growing stops where the cap no longer shortens
    /// the path. `None` when nothing down to `x0 / 2^HALVINGS` screens
    /// within.
    fn largest(
        &mut self,
        x0: f64,
        ceiling: f64,
        caps_at: &dyn Fn(f64) -> TiltCaps,
        held: Held,
    ) -> Result<Option<(f64, Screened)>> {
        let target = JOINT_USAGE_TARGET;
        let floor = x0 / f64::powi(2.0, HALVINGS as i32);
        let mut good: Option<(f64, Screened)> = None;
        let mut bad: Option<(f64, f64)> = None;
        // the last two screened (x, usage), for the usage's slope
        let mut last: [Option<(f64, f64)>; 2] = [None, None];
        let mut x = x0.min(ceiling);
        for _ in 0..LINE_SCREENS {
            let here = self.screen(&caps_at(x))?;
            match here {
                Some(found) => {
                    let u = held.usage(&found.usage);
                    last = [last[1], Some((x, u))];
                    if u <= target {
                        match &good {
                            // the cap no longer shortens the path
                            Some((gx, g)) if x > *gx && !found.faster(g) => break,
                            Some((gx, _)) if x <= *gx => {}
                            _ => good = Some((x, found)),
                        }
                    } else if bad.is_none_or(|(bx, _)| x < bx) {
                        bad = Some((x, u));
                    }
                }
                None => {
                    if self.exhausted {
                        break;
                    }
                    if bad.is_none_or(|(bx, _)| x < bx) {
                        bad = Some((x, f64::INFINITY));
                    }
                }
            }
            // the usage's exponent in x from the last two screens (1 when
            // they do not tell: a power law through the origin)
            let exponent = match last {
                [Some((x1, u1)), Some((x2, u2))]
                    if u1.is_finite() && u2.is_finite() && u1 > 0.0 && u2 > 0.0 =>
                {
                    let e = (u2 / u1).ln() / (x2 / x1).ln();
                    if e.is_finite() && e > 0.05 {
                        e.min(20.0)
                    } else {
                        1.0
                    }
                }
                _ => 1.0,
            };
            // aim just past the target, so the next screen brackets it
            let step = |u: f64, past: f64| (target * past / u).powf(1.0 / exponent);
            x = match (&good, bad) {
                (Some((gx, g)), Some((bx, ub))) => {
                    if bx / gx < 1.0 + LINE_TOLERANCE {
                        break;
                    }
                    let ug = held.usage(&g.usage).max(1e-12);
                    let share = if ub.is_finite() && ub > ug {
                        ((target / ug).ln() / (ub / ug).ln()).clamp(0.15, 0.85)
                    } else {
                        0.5
                    };
                    gx * (bx / gx).powf(share)
                }
                (Some((gx, g)), None) => {
                    if *gx >= ceiling {
                        break;
                    }
                    let ug = held.usage(&g.usage).max(1e-12);
                    let grow = step(ug, 1.0 + LINE_TOLERANCE).clamp(1.0 + 2.0 * LINE_TOLERANCE, 4.0);
                    (gx * grow).min(ceiling)
                }
                (None, Some((bx, ub))) => {
                    if bx <= floor {
                        break;
                    }
                    let shrink = if ub.is_finite() {
                        step(ub, 1.0 - LINE_TOLERANCE)
                    } else {
                        0.5
                    };
                    bx * shrink.clamp(0.25, 1.0 - 2.0 * LINE_TOLERANCE)
                }
                (None, None) => break,
            };
        }
        Ok(good)
    }

    /// The shortest candidate screened at the template's jerk and
    /// compensation. Cold (no `warm` `[snap, crackle]`): the snap with the
    /// crackle tied to it (the snap reached in one tick, [`Held::Motion`]),
    /// from the default growth `J^2 / A`; the base is streamed again there
    /// when it is far from it ([`REBASE_RATIO`]). Then the crackle at that
    /// snap ([`Held::Jerk`]) and the snap again at that crackle
    /// ([`Held::All`]); warm, the snap at the warm crackle first.
    fn best_at(
        &mut self,
        template: &TiltCaps,
        acceleration: f64,
        tilt: &Tilt,
        warm: Option<[f64; 2]>,
    ) -> Result<Option<Screened>> {
        let rate = self.settings.rate;
        let snap_cap = tilt.snap.unwrap_or(f64::INFINITY);
        let crackle_cap = tilt.crackle.unwrap_or(f64::INFINITY);
        let with = |snap: f64, crackle: f64| TiltCaps {
            higher: [snap, crackle],
            ..*template
        };
        let (snap, crackle0) = match warm {
            None => {
                let s0 = (template.jerk * template.jerk / acceleration).min(snap_cap);
                let tied = |s: f64| with(s, (s * rate).min(crackle_cap));
                let Some((snap, found)) = self.largest(s0, snap_cap, &tied, Held::Motion)? else {
                    return Ok(None);
                };
                let far = self.base_caps.is_none_or(|b| {
                    (found.caps.higher[0] / b.higher[0]).max(b.higher[0] / found.caps.higher[0])
                        > REBASE_RATIO
                        || b.compensation != found.caps.compensation
                });
                if far {
                    self.rebase(&found.caps)?;
                }
                (snap, (snap * rate).min(crackle_cap))
            }
            Some([s, c]) => {
                let at = |x: f64| with(x, c);
                match self.largest(s.min(snap_cap), snap_cap, &at, Held::All)? {
                    Some((snap, _)) => (snap, c),
                    None => return Ok(None),
                }
            }
        };
        let at_snap = |c: f64| with(snap, c);
        let Some((crackle, mut best)) = self.largest(crackle0, crackle_cap, &at_snap, Held::Jerk)?
        else {
            return Ok(None);
        };
        let at_crackle = |s: f64| with(s, crackle);
        if let Some((_, found)) = self.largest(snap, snap_cap, &at_crackle, Held::All)? {
            if found.faster(&best) || held_over(&best) {
                best = found;
            }
        }
        Ok((!held_over(&best)).then_some(best))
    }
}

/// A screened candidate over [`JOINT_USAGE_TARGET`] on some joint.
fn held_over(candidate: &Screened) -> bool {
    candidate.usage.usage > JOINT_USAGE_TARGET
}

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
        limits: robot
            .working_chain()
            .joints()
            .iter()
            .map(|j| j.limits)
            .collect(),
        base: None,
        base_caps: None,
        evaluations: 0,
        screened: 0,
        rebased: 0,
        seen: Vec::new(),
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
    // Its path stage only: the level plan is streamed and verified when it
    // is the answer.
    let level_request = PlanRequest {
        tilt: None,
        order: 3,
        ..request.clone()
    };
    let level_time = crate::level::path_stage(robot, &level_request, scale, None)
        .map_or(f64::INFINITY, |stage| stage.path.duration());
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
    let mut best: Option<Screened> = None;
    let better = |here: &Screened, best: &Option<Screened>| best.is_none_or(|b| here.faster(&b));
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
            // walked on while no slower: a jerk that does not bind gives the
            // same path, and a lower one may free the joints
            match search.best_at(&template, acceleration, &tilt, warm)? {
                Some(here) if better(&here, &best_here) => {
                    warm = Some(here.caps.higher);
                    best_here = Some(here);
                }
                Some(here)
                    if best_here
                        .is_some_and(|b| here.duration <= b.duration * (1.0 + DURATION_GAIN)) => {}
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
        let template = TiltCaps {
            higher: [0.0; 2],
            ..tried.caps
        };
        let acceleration = gravity * tried.caps.load_angle.tan();
        candidate = match search.stream(&tried.caps)? {
            Some(plan) => {
                let slack = JOINT_USAGE_TARGET - joint_binding(&plan).usage;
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
    let tilted_wins = verified
        .as_ref()
        .is_some_and(|(_, b)| b.path.duration() < level_time * (1.0 - DURATION_GAIN));
    // the level plan, streamed and verified only when it is the answer
    let mut level_verifies = level_time.is_finite();
    if !tilted_wins {
        let level = crate::level::plan_level(robot, &level_request, caller_settings, scale);
        level_verifies = level.is_ok();
        if let Ok(mut plan) = level {
            plan.tilt_declined = Some(TiltDeclined {
                max_tilt_cap: tilt.max_tilt,
                level_duration: plan.path.duration(),
                tilted_duration: verified
                    .as_ref()
                    .map_or(bounds_seen, |(_, b)| b.path.duration()),
                evaluations: search.evaluations,
                screened: search.screened,
                pruned,
                search_ticks: search.ticks,
                search_cut: search.exhausted,
            });
            return Ok(plan);
        }
    }
    let Some((caps, mut plan)) = verified else {
        return Err(search.last_failure.unwrap_or(WaiterError::InvalidArgument {
            name: "tilt",
            value: crate::error::short(tilt.max_tilt),
            reason: "no tilting plan was tried".into(),
        }));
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
