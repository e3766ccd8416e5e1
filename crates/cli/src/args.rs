//! Argument types and parsers shared by the `waiter` subcommands, and the
//! `plan` and `plot` runners (in the library target so they are tested
//! and documented).

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::Args;
use serde_json::{json, Value};
use waiter_mintime::LayerCaps;

use waiter::error::{Result, WaiterError};
use waiter::path::DEFAULT_BLEND;
use waiter::plan::{plan, plan_fit, PlanRequest, PlanSettings, DEFAULT_JERK, DEFAULT_VELOCITY};
use waiter::profile::parse_method;
use waiter::robot::Robot;
use waiter::stream::{write_stream, Format};
pub use waiter::summary::{path_json, plan_json};
use waiter::task::{point, Task};

/// A comma-separated list of numbers, as one option value.
#[derive(Clone, Debug, PartialEq)]
pub struct Numbers(pub Vec<f64>);

/// Parse `a,b,c` into numbers (`NaN` and `inf` parse; validation rejects
/// them with a typed error).
///
/// # Errors
/// A message naming the bad item.
pub fn parse_list(text: &str) -> std::result::Result<Numbers, String> {
    text.split(',')
        .map(|item| {
            item.trim()
                .parse::<f64>()
                .map_err(|_| format!("`{item}` is not a number"))
        })
        .collect::<std::result::Result<Vec<_>, _>>()
        .map(Numbers)
}

/// Parse a count (a whole number >= 0): a negative or fractional one is
/// named as such (clap's own message for `-1` was "unexpected argument").
///
/// # Errors
/// A message naming the value.
pub fn parse_count(text: &str) -> std::result::Result<usize, String> {
    let trimmed = text.trim();
    trimmed
        .parse::<usize>()
        .map_err(|_| match trimmed.parse::<f64>() {
            Ok(v) if v < 0.0 => format!("{trimmed} is negative: a whole number is needed"),
            Ok(v) if v.fract() == 0.0 => format!("{trimmed} is too large"),
            Ok(_) => format!("{trimmed} is not a whole number"),
            Err(_) => format!("`{trimmed}` is not a number"),
        })
}

/// Exactly `N` numbers for option `name`.
///
/// # Errors
/// [`WaiterError::InvalidArgument`].
pub fn fixed<const N: usize>(name: &'static str, values: &[f64]) -> Result<[f64; N]> {
    values.try_into().map_err(|_| WaiterError::InvalidArgument {
        name,
        value: format!("{values:?}"),
        reason: format!("expected {N} comma-separated numbers"),
    })
}

/// Parse `K=SPEEDUP,BRAKING`.
///
/// # Errors
/// [`WaiterError::InvalidArgument`] naming `--layer`.
pub fn parse_layer(spec: &str) -> Result<(usize, LayerCaps)> {
    let bad = || WaiterError::InvalidArgument {
        name: "--layer",
        value: spec.into(),
        reason: "expected K=SPEEDUP,BRAKING".into(),
    };
    let (k, caps) = spec.split_once('=').ok_or_else(bad)?;
    let k: usize = k.trim().parse().map_err(|_| bad())?;
    let values = parse_list(caps).map_err(|_| bad())?.0;
    let [speed_up, braking] = fixed::<2>("--layer", &values)?;
    Ok((k, LayerCaps { speed_up, braking }))
}

/// `--urdf FILE --base LINK --tip LINK [--limits FILE]` (the first three
/// together or none: the Panda).
#[derive(Args, Clone, Debug, Default)]
pub struct RobotArgs {
    /// A URDF file instead of the compiled-in Panda.
    #[arg(long, requires_all = ["base", "tip"])]
    pub urdf: Option<PathBuf>,
    /// The chain's base link (with --urdf).
    #[arg(long, requires = "urdf")]
    pub base: Option<String>,
    /// The chain's tip link (with --urdf).
    #[arg(long, requires = "urdf")]
    pub tip: Option<String>,
    /// The joints' acceleration and jerk limits, which a URDF cannot hold
    /// (JSON, the format of robots/panda/limits.json; with --urdf, needed
    /// to plan).
    #[arg(long, requires = "urdf")]
    pub limits: Option<PathBuf>,
}

impl RobotArgs {
    /// The robot these arguments name.
    ///
    /// # Errors
    /// [`WaiterError::Kinematics`] for a bad URDF or limits file.
    pub fn robot(&self) -> Result<Robot> {
        match (&self.urdf, &self.base, &self.tip) {
            (Some(urdf), Some(base), Some(tip)) => {
                Robot::custom(urdf, base, tip, self.limits.as_deref())
            }
            _ => Robot::panda(),
        }
    }
}

/// `waiter plan` options.
#[derive(Args, Clone, Debug)]
pub struct PlanArgs {
    /// Payload JSON (default: the compiled-in plywood block).
    #[arg(long)]
    pub payload: Option<PathBuf>,
    /// A tray file (JSON: objects, each at its place, and the tray's
    /// mount; see docs/cli.md): every object carried and judged, instead of
    /// one payload at the tray's origin.
    #[arg(long, conflicts_with_all = ["payload", "payload_yaw", "friction"])]
    pub tray: Option<PathBuf>,
    /// Yaw of the payload's +x axis from the first segment (rad) [default: 0].
    #[arg(long, allow_negative_numbers = true)]
    pub payload_yaw: Option<f64>,
    /// Start configuration q1,...,q7 (default: the ready pose).
    #[arg(long, value_parser = parse_list, allow_hyphen_values = true)]
    pub start: Option<Numbers>,
    /// The largest tray tilt from level accepted at the start pose (rad)
    /// [default: 0.001].
    #[arg(long, allow_negative_numbers = true)]
    pub max_start_tilt: Option<f64>,
    /// The end: DX,DY[,DZ] from the start tray position, base frame (m)
    /// [default: 0,0.4].
    #[arg(long = "move", value_parser = parse_list, allow_hyphen_values = true)]
    pub displacement: Option<Numbers>,
    /// A via point DX,DY[,DZ] from the start tray position (m); repeat for
    /// more, in order.
    #[arg(long, value_parser = parse_list, allow_hyphen_values = true)]
    pub via: Vec<Numbers>,
    /// The largest distance the tray may pass from a via point (m); 0 stops
    /// at each [default: 0.03].
    #[arg(long, allow_negative_numbers = true)]
    pub blend: Option<f64>,
    /// A task file (JSON: points, blend, caps, payload, start); the other
    /// options override it.
    #[arg(long)]
    pub task: Option<PathBuf>,
    /// Velocity cap (m/s) [default: 0.3].
    #[arg(long, allow_negative_numbers = true)]
    pub velocity: Option<f64>,
    /// Jerk cap (m/s^3) [default: 9].
    #[arg(long, allow_negative_numbers = true)]
    pub jerk: Option<f64>,
    /// Speed-up acceleration, overriding the payload's limit (m/s^2).
    #[arg(long, allow_negative_numbers = true)]
    pub accel: Option<f64>,
    /// Braking deceleration, overriding the payload's limit (m/s^2).
    #[arg(long, allow_negative_numbers = true)]
    pub decel: Option<f64>,
    /// Friction coefficient between the payload and the tray, overriding
    /// the payload's (without one, sliding is not judged).
    #[arg(long, allow_negative_numbers = true)]
    pub friction: Option<f64>,
    /// Safety margin on the payload's static limits, [1e-3, 1].
    #[arg(long, allow_negative_numbers = true)]
    pub margin: Option<f64>,
    /// Profile order [default: 3; 5 with --tilt].
    #[arg(long, value_parser = parse_count, allow_negative_numbers = true)]
    pub order: Option<usize>,
    /// Tilt the tray so that the payload's effective gravity stays along
    /// its normal; the planner then chooses the jerk, snap and crackle
    /// the arm can execute (minimum time against the joint limits).
    #[arg(long)]
    pub tilt: bool,
    /// The largest tray tilt from level with --tilt (rad) [default: 0.35].
    #[arg(long, allow_negative_numbers = true, requires = "tilt")]
    pub max_tilt: Option<f64>,
    /// Snap cap with --tilt (m/s^4) [default: the planner's choice].
    #[arg(long, allow_negative_numbers = true, requires = "tilt")]
    pub snap: Option<f64>,
    /// Crackle cap with --tilt (m/s^5) [default: the planner's choice].
    #[arg(long, allow_negative_numbers = true, requires = "tilt")]
    pub crackle: Option<f64>,
    /// The share of the load's angle the tray tilts by with --tilt, (0, 1]
    /// (1: full compensation) [default: the planner's choice].
    #[arg(long, allow_negative_numbers = true, requires = "tilt")]
    pub compensation: Option<f64>,
    /// minimum-time, divide-and-concur or optimize [default: minimum-time].
    #[arg(long)]
    pub method: Option<String>,
    /// Time/effort weight R of eq. 24 (optimize only).
    #[arg(long, allow_negative_numbers = true)]
    pub effort_weight: Option<f64>,
    /// The robot (default: the compiled-in Panda).
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Slow the move (scale the caps) until every check passes.
    #[arg(long)]
    pub fit: bool,
    /// Write the stream to this file (`-`: standard output, the summary
    /// then on standard error); a symbolic link's target is replaced.
    #[arg(long, allow_hyphen_values = true)]
    pub out: Option<PathBuf>,
    /// csv, jsonl or ros-json.
    #[arg(long, default_value = "csv")]
    pub format: String,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

impl PlanArgs {
    /// The request these options describe.
    ///
    /// # Errors
    /// [`WaiterError`] for a bad payload file, method or move.
    pub fn request(&self) -> Result<PlanRequest> {
        let task = match &self.task {
            Some(path) => Task::from_json(&waiter::output::read_text(path)?)?,
            None => Task::default(),
        };
        // the payload: --payload, else the task's (a path relative to the
        // task file, or the payload itself), else the plywood block
        let payload = match (&self.payload, &task.payload) {
            (Some(path), _) => waiter::stability::load_payload(Some(path))?,
            (None, Some(serde_json::Value::String(file))) => {
                let base = self.task.as_deref().and_then(std::path::Path::parent);
                let path = base.map_or_else(|| PathBuf::from(file), |b| b.join(file));
                waiter::stability::load_payload(Some(&path))?
            }
            (None, Some(inline)) => waiter_stability::Payload::from_json(&inline.to_string())?,
            (None, None) => waiter::stability::load_payload(None)?,
        };
        // the tray: --tray, else the task's (a path relative to the task
        // file, or the tray itself)
        let task_folder = self
            .task
            .as_deref()
            .and_then(std::path::Path::parent)
            .map_or_else(|| PathBuf::from("."), std::path::Path::to_path_buf);
        let tray = match (&self.tray, &task.tray) {
            (Some(path), _) => Some(waiter::tray::Tray::load(path)?),
            (None, Some(serde_json::Value::String(file))) => {
                Some(waiter::tray::Tray::load(&task_folder.join(file))?)
            }
            (None, Some(inline)) => Some(waiter::tray::Tray::from_json(
                &inline.to_string(),
                &task_folder,
            )?),
            (None, None) => None,
        };
        if tray.is_some() {
            for (given, name) in [
                (task.payload.is_some() || self.payload.is_some(), "payload"),
                (
                    task.payload_yaw.is_some() || self.payload_yaw.is_some(),
                    "payload_yaw",
                ),
                (
                    task.friction.is_some() || self.friction.is_some(),
                    "friction",
                ),
            ] {
                if given {
                    return Err(WaiterError::InvalidArgument {
                        name: "tray",
                        value: format!("with `{name}`"),
                        reason: "a tray gives every object, its heading and its friction: \
                                 drop the payload fields or the tray"
                            .into(),
                    });
                }
            }
        }
        let payload = match self.friction.or(task.friction) {
            Some(mu) => payload
                .with_friction(mu)
                .map_err(|e| WaiterError::InvalidArgument {
                    name: "friction",
                    value: waiter::error::short(mu),
                    reason: match e {
                        waiter_stability::StabilityError::InvalidValue { requirement, .. } => {
                            format!("must be {requirement}")
                        }
                        other => other.to_string(),
                    },
                })?,
            None => payload,
        };
        let mut points: Vec<[f64; 3]> = Vec::new();
        if self.via.is_empty() && self.displacement.is_none() {
            points = task.points()?.unwrap_or_default();
        } else {
            for via in &self.via {
                points.push(point(&via.0, "--via")?);
            }
            match &self.displacement {
                Some(end) => points.push(point(&end.0, "--move")?),
                None => {
                    // --via alone: the task's end, else the default move
                    let from_task = task.points()?.and_then(|p| p.last().copied());
                    points.push(from_task.unwrap_or(waiter::plan::DEFAULT_MOVE));
                }
            }
        }
        if points.is_empty() {
            points.push(waiter::plan::DEFAULT_MOVE);
        }
        let method = self
            .method
            .clone()
            .or(task.method.clone())
            .unwrap_or_else(|| "minimum-time".into());
        Ok(PlanRequest {
            payload,
            payload_yaw: self.payload_yaw.or(task.payload_yaw).unwrap_or(0.0),
            start: self
                .start
                .as_ref()
                .map(|s| s.0.clone())
                .or(task.start.clone()),
            max_start_tilt: self
                .max_start_tilt
                .or(task.max_start_tilt)
                .unwrap_or(waiter::plan::LEVEL_TOLERANCE),
            points,
            blend: self.blend.or(task.blend).unwrap_or(DEFAULT_BLEND),
            velocity: self.velocity.or(task.velocity).unwrap_or(DEFAULT_VELOCITY),
            jerk: self.jerk.or(task.jerk).unwrap_or(DEFAULT_JERK),
            accel: self.accel.or(task.accel),
            decel: self.decel.or(task.decel),
            margin: self.margin.or(task.margin),
            order: self.order.or(task.order).unwrap_or(if self.tilt {
                waiter::tilt::MIN_TILT_ORDER
            } else {
                3
            }),
            method: parse_method(&method)?,
            effort_weight: self.effort_weight.or(task.effort_weight),
            tray,
            tilt: self.tilt.then(|| waiter::tilt::Tilt {
                max_tilt: self.max_tilt.unwrap_or(waiter::tilt::DEFAULT_MAX_TILT),
                snap: self.snap,
                crackle: self.crackle,
                compensation: self.compensation,
                ..waiter::tilt::Tilt::default()
            }),
        })
    }
}

/// The `--json` object describing a failure.
pub fn error_json(error: &WaiterError) -> Value {
    let mut value = json!({
        "error": crate::flags::message(error),
        "exit_status": error.exit_code(),
    });
    let failure = match error {
        WaiterError::Verification(f) => Some(f),
        WaiterError::FitFailed { last, .. } => Some(last),
        _ => None,
    };
    if let (Some(f), Some(map)) = (failure, value.as_object_mut()) {
        map.insert(
            "check".into(),
            json!({"name": f.check, "joint": f.joint, "tick": f.tick, "value": f.value, "limit": f.limit, "segment": f.segment, "object": f.object, "share": f.share}),
        );
    }
    value
}

/// The robot and the verified plan `args` describe (with `--fit`, the
/// fastest scale that passes, with a progress bar on a terminal).
///
/// # Errors
/// Every [`WaiterError`] of planning.
pub fn planned(args: &PlanArgs) -> Result<(waiter::robot::Robot, waiter::plan::Plan)> {
    planned_with(args, false)
}

/// [`planned`], for the closed loop when `closed_loop` (`track` and
/// `simulate`): the commands held within
/// [`waiter::tilt::TRACKED_JOINT_SHARE`] of every joint limit (verified so,
/// and fitted so with `--fit`), so that the tracker's filter, which keeps
/// within 95%, has room to follow and correct.
///
/// # Errors
/// Every [`WaiterError`] of planning.
pub fn planned_with(
    args: &PlanArgs,
    closed_loop: bool,
) -> Result<(waiter::robot::Robot, waiter::plan::Plan)> {
    let mut request = args.request()?;
    let robot = mounted_robot(args, &request)?;
    let mut settings = PlanSettings::default();
    if closed_loop {
        let share = waiter::tilt::TRACKED_JOINT_SHARE;
        if let Some(tilt) = request.tilt.as_mut() {
            tilt.joint_share = tilt.joint_share.min(share);
        }
        settings.verify.joint_share = share;
    }
    let plan = if args.fit {
        let bar = progress_bar(
            (waiter::plan::fit_scales().count() + waiter::plan::FIT_BISECTIONS) as u64,
            "fitting",
        );
        let plan = plan_fit(&robot, &request, &settings, |scale| {
            if let Some(bar) = &bar {
                bar.set_message(format!("trying scale {scale:.2}"));
                bar.inc(1);
            }
        });
        if let Some(bar) = bar {
            bar.finish_and_clear();
        }
        plan?
    } else {
        plan(&robot, &request, &settings)?
    };
    Ok((robot, plan))
}

/// The robot `args` name, its tray frame where the request's tray file
/// mounts it.
///
/// # Errors
/// The robot's, and [`waiter::robot::Robot::with_mount`]'s.
pub fn mounted_robot(args: &PlanArgs, request: &PlanRequest) -> Result<waiter::robot::Robot> {
    let robot = args.robot.robot()?;
    match request.tray.as_ref().and_then(|t| t.mount.as_ref()) {
        Some(mount) => robot.with_mount(mount),
        None => Ok(robot),
    }
}

/// Run `waiter plan`.
///
/// # Errors
/// Every [`WaiterError`]; nothing is written unless all checks pass.
pub fn run_plan(args: &PlanArgs) -> Result<()> {
    crate::summary_to_stderr_if_stdout(args.out.as_deref());
    let result = (|| {
        let format: Format = args.format.parse()?;
        let (_, plan) = planned(args)?;
        if let Some(path) = &args.out {
            write_stream(&plan, format, path)?;
        }
        Ok(plan)
    })();
    match result {
        Ok(plan) => {
            if args.json {
                outln!("{}", plan_json(&plan));
            } else {
                let v = &plan.verification;
                outln!(
                    "move        {:.3} s, {} ticks at 1 kHz",
                    plan.duration(),
                    plan.ticks()
                );
                outln!(
                    "limits      speed-up {:.4} m/s^2, braking {:.4} m/s^2",
                    plan.limits.speed_up,
                    plan.limits.braking
                );
                if plan.carried.len() > 1 {
                    let (up, down) = waiter::summary::binding_objects(&plan);
                    outln!(
                        "objects     {}; binding: `{up}` speeding up, `{down}` braking",
                        plan.objects
                            .iter()
                            .map(|o| format!(
                                "`{}` {:.4}/{:.4} m/s^2, tipping {:.3}",
                                o.name, o.limits.speed_up, o.limits.braking, o.max_tipping_usage
                            ))
                            .collect::<Vec<_>>()
                            .join(", ")
                    );
                }
                if plan.carried.len() > 1 {
                    // each uncertain object's cost
                    for o in &plan.objects {
                        if let Some(nominal) = &o.nominal_limits {
                            outln!(
                                "robust      `{}` for every parameter in its uncertainty: {:.1}% and {:.1}% of the nominal {:.4} and {:.4} m/s^2",
                                o.name,
                                100.0 * o.limits.speed_up / nominal.speed_up,
                                100.0 * o.limits.braking / nominal.braking,
                                nominal.speed_up,
                                nominal.braking
                            );
                        }
                    }
                } else if let Some(nominal) = &plan.nominal_limits {
                    let robust = &plan.limit_report.limits;
                    outln!(
                        "robust      for every parameter in the payload's uncertainty: {:.1}% and {:.1}% of the nominal {:.4} and {:.4} m/s^2",
                        100.0 * robust.speed_up / nominal.speed_up,
                        100.0 * robust.braking / nominal.braking,
                        nominal.speed_up,
                        nominal.braking
                    );
                }
                outln!(
                    "profile     {} {:.5} s",
                    plan.solution.method.name(),
                    plan.solution.duration()
                );
                outln!(
                    "tray error  {:.3e} m, {:.3e} rad",
                    v.max_position_error_m,
                    v.max_orientation_error_rad
                );
                outln!(
                    "balance     tipping {:.3}, sliding {}, of the static limits (allowed {:.3})",
                    v.balance.max_tipping_usage,
                    v.balance
                        .max_sliding_usage
                        .map_or("not judged (no friction)".to_string(), |s| format!(
                            "{s:.3}"
                        )),
                    v.balance.bound
                );
                outln!("judged      {}", waiter::summary::judged_text(&plan));
                outln!(
                    "payload     {:?}, max tilt {:.2e} rad",
                    v.payload,
                    v.max_tilt_rad
                );
                if plan.path.segments().len() > 1 {
                    outln!(
                        "path        {} segments, {:.3} m, blend {} m: {:.3} s against {:.3} s stopping at each via point; passes them at {} m",
                        plan.path.segments().len(),
                        plan.path.length(),
                        plan.path.blend(),
                        plan.path.duration(),
                        plan.path.stop_and_go_duration(),
                        v.via_deviation_m
                            .iter()
                            .map(|d| format!("{d:.4}"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    );
                }
                if plan.fit_scale < 1.0 {
                    outln!("fit scale   {:.4}", plan.fit_scale);
                }
                if let Some(declined) = &plan.tilt_declined {
                    let why = if !declined.tilted_duration.is_finite() {
                        format!(
                            "no tilting plan verifies within the cap {} rad",
                            waiter::error::short(declined.max_tilt_cap)
                        )
                    } else {
                        format!(
                            "the level tray is faster ({:.4} s of profile; tilting within the cap {} rad takes at least {:.4} s)",
                            declined.level_duration,
                            waiter::error::short(declined.max_tilt_cap),
                            declined.tilted_duration
                        )
                    };
                    outln!(
                        "tilt        not used: {why}; {} plans streamed, {} screened, {} ruled out by their lower bound",
                        declined.evaluations,
                        declined.screened,
                        declined.pruned
                    );
                    if declined.search_cut {
                        outln!(
                            "search      stopped at its budget of {} ticks streamed",
                            waiter::tilt::TILT_SEARCH_TICKS
                        );
                    }
                }
                if let Some(tilt) = &plan.tilt {
                    outln!(
                        "tilt        up to {:.4} rad (cap {} rad), {:.0}% compensation; level tray: {}",
                        tilt.max_rad,
                        tilt.max_tilt_cap,
                        100.0 * tilt.compensation,
                        tilt.level_duration.map_or("does not verify at these caps (--fit fits it)".to_string(), |d| format!(
                            "{d:.3} s ({:.3}x)",
                            plan.duration() / d
                        ))
                    );
                    outln!(
                        "profile     order {}, jerk {:.3} m/s^3, snap {:.4} m/s^4, crackle {:.4} m/s^5 ({} plans streamed, {} screened)",
                        plan.solution.profile.order(),
                        tilt.jerk,
                        tilt.snap,
                        tilt.crackle,
                        tilt.evaluations,
                        tilt.screened
                    );
                    if tilt.search_cut {
                        outln!(
                            "search      stopped at its budget of {} ticks streamed: the best plan found so far",
                            waiter::tilt::TILT_SEARCH_TICKS
                        );
                    }
                    let name = |b: &waiter::tilt::Binding| {
                        format!(
                            "{}{} at {:.1}%",
                            b.constraint,
                            b.joint.map_or(String::new(), |j| format!(" of joint {j}")),
                            100.0 * b.usage
                        )
                    };
                    outln!(
                        "binding     {}; the closest joint limit: {}",
                        name(&tilt.binding),
                        name(&tilt.joint_binding)
                    );
                }
                match &args.out {
                    Some(path) if waiter::output::is_stdout(path) => {
                        outln!("stream      standard output")
                    }
                    Some(path) => outln!("stream      {}", path.display()),
                    None => outln!("stream      not written (give --out FILE)"),
                }
            }
            Ok(())
        }
        Err(e) => {
            if args.json {
                outln!("{}", error_json(&e));
            }
            Err(e)
        }
    }
}

/// A progress bar on stderr of `len` steps, `None` when stderr is not a
/// terminal.
pub fn progress_bar(len: u64, message: &str) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(message.to_string());
    Some(bar)
}

/// Run `waiter plot`: plan (and verify) like `waiter plan`, then write the
/// SVG to `--out`.
///
/// # Errors
/// Every [`WaiterError`]; [`WaiterError::InvalidArgument`] without `--out`.
pub fn run_plot(args: &PlanArgs) -> Result<()> {
    let Some(path) = &args.out else {
        return Err(WaiterError::InvalidArgument {
            name: "--out",
            value: "none".into(),
            reason: "waiter plot needs --out FILE.svg".into(),
        });
    };
    crate::summary_to_stderr_if_stdout(Some(path));
    let request = args.request()?;
    let robot = mounted_robot(args, &request)?;
    let settings = PlanSettings::default();
    let plan = if args.fit {
        plan_fit(&robot, &request, &settings, |_| {})?
    } else {
        plan(&robot, &request, &settings)?
    };
    let limits: Vec<f64> = robot
        .working_chain()
        .joints()
        .iter()
        .map(|j| j.limits.velocity)
        .collect();
    if request.tray.is_some() {
        crate::tray_figure::write_tray_svg(&robot, &plan, path)?;
    } else if plan.tilt.is_some() {
        crate::tilt_figure::write_tilt_svg(&robot, &plan, path)?;
    } else if plan.path.segments().len() > 1 {
        crate::path_figure::write_path_svg(&plan, &request.payload, request.velocity, path)?;
    } else {
        crate::figures::write_plan_svg(&plan, &limits, path)?;
    }
    if args.json {
        outln!("{}", plan_json(&plan));
    } else {
        outln!("plot        {}", path.display());
    }
    Ok(())
}
