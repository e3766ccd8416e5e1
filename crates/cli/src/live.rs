//! `waiter simulate` (a plan against a simulated arm, open and closed loop)
//! and `waiter track` (the closed loop as a line protocol for robot
//! bridges). Both plan first, with every option of `waiter plan`.

use std::io::{BufRead, Write};

use clap::Args;
use serde_json::{json, Map, Value};
use waiter::error::{Result, WaiterError};
use waiter::simulate::{simulate, Event, Push, SimulationSettings};
use waiter::track::{Tracker, TrackerSettings};

use crate::args::{parse_list, planned_with, Numbers, PlanArgs};
use waiter::task::point;

/// A joint command below this (rad/s) counts as still when standard input
/// ends: the tracker's hold on a reached target leaves about 1e-13.
const STILL: f64 = 1e-9;

/// ... and below this once the answer says `done` (the tray within 1 mm of
/// the end): the last commands settle the last micrometres (2.3e-4 rad/s
/// at the first `done` of the default plan, 4.5e-6 for 0.23 s after),
/// about a millimetre per second at the tray at most, which a bridge that
/// stops at `done` need not be warned about.
const SETTLING: f64 = 1e-3;

/// `waiter simulate` options.
#[derive(Args, Clone, Debug)]
pub struct SimulateArgs {
    /// The move, as for `waiter plan` (`--json` prints the reports).
    #[command(flatten)]
    pub plan: PlanArgs,
    /// First-order lag of each joint's velocity (s; 0 = none) [default: 0.02].
    #[arg(long, allow_negative_numbers = true)]
    pub lag: Option<f64>,
    /// Drop every N-th cycle: the arm keeps the previous command (0 = none)
    /// [default: 100].
    #[arg(long, value_parser = crate::args::parse_count, allow_negative_numbers = true)]
    pub drop_every: Option<usize>,
    /// When a bump hits (s since the first command).
    #[arg(long, allow_negative_numbers = true)]
    pub push_at: Option<f64>,
    /// The bump: a sudden offset of one joint (rad).
    #[arg(long, allow_negative_numbers = true)]
    pub push: Option<f64>,
    /// The joint it moves (1-based) [default: 1].
    #[arg(long, value_parser = crate::args::parse_count, allow_negative_numbers = true)]
    pub push_joint: Option<usize>,
    /// Stop safely at this time (s; closed loop).
    #[arg(long, allow_negative_numbers = true)]
    pub stop_at: Option<f64>,
    /// Re-target at this time (s; closed loop) ...
    #[arg(long, allow_negative_numbers = true)]
    pub retarget_at: Option<f64>,
    /// ... to rest at DX,DY[,DZ] from the start tray position (m), on the
    /// current line of motion.
    #[arg(long, value_parser = parse_list, allow_hyphen_values = true)]
    pub to: Option<Numbers>,
    /// How long to go on after the plan's stream ends (s) [default: 1.5].
    #[arg(long, allow_negative_numbers = true)]
    pub settle: Option<f64>,
    /// The arm's lag the closed loop leads (s): set it to `--lag` to track
    /// with a model of the simulated arm (a tilting plan delays its
    /// reference by it; see `waiter track`) [default: 0, the commands
    /// judged as an arm without lag runs them].
    #[arg(long, allow_negative_numbers = true)]
    pub arm_lag: Option<f64>,
}

impl SimulateArgs {
    /// The simulation these options describe.
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] for an option without its partner
    /// (`--push` without `--push-at`, `--retarget-at` without `--to`), two
    /// events, or a joint out of range (the values themselves are checked
    /// by [`SimulationSettings::validate`]).
    pub fn settings(&self) -> Result<SimulationSettings> {
        let missing = |name: &'static str, with: &str| {
            Err(WaiterError::InvalidArgument {
                name,
                value: "missing".into(),
                reason: format!("is needed with {with}"),
            })
        };
        let push = match (self.push_at, self.push) {
            (Some(at), Some(angle)) => {
                let joint = self.push_joint.unwrap_or(1);
                if joint == 0 {
                    return Err(WaiterError::InvalidArgument {
                        name: "--push-joint",
                        value: "0".into(),
                        reason: "joints count from 1".into(),
                    });
                }
                Some(Push {
                    at,
                    joint: joint - 1,
                    angle,
                })
            }
            (None, None) if self.push_joint.is_none() => None,
            (Some(_), None) => return missing("--push", "--push-at"),
            _ => return missing("--push-at", "--push or --push-joint"),
        };
        let event = match (self.stop_at, self.retarget_at, &self.to) {
            (None, None, None) => None,
            (Some(at), None, None) => Some(Event::Stop { at }),
            (None, Some(at), Some(to)) => Some(Event::Retarget {
                at,
                to: point(&to.0, "--to")?,
            }),
            (None, Some(_), None) => return missing("--to", "--retarget-at"),
            (None, None, Some(_)) => return missing("--retarget-at", "--to"),
            _ => {
                return Err(WaiterError::InvalidArgument {
                    name: "--stop-at",
                    value: "with --retarget-at".into(),
                    reason: "one event per run: a stop or a re-target".into(),
                })
            }
        };
        let defaults = SimulationSettings::default();
        let lag = self.lag.unwrap_or(defaults.lag);
        Ok(SimulationSettings {
            lag,
            // an arm without lag that holds a command for a cycle steps its
            // velocity at once (a doubled acceleration for one tick), which
            // no arm does: drops by default only with a lag longer than a
            // period (one as short is reached within the period, as none:
            // `--lag 0.001` with drops tipped the block in both loops)
            drop_every: self.drop_every.unwrap_or(
                if lag > 1.0 / waiter::plan::PlanSettings::default().rate {
                    defaults.drop_every
                } else {
                    0
                },
            ),
            push,
            event,
            settle: self.settle.unwrap_or(defaults.settle),
            tracker: TrackerSettings {
                arm_lag: self.arm_lag.unwrap_or(0.0),
                ..TrackerSettings::default()
            },
        })
    }
}

/// Run `waiter simulate`.
///
/// # Errors
/// `simulate` warns when `--arm-lag` exceeds the simulated `--lag` by more
/// than this factor.
pub const OVER_LEAD: f64 = 2.0;

/// Every [`WaiterError`] of planning and simulation.
pub fn run_simulate(args: &SimulateArgs) -> Result<()> {
    // with --json a failure before the reports is a JSON answer too
    let prepared = (|| {
        refuse_unused(&args.plan, "simulate", true)?;
        let settings = args.settings()?;
        let (robot, plan) = planned_with(&args.plan, true)?;
        if let Some(p) = settings.push.filter(|p| p.joint >= plan.dof()) {
            return Err(WaiterError::InvalidArgument {
                name: "--push-joint",
                value: (p.joint + 1).to_string(),
                reason: format!("the arm has joints 1 to {}", plan.dof()),
            });
        }
        let modelled = settings.tracker.arm_lag;
        // (a value the tracker refuses is refused, not warned about)
        if settings.tracker.validate().is_ok()
            && modelled > plan.period
            && modelled > OVER_LEAD * settings.lag
        {
            // (a model longer than the arm's lag over-leads: 0.5 s through
            // a 0.02 s lag took the default tilted plan to 0.86, and a
            // bumped default plan through no lag to 1.11 at 0.02 s)
            eprintln!(
                "waiter: warning: --arm-lag {} s is more than {OVER_LEAD} times the simulated \
                 --lag {} s: a lag model longer than the arm's over-leads it (see docs/cli.md)",
                waiter::error::short(modelled),
                waiter::error::short(settings.lag)
            );
        }
        let open = simulate(&robot, &plan, &settings, false)?;
        let closed = simulate(&robot, &plan, &settings, true)?;
        Ok((settings, plan, open, closed))
    })();
    let (settings, plan, open, closed) = match prepared {
        Ok(reports) => reports,
        Err(e) => {
            if args.plan.json {
                outln!("{}", crate::args::error_json(&e));
            }
            return Err(e);
        }
    };
    let mut value = json!({
        "plan": {"duration": plan.duration(), "ticks": plan.ticks()},
        "arm": {
            "lag": settings.lag,
            "drop_every": settings.drop_every,
            "push": settings.push.map(|p| json!({"at": p.at, "joint": p.joint + 1, "angle": p.angle})),
        },
        "open": open,
        "closed": closed,
    });
    if args.plan.json {
        let verdict = judge(&open, &closed);
        if let (Err(e), Some(map)) = (&verdict, value.as_object_mut()) {
            map.insert("error".into(), json!(crate::flags::message(e)));
            map.insert("exit_status".into(), json!(e.exit_code()));
        }
        outln!("{value}");
        return verdict;
    }
    let mm = |x: f64| format!("{:.3} mm", x * 1e3);
    let opt_mm = |x: Option<f64>| x.map_or("-".to_string(), mm);
    outln!(
        "plan             {:.3} s, {} ticks",
        plan.duration(),
        plan.ticks()
    );
    if let Some(declined) = &plan.tilt_declined {
        // (`plan --tilt` says why at length)
        outln!(
            "tilt             not used: the level plan is at least as fast ({:.3} s of profile)",
            declined.level_duration
        );
    }
    outln!("                 open loop       closed loop");
    for (name, o, c) in [
        (
            "largest error",
            mm(open.max_path_error_m),
            mm(closed.max_path_error_m),
        ),
        (
            "final error",
            mm(open.final_path_error_m),
            mm(closed.final_path_error_m),
        ),
        (
            "from the target",
            mm(open.final_target_error_m),
            mm(closed.final_target_error_m),
        ),
        (
            "at the bump",
            opt_mm(open.path_error_at_push_m),
            opt_mm(closed.path_error_at_push_m),
        ),
        (
            "0.2 s after on",
            opt_mm(open.max_path_error_after_recovery_m),
            opt_mm(closed.max_path_error_after_recovery_m),
        ),
        ("back in 1 mm", back(&open), back(&closed)),
        ("settled in 1 mm", settled(&open), settled(&closed)),
        (
            "tipping usage",
            format!("{:.3}", open.payload.max_tipping_usage),
            format!("{:.3}", closed.payload.max_tipping_usage),
        ),
        (
            "payload",
            verdict(open.payload.stable).into(),
            verdict(closed.payload.stable).into(),
        ),
        ("most loaded", most_loaded(&open), most_loaded(&closed)),
        (
            "joint acc/jerk",
            format!(
                "{:.2} / {:.2}",
                open.joint_acceleration_usage, open.joint_jerk_usage
            ),
            format!(
                "{:.2} / {:.2}",
                closed.joint_acceleration_usage, closed.joint_jerk_usage
            ),
        ),
    ] {
        // (a row for a tray's objects only)
        if name == "most loaded" && plan.carried.len() < 2 {
            continue;
        }
        outln!("{name:16} {o:15} {c}");
    }
    if let Some(why) = closed.stopped_itself {
        outln!("closed loop: the tracker stopped on its own ({why})");
    }
    // (kept, but beyond what the tracker was shown to keep: said)
    let used = closed
        .payload
        .max_tipping_usage
        .max(closed.payload.max_sliding_usage.unwrap_or(0.0));
    if used > waiter::simulate::KEPT_USAGE && used <= 1.0 {
        outln!(
            "closed loop: the payload reached {used:.3} of its limits, above the {} the \
             tracker keeps to through its tested disturbances{}",
            waiter::simulate::KEPT_USAGE,
            closed.filter.map_or(String::new(), |f| format!(
                " (its filter predicted {:.3})",
                f.max_tipping_usage
            ))
        );
    }
    if let Some(m) = closed.maneuver {
        outln!(
            "{:16} at {:.3} s: {:.3} s, {:.4} m, ends {} off",
            m.kind,
            m.start_time,
            m.duration,
            m.distance,
            mm(m.end_error_m)
        );
    }
    for report in [&open, &closed] {
        if let Some(at) = report.payload.lifts_off_at_s {
            outln!(
                "{} loop: the payload lifts off at {at:.3} s (tipping usage {:.3} while it pressed)",
                report.mode,
                report.payload.max_tipping_usage
            );
        }
    }
    judge(&open, &closed)
}

/// Exit 3 when a loop loses the payload, or the closed loop ends off its
/// target (the open loop has no feedback: its final error is reported,
/// not judged).
fn judge(open: &waiter::simulate::LoopReport, closed: &waiter::simulate::LoopReport) -> Result<()> {
    let lost: Vec<String> = [open, closed]
        .into_iter()
        .filter(|r| !r.payload.stable)
        .map(|report| {
            let how = match report.payload.lifts_off_at_s {
                Some(at) => format!("lifts off at {at:.3} s"),
                None => format!(
                    "tips or slides (tipping usage {:.3}{})",
                    report.payload.max_tipping_usage,
                    report
                        .payload
                        .max_sliding_usage
                        .map_or(String::new(), |s| format!(", sliding usage {s:.3}"))
                ),
            };
            let which: Vec<String> = report
                .objects
                .iter()
                .filter(|o| !o.payload.stable)
                .map(|o| format!("`{}`", o.name))
                .collect();
            let what = if report.objects.len() > 1 {
                format!("the tray ({} going)", which.join(", "))
            } else {
                "the payload".into()
            };
            format!("{} loop: {what} {how}", report.mode)
        })
        .collect();
    if !lost.is_empty() {
        return Err(WaiterError::Unsafe(lost.join("; ")));
    }
    let off = closed
        .final_reference_error_m
        .max(closed.final_target_error_m);
    // (a stop the tracker made on its own may still end on the target: a
    // tilting plan's stop slows along its own path, and near its end
    // reaches it)
    if let Some(why) = closed
        .stopped_itself
        .filter(|_| off > waiter::track::DONE_TOLERANCE)
    {
        return Err(WaiterError::Unsafe(format!(
            "closed loop: ends {:.3} mm from its target: {why}",
            closed.final_target_error_m * 1e3
        )));
    }
    if !closed.done || off > waiter::track::DONE_TOLERANCE {
        return Err(WaiterError::Unsafe(format!(
            "closed loop: ends {:.3} mm off its target (tolerance {} mm)",
            off * 1e3,
            waiter::track::DONE_TOLERANCE * 1e3
        )));
    }
    Ok(())
}

/// `waiter plan`'s output options mean nothing to `simulate` and `track`
/// (no stream is written; `track` answers on standard output): refused,
/// not ignored.
fn refuse_unused(plan: &PlanArgs, command: &str, json: bool) -> Result<()> {
    let unused = if plan.out.is_some() {
        Some("--out")
    } else if plan.format != "csv" {
        Some("--format")
    } else if plan.json && !json {
        Some("--json")
    } else {
        None
    };
    match unused {
        Some(flag) => Err(WaiterError::InvalidArgument {
            name: flag,
            value: "given".into(),
            reason: format!(
                "`waiter {command}` writes no stream file{}: drop {flag}",
                if json {
                    ""
                } else {
                    " and answers each line on standard output"
                }
            ),
        }),
        None => Ok(()),
    }
}

/// When a bumped loop was back within 1 mm of its path.
fn back(report: &waiter::simulate::LoopReport) -> String {
    match (report.path_error_at_push_m, report.back_within_1mm_after_s) {
        (None, _) => "-".into(),
        (Some(_), None) => "never".into(),
        // back, but not for good: say so (the row below says how far)
        (Some(_), Some(_)) if report.final_path_error_m > 1e-3 => "then left".into(),
        (Some(_), Some(s)) => format!("{s:.3} s"),
    }
}

/// When a bumped loop was back within 1 mm of its path for good.
fn settled(report: &waiter::simulate::LoopReport) -> String {
    match (
        report.path_error_at_push_m,
        report.settled_within_1mm_after_s,
    ) {
        (None, _) => "-".into(),
        (Some(_), None) => "never".into(),
        (Some(_), Some(s)) => format!("{s:.3} s"),
    }
}

/// The object of the largest usage (tipping or sliding) and that usage:
/// `-` for a plan of one payload.
fn most_loaded(report: &waiter::simulate::LoopReport) -> String {
    if report.objects.len() < 2 {
        return "-".into();
    }
    let load = |p: &waiter::simulate::PayloadReport| {
        p.max_tipping_usage.max(p.max_sliding_usage.unwrap_or(0.0))
    };
    report
        .objects
        .iter()
        .max_by(|a, b| load(&a.payload).total_cmp(&load(&b.payload)))
        .map_or("-".into(), |o| {
            format!("{} {:.3}", o.name, load(&o.payload))
        })
}

fn verdict(stable: bool) -> &'static str {
    if stable {
        "stays put"
    } else {
        "tips or slides"
    }
}

/// `waiter track` options: the move, as for `waiter plan`.
#[derive(Args, Clone, Debug)]
pub struct TrackArgs {
    /// The move, as for `waiter plan`.
    #[command(flatten)]
    pub plan: PlanArgs,
    /// The time constant of the arm's first-order velocity lag (s), which
    /// the filter judges and the commands lead (a tilting plan delays its
    /// reference by it instead; measure it on your arm: a longer one than
    /// the arm has over-leads)
    /// [default: 0, an arm that runs its commands as it differentiates them].
    #[arg(long, allow_negative_numbers = true)]
    pub arm_lag: Option<f64>,
}

/// One request line of `waiter track`, parsed.
struct Request {
    t: f64,
    q: Vec<f64>,
    stop: bool,
    target: Option<[f64; 3]>,
}

/// The keys of a JSON object, in order, repeats kept (serde_json's `Map`
/// keeps the last of a repeated key: `{"t": 0.5, "t": 0.001}` read as one
/// `t`, and a bridge's bug went unseen).
struct Keys(Vec<String>);

impl<'de> serde::Deserialize<'de> for Keys {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Keys;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> std::result::Result<Keys, A::Error> {
                let mut keys = Vec::new();
                while let Some(key) = map.next_key::<String>()? {
                    map.next_value::<serde::de::IgnoredAny>()?;
                    keys.push(key);
                }
                Ok(Keys(keys))
            }
        }
        d.deserialize_map(Visit)
    }
}

fn parse_request(line: &str, dof: usize) -> std::result::Result<Request, String> {
    let value: Value = serde_json::from_str(line).map_err(|e| format!("not JSON: {e}"))?;
    let object: &Map<String, Value> = value.as_object().ok_or("not a JSON object")?;
    let Keys(keys) = serde_json::from_str(line).map_err(|e| format!("not JSON: {e}"))?;
    if let Some((_, key)) = keys
        .iter()
        .enumerate()
        .find(|(i, k)| keys[..*i].contains(k))
    {
        return Err(format!("field {key:?} given twice (each field once)"));
    }
    for key in object.keys() {
        if !["t", "q", "stop", "target"].contains(&key.as_str()) {
            return Err(format!(
                "unknown field {key:?} (expected t, q, stop, target)"
            ));
        }
    }
    let number = |v: &Value, what: &str| {
        v.as_f64()
            .ok_or_else(|| format!("{what} must be a number, got {v}"))
    };
    let t = number(object.get("t").ok_or("missing \"t\" (s)")?, "t")?;
    let q = match object.get("q") {
        None => return Err("missing \"q\" (an array of joint positions, rad)".into()),
        Some(v) => v
            .as_array()
            .ok_or_else(|| format!("q must be an array of joint positions (rad), got {v}"))?,
    };
    let q = q
        .iter()
        .enumerate()
        .map(|(i, v)| number(v, &format!("q[{i}]")))
        .collect::<std::result::Result<Vec<f64>, String>>()?;
    if q.len() != dof {
        return Err(format!("q has {} values, the robot {dof} joints", q.len()));
    }
    let stop = match object.get("stop") {
        None => false,
        Some(v) => v.as_bool().ok_or("stop must be true or false")?,
    };
    let target = match object.get("target") {
        None => None,
        Some(v) => {
            let values = v
                .as_array()
                .ok_or("target must be [dx, dy] or [dx, dy, dz] (m)")?
                .iter()
                .enumerate()
                .map(|(i, x)| number(x, &format!("target[{i}]")))
                .collect::<std::result::Result<Vec<f64>, String>>()?;
            Some(point(&values, "target").map_err(|e| e.to_string())?)
        }
    };
    if stop && target.is_some() {
        return Err("a line asks for a stop or a target, not both".into());
    }
    Ok(Request { t, q, stop, target })
}

/// Run `waiter track`: plan, then answer each request line on standard
/// input with one line of joint velocities, flushed at once.
///
/// # Errors
/// Every [`WaiterError`] of planning; [`WaiterError::Io`] when standard
/// input or output fails. A bad line is answered with an error line, and
/// the stream goes on.
pub fn run_track(args: &TrackArgs) -> Result<()> {
    refuse_unused(&args.plan, "track", false)?;
    let (robot, plan) = planned_with(&args.plan, true)?;
    let settings = TrackerSettings {
        arm_lag: args.arm_lag.unwrap_or(0.0),
        ..TrackerSettings::default()
    };
    let mut tracker = Tracker::new(&robot, &plan, settings)?;
    eprintln!(
        "waiter track: planned {:.3} s ({} ticks); reading {{\"t\": s, \"q\": [..]}} lines",
        plan.duration(),
        plan.ticks()
    );
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut dq = vec![0.0; plan.dof()];
    let io = |source: std::io::Error| WaiterError::Io {
        path: "standard output".into(),
        action: "write",
        source,
    };
    let mut moving = false;
    for (number, line) in stdin.lock().lines().enumerate() {
        let line = line.map_err(|source| WaiterError::Io {
            path: "standard input".into(),
            action: "read",
            source,
        })?;
        if line.trim().is_empty() {
            continue;
        }
        let answer = match parse_request(&line, plan.dof()) {
            Err(reason) => braking(&mut tracker, reason, number + 1, &mut dq),
            Ok(request) => answer(&mut tracker, &request, &mut dq)
                .unwrap_or_else(|e| braking(&mut tracker, e.to_string(), number + 1, &mut dq)),
        };
        let done = answer["done"] == true;
        let still = if done { SETTLING } else { STILL };
        moving = dq.iter().any(|v| v.is_nan() || v.abs() > still);
        writeln!(out, "{answer}").map_err(io)?;
        out.flush().map_err(io)?;
    }
    if moving {
        // the bridge stopped asking while the arm was being commanded
        eprintln!(
            "waiter track: standard input ended while the last command was moving the arm \
             (the last dq was not zero)"
        );
    }
    Ok(())
}

/// The answer to a line that cannot be used: the error, and the
/// tracker's braking command (the motion then comes to rest).
fn braking(tracker: &mut Tracker, reason: String, line: usize, dq: &mut [f64]) -> Value {
    let braked = tracker.brake(dq).is_ok();
    if !braked {
        dq.iter_mut().for_each(|v| *v = 0.0);
    }
    json!({"error": reason, "line": line, "dq": dq, "done": false, "braking": true})
}

fn answer(tracker: &mut Tracker, request: &Request, dq: &mut [f64]) -> Result<Value> {
    let mut refused = None;
    let maneuver = if request.stop {
        Some(("stop", tracker.stop(request.t)?))
    } else if let Some(to) = request.target {
        // refused: the motion goes on unchanged, and the answer says why
        // (named as asked, from the start tray position)
        match tracker.retarget_from_start(request.t, to, "target") {
            Ok(m) => Some(("retarget", m)),
            Err(e @ (WaiterError::Refused { .. } | WaiterError::InvalidArgument { .. })) => {
                refused = Some(e.to_string());
                None
            }
            Err(e) => return Err(e),
        }
    } else {
        None
    };
    let status = tracker.step(request.t, &request.q, dq)?;
    let mut value = json!({
        "dq": dq,
        "done": status.done,
        "filter": {
            "mode": status.filter.mode,
            "scale": status.filter.scale,
            "tipping_usage": status.filter.tipping_usage,
            "sliding_usage": status.filter.sliding_usage,
            "joint_usage": status.filter.joint_usage,
            "admitted": status.filter.admitted,
        },
    });
    if let Some(map) = value.as_object_mut() {
        if let Some((kind, m)) = maneuver {
            map.insert(
                kind.into(),
                json!({"duration": m.duration, "distance": m.distance}),
            );
        }
        if let Some(reason) = refused {
            map.insert("error".into(), reason.into());
            map.insert("refused".into(), true.into());
        }
        if let Some(why) = status.stopped_itself {
            map.insert("stopped_itself".into(), why.into());
        }
    }
    Ok(value)
}
