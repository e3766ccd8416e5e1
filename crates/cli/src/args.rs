//! Argument types and parsers shared by the `waiter` subcommands, and the
//! `plan` and `plot` runners (in the library target so they are tested
//! and documented).

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::Args;
use serde_json::{json, Value};
use waiter_mintime::LayerCaps;

use waiter::error::{Result, WaiterError};
use waiter::plan::{
    plan, plan_fit, Plan, PlanRequest, PlanSettings, DEFAULT_JERK, DEFAULT_VELOCITY,
};
use waiter::profile::{parse_method, profile_json};
use waiter::robot::Robot;
use waiter::stream::{write_stream, Format};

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

/// `--urdf FILE --base LINK --tip LINK` (all three or none: the Panda).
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
}

impl RobotArgs {
    /// The robot these arguments name.
    ///
    /// # Errors
    /// [`WaiterError::Kinematics`] for a bad URDF.
    pub fn robot(&self) -> Result<Robot> {
        match (&self.urdf, &self.base, &self.tip) {
            (Some(urdf), Some(base), Some(tip)) => Robot::custom(urdf, base, tip),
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
    /// Yaw of the payload's +x axis from the move direction (rad).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub payload_yaw: f64,
    /// Start configuration q1,...,q7 (default: the ready pose).
    #[arg(long, value_parser = parse_list, allow_hyphen_values = true)]
    pub start: Option<Numbers>,
    /// The largest tray tilt from level accepted at the start pose (rad).
    #[arg(long, default_value_t = waiter::plan::LEVEL_TOLERANCE, allow_negative_numbers = true)]
    pub max_start_tilt: f64,
    /// Horizontal move DX,DY in the base frame (m).
    #[arg(long = "move", value_parser = parse_list, default_value = "0,0.4", allow_hyphen_values = true)]
    pub displacement: Numbers,
    /// Velocity cap (m/s).
    #[arg(long, default_value_t = DEFAULT_VELOCITY, allow_negative_numbers = true)]
    pub velocity: f64,
    /// Jerk cap (m/s^3).
    #[arg(long, default_value_t = DEFAULT_JERK, allow_negative_numbers = true)]
    pub jerk: f64,
    /// Speed-up acceleration, overriding the payload's limit (m/s^2).
    #[arg(long, allow_negative_numbers = true)]
    pub accel: Option<f64>,
    /// Braking deceleration, overriding the payload's limit (m/s^2).
    #[arg(long, allow_negative_numbers = true)]
    pub decel: Option<f64>,
    /// Safety margin on the payload's static limits, (0, 1].
    #[arg(long, allow_negative_numbers = true)]
    pub margin: Option<f64>,
    /// Profile order.
    #[arg(long, default_value_t = 3)]
    pub order: usize,
    /// minimum-time, divide-and-concur or optimize.
    #[arg(long, default_value = "minimum-time")]
    pub method: String,
    /// Time/effort weight R of eq. 24 (optimize only).
    #[arg(long, allow_negative_numbers = true)]
    pub effort_weight: Option<f64>,
    /// The robot (default: the compiled-in Panda).
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Slow the move (scale the caps) until every check passes.
    #[arg(long)]
    pub fit: bool,
    /// Write the stream to this file.
    #[arg(long)]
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
        let displacement = fixed::<2>("--move", &self.displacement.0)?;
        Ok(PlanRequest {
            payload: waiter::stability::load_payload(self.payload.as_deref())?,
            payload_yaw: self.payload_yaw,
            start: self.start.as_ref().map(|s| s.0.clone()),
            max_start_tilt: self.max_start_tilt,
            displacement,
            velocity: self.velocity,
            jerk: self.jerk,
            accel: self.accel,
            decel: self.decel,
            margin: self.margin,
            order: self.order,
            method: parse_method(&self.method)?,
            effort_weight: self.effort_weight,
        })
    }
}

/// The `waiter plan --json` summary.
pub fn plan_json(plan: &Plan) -> Value {
    let v = &plan.verification;
    json!({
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
        },
        "fit_scale": plan.fit_scale,
    })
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
            json!({"name": f.check, "joint": f.joint, "tick": f.tick, "value": f.value, "limit": f.limit}),
        );
    }
    value
}

/// Run `waiter plan`.
///
/// # Errors
/// Every [`WaiterError`]; nothing is written unless all checks pass.
pub fn run_plan(args: &PlanArgs) -> Result<()> {
    let result = (|| {
        let robot = args.robot.robot()?;
        let request = args.request()?;
        let format: Format = args.format.parse()?;
        let settings = PlanSettings::default();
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
                outln!(
                    "payload     {:?}, max tilt {:.2e} rad",
                    v.payload,
                    v.max_tilt_rad
                );
                if plan.fit_scale < 1.0 {
                    outln!("fit scale   {:.4}", plan.fit_scale);
                }
                match &args.out {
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
    let robot = args.robot.robot()?;
    let request = args.request()?;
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
    crate::figures::write_plan_svg(&plan, &limits, path)?;
    if args.json {
        outln!("{}", plan_json(&plan));
    } else {
        outln!("plot        {}", path.display());
    }
    Ok(())
}
