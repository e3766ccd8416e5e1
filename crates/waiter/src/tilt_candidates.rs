//! The tilting search's candidates (issue 25): each screened on the arm's
//! linearization along the last streamed one ([`crate::tilt_screen`]), the
//! line searches over the snap and the crackle that screening makes cheap,
//! and the full stream and verification ([`crate::level`]) of the ones
//! the search keeps. [`crate::tilt_search`] walks the compensations and
//! jerks over them.

use crate::error::{Result, WaiterError};
use crate::request::{Plan, PlanRequest, PlanSettings, TiltCaps};
use crate::robot::Robot;
use crate::tilt::{Binding, Tilt, JOINT_USAGE_TARGET, TILT_SEARCH_TICKS};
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

/// The base is streamed again at a cold search's snap when the two snaps
/// differ by more than this ratio: 1.15 (the screen's error grows with the
/// distance from the base, about 1% at 1.8x).
const REBASE_RATIO: f64 = 1.15;

/// A cap raised must shorten the path by this share to count (1e-4, a
/// tenth of a tick over a second): a cap
/// that no longer binds stops growing.
pub(crate) const DURATION_GAIN: f64 = 1e-4;

/// The largest joint usage of a verified plan (velocity, acceleration,
/// jerk), with what and which joint.
pub(crate) fn joint_binding(plan: &Plan) -> Binding {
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
/// Turns of the crackle and snap line searches at one jerk: 3.
const CAP_ROUNDS: usize = 3;

/// What a candidate's ticks cost against [`TILT_SEARCH_TICKS`].
#[derive(Clone, Copy, Debug, PartialEq)]
enum Charge {
    /// Screened: [`SCREEN_TICKS_PER_STREAMED`] ticks count as one.
    Screen,
    /// Streamed as a base.
    Stream,
    /// Streamed and verified as the search's answer: from the whole
    /// budget, [`SEARCH_SHARE`] of it being the search's.
    Verify,
}

/// The share of [`TILT_SEARCH_TICKS`] the search's screens and bases may
/// use: 0.75. The rest is kept to stream and verify what they found, so a
/// search that spends its share still verifies its best candidate.
const SEARCH_SHARE: f64 = 0.75;

/// Screened ticks that cost one streamed tick against the budget: 8 (a
/// screened tick is a pose and a product, a streamed one a kinematics, a
/// factorisation and its verification).
const SCREEN_TICKS_PER_STREAMED: f64 = 8.0;

/// One candidate screened on the linearization: its caps, its path's
/// duration (s) and its predicted joint usage.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Screened {
    /// Its caps.
    pub caps: TiltCaps,
    /// Its path's duration (s).
    pub duration: f64,
    /// Its predicted joint usage.
    pub usage: JointUsage,
}

impl Screened {
    /// Shorter than `than` by more than [`DURATION_GAIN`].
    pub fn faster(&self, than: &Screened) -> bool {
        self.duration < than.duration * (1.0 - DURATION_GAIN)
    }
}

/// Which predicted usages a line search holds to the search's joint share ([`Tilt::joint_share`]).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Held {
    /// Velocity and acceleration: what the snap moves.
    Motion,
    /// Jerk: what the crackle moves.
    Jerk,
}

impl Held {
    fn usage(self, u: &JointUsage) -> f64 {
        match self {
            Held::Motion => u.motion(),
            Held::Jerk => u.by_quantity[2],
        }
    }
}

/// The search's state: the base it screens on, what it has screened, its
/// counts and budget.
pub(crate) struct Search<'a> {
    robot: &'a Robot,
    request: &'a PlanRequest,
    settings: &'a PlanSettings,
    scale: f64,
    /// The share of every joint limit a candidate may use
    /// ([`Tilt::joint_share`]).
    pub target: f64,
    limits: Vec<waiter_kinematics::JointLimits>,
    /// The arm's resolved rate along the last streamed candidate; `None`
    /// before the first.
    base: Option<Linearization>,
    /// The caps of the base's stream.
    base_caps: Option<TiltCaps>,
    /// Candidates streamed (and verified).
    pub evaluations: usize,
    /// Candidates screened on the linearization.
    pub screened: usize,
    /// Bases streamed without verification.
    pub rebased: usize,
    /// What the current base screened, by caps (a line search comes back
    /// to its bracket's ends).
    seen: Vec<Screened>,
    pub last_failure: Option<WaiterError>,
    /// Ticks streamed or screened so far.
    pub ticks: usize,
    /// The search has used [`TILT_SEARCH_TICKS`]: every further candidate
    /// is skipped.
    pub exhausted: bool,
}

impl<'a> Search<'a> {
    /// A search for `request` at `scale` (the settings' redundancy is the
    /// stream's).
    pub fn new(
        robot: &'a Robot,
        request: &'a PlanRequest,
        settings: &'a PlanSettings,
        scale: f64,
    ) -> Self {
        Self {
            robot,
            request,
            settings,
            scale,
            target: request
                .tilt
                .map_or(JOINT_USAGE_TARGET, |t| t.joint_share)
                .min(settings.verify.joint_share),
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
        }
    }

    /// The path stage of `caps`; `None` when no profile meets them or the
    /// candidate does not fit in what is left of [`TILT_SEARCH_TICKS`].
    fn stage(
        &mut self,
        caps: &TiltCaps,
        charge: Charge,
    ) -> Result<Option<crate::level::PathStage>> {
        if self.exhausted && charge != Charge::Verify {
            return Ok(None);
        }
        // the search may use its share of the budget; the rest is kept for
        // streaming and verifying what it found
        let budget = TILT_SEARCH_TICKS as f64
            * match charge {
                Charge::Verify => 1.0,
                Charge::Screen | Charge::Stream => SEARCH_SHARE,
            };
        let stage = match crate::level::path_stage(self.robot, self.request, self.scale, Some(caps))
        {
            Ok(stage) => stage,
            Err(WaiterError::Mintime(_)) => return Ok(None),
            Err(other) => return Err(other),
        };
        let ticks = (stage.path.duration() * self.settings.rate).ceil();
        // a screened tick costs a fraction of a streamed one
        let cost = match charge {
            Charge::Screen => (ticks / SCREEN_TICKS_PER_STREAMED).ceil(),
            Charge::Stream | Charge::Verify => ticks,
        };
        if !(cost.is_finite() && self.ticks as f64 + cost <= budget) {
            self.exhausted = true;
            return Ok(None);
        }
        self.ticks += cost as usize;
        Ok(Some(stage))
    }

    /// Stream and verify `caps` in full, recording the arm's resolved rate
    /// along it as the new base: the plan when it verifies with every joint
    /// within the search's joint share ([`Tilt::joint_share`]).
    pub fn stream(&mut self, caps: &TiltCaps) -> Result<Option<Plan>> {
        let Some(stage) = self.stage(caps, Charge::Verify)? else {
            return Ok(None);
        };
        self.evaluations += 1;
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
                if joints.usage <= self.target {
                    Ok(Some(plan))
                } else {
                    self.last_failure =
                        Some(WaiterError::Verification(crate::error::CheckFailure {
                            check: "joint usage target",
                            joint: joints.joint,
                            tick: 0,
                            value: joints.usage,
                            limit: self.target,
                            segment: None,
                            object: None,
                            share: None,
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

    /// The reference the stream of `caps` follows, from its path stage.
    fn reference<'s>(
        &self,
        caps: &TiltCaps,
        stage: &'s crate::level::PathStage,
    ) -> Result<crate::verify::Reference<'s>> {
        Ok(crate::level::stream_reference(
            self.request,
            self.settings,
            Some(caps),
            &stage.start_frame,
            &stage.objects,
            &stage.limit_settings,
            &stage.path,
        )?
        .0)
    }

    /// Stream `caps` (not verified) as the new base.
    fn rebase(&mut self, caps: &TiltCaps) -> Result<()> {
        let Some(stage) = self.stage(caps, Charge::Stream)? else {
            return Ok(());
        };
        let reference = self.reference(caps, &stage)?;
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
    pub fn screen(&mut self, caps: &TiltCaps) -> Result<Option<Screened>> {
        if self.base.is_none() {
            self.rebase(caps)?;
            if self.base.is_none() {
                return Ok(None);
            }
        }
        if let Some(found) = self.seen.iter().find(|s| s.caps == *caps) {
            return Ok(Some(*found));
        }
        let Some(stage) = self.stage(caps, Charge::Screen)? else {
            return Ok(None);
        };
        self.screened += 1;
        let reference = self.reference(caps, &stage)?;
        let Some(base) = self.base.as_ref() else {
            return Ok(None);
        };
        let usage = screen(base, &reference, &self.limits, SCREEN_STOP);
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
    /// the search's joint share ([`Tilt::joint_share`]) on the usages `held`, from `x0`: grown (or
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
        let target = self.target;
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
                    let grow =
                        step(ug, 1.0 + LINE_TOLERANCE).clamp(1.0 + 2.0 * LINE_TOLERANCE, 4.0);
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
    /// when it is far from it ([`REBASE_RATIO`]); warm, the snap at the warm
    /// crackle. Then, in up to [`CAP_ROUNDS`] turns, the crackle at that
    /// snap ([`Held::Jerk`]) and the snap at that crackle
    /// ([`Held::Motion`]). The shortest candidate with every usage within
    /// the share; `None` when there is none.
    pub fn best_at(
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
                match self.largest(s.min(snap_cap), snap_cap, &at, Held::Motion)? {
                    Some((snap, _)) => (snap, c),
                    None => return Ok(None),
                }
            }
        };
        // Each cap held to what it moves: the crackle to the joints' jerk,
        // the snap to their velocity and acceleration (a lower snap can
        // raise the jerk's peak: the crackle's ramps then meet), in turns
        // until the snap settles. A candidate counts with every usage
        // within the share.
        let target = self.target;
        let within = move |c: &Screened| c.usage.usage <= target;
        let mut best: Option<Screened> = None;
        let keep = |found: Screened, best: &mut Option<Screened>| {
            if within(&found) && best.is_none_or(|b| found.faster(&b)) {
                *best = Some(found);
            }
        };
        let (mut snap, mut crackle) = (snap, crackle0);
        for _ in 0..CAP_ROUNDS {
            let at_snap = |c: f64| with(snap, c);
            let Some((c, found)) = self.largest(crackle, crackle_cap, &at_snap, Held::Jerk)? else {
                break;
            };
            crackle = c;
            keep(found, &mut best);
            let at_crackle = |s: f64| with(s, crackle);
            let Some((s, found)) = self.largest(snap, snap_cap, &at_crackle, Held::Motion)? else {
                break;
            };
            keep(found, &mut best);
            let settled = (s / snap - 1.0).abs() < LINE_TOLERANCE && within(&found);
            snap = s;
            if settled {
                break;
            }
        }
        Ok(best)
    }
}
