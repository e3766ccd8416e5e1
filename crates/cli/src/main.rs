//! The `waiter` command line. Exit status 0 on success, 1 for an I/O or
//! internal failure, 2 for invalid input, 3 for an infeasible request or a
//! failed verification; no output file is left behind on any error.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use waiter::error::{Result, WaiterError, EXIT_INVALID};
use waiter::profile::{parse_method, plan_profile, profile_json, write_samples_csv, DEFAULT_RATE};
use waiter::robot::{fk_json, ik_json, solve_ik};
use waiter_cli::{out, outln};
use waiter_mintime::{LayerCaps, Request};

#[derive(Parser)]
#[command(
    name = "waiter",
    version,
    about = "Carry an object on a tray as fast as it allows, without tipping it"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan the minimum-time s-curve for a distance and peak values.
    Profile(ProfileArgs),
    /// A payload's tipping and sliding limits along a move direction.
    Stability(StabilityArgs),
    /// Forward kinematics: flange and tray pose (or a custom URDF's tip).
    Fk(FkArgs),
    /// Inverse kinematics of the tray pose (or a custom URDF's tip).
    Ik(IkArgs),
    /// Plan, verify and write a 1 kHz joint-velocity stream for a tray move.
    Plan(Box<waiter_cli::args::PlanArgs>),
    /// Plot a planned move (the options of `plan`; `--out` is the SVG file).
    Plot(Box<waiter_cli::args::PlanArgs>),
    /// The paper's tables next to ours, and its figures as SVG.
    Reproduce(ReproduceArgs),
    /// Run a plan against a simulated lagging, dropping, bumped Panda, open
    /// and closed loop side by side (the options of `plan`, and the arm's).
    Simulate(Box<waiter_cli::live::SimulateArgs>),
    /// Plan, then follow the plan in closed loop over a line protocol: one
    /// JSON request per line on standard input, one answer per line.
    Track(Box<waiter_cli::live::TrackArgs>),
}

#[derive(Args)]
struct ReproduceArgs {
    /// Print one JSON object with a key per table.
    #[arg(long)]
    json: bool,
    /// Write the figures (SVG) to this directory.
    #[arg(long, num_args = 0..=1, default_missing_value = "docs/figures", value_name = "DIR")]
    figures: Option<PathBuf>,
}

fn run_reproduce(args: &ReproduceArgs) -> Result<()> {
    let report = waiter::reproduce::report()?;
    if let Some(dir) = &args.figures {
        let bar = waiter_cli::args::progress_bar(41, "Fig. 4 grid");
        let tick = || {
            if let Some(b) = &bar {
                b.inc(1);
            }
        };
        let written = waiter_cli::figures::write_figures(dir, &tick)?;
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        if !args.json {
            for path in &written {
                outln!("wrote {}", path.display());
            }
        }
    }
    if args.json {
        outln!("{report}");
    } else {
        out!("{}", waiter::reproduce::report_text(&report));
    }
    Ok(())
}

#[derive(Args)]
struct ProfileArgs {
    /// Distance S (m).
    #[arg(long, allow_negative_numbers = true)]
    distance: f64,
    /// Velocity cap V (m/s).
    #[arg(long, allow_negative_numbers = true)]
    velocity: f64,
    /// Speed-up acceleration peak A1 (m/s^2), order 3.
    #[arg(long, allow_negative_numbers = true)]
    accel: Option<f64>,
    /// Braking deceleration peak A2 (m/s^2, positive), order 3.
    #[arg(long, allow_negative_numbers = true)]
    decel: Option<f64>,
    /// Jerk J (m/s^3), order 3.
    #[arg(long, allow_negative_numbers = true)]
    jerk: Option<f64>,
    /// Profile order n (1..=7).
    #[arg(long, default_value_t = 3)]
    order: usize,
    /// Caps of layer K (2..n-1): K=SPEEDUP,BRAKING. Repeat per layer.
    #[arg(long = "layer", value_name = "K=SPEEDUP,BRAKING")]
    layers: Vec<String>,
    /// Top-layer cap M^n (the jerk for order 3).
    #[arg(long, allow_negative_numbers = true)]
    top: Option<f64>,
    /// minimum-time, divide-and-concur or optimize.
    #[arg(long, default_value = "minimum-time")]
    method: String,
    /// Time/effort weight R of eq. 24 (optimize only).
    #[arg(long, allow_negative_numbers = true)]
    effort_weight: Option<f64>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Write samples as CSV to this file (`-`: standard output, the
    /// summary then on standard error).
    #[arg(long, allow_hyphen_values = true)]
    samples: Option<PathBuf>,
    /// Sampling rate (Hz).
    #[arg(long, default_value_t = DEFAULT_RATE, allow_negative_numbers = true)]
    rate: f64,
}

#[derive(Args)]
struct StabilityArgs {
    /// Payload JSON file (default: the compiled-in plywood block).
    #[arg(long, conflicts_with = "tray")]
    payload: Option<PathBuf>,
    /// Tray file (docs/cli.md): every object judged, the tightest limits
    /// and the binding object; `--direction` is then in the tray frame.
    #[arg(long)]
    tray: Option<PathBuf>,
    /// Horizontal move direction X,Y in the payload frame.
    #[arg(long, value_parser = waiter_cli::args::parse_list, default_value = "1,0", allow_hyphen_values = true)]
    direction: waiter_cli::args::Numbers,
    /// Safety margin in [1e-3, 1] (default 0.7).
    #[arg(long, allow_negative_numbers = true)]
    margin: Option<f64>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct FkArgs {
    /// Joint positions q1,...,qn (rad or m).
    #[arg(long, value_parser = waiter_cli::args::parse_list, allow_hyphen_values = true)]
    q: waiter_cli::args::Numbers,
    #[command(flatten)]
    robot: waiter_cli::args::RobotArgs,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct IkArgs {
    /// Target position X,Y,Z (m, base frame).
    #[arg(long, value_parser = waiter_cli::args::parse_list, allow_hyphen_values = true)]
    position: waiter_cli::args::Numbers,
    /// Target orientation R,P,Y (rad, URDF fixed axes); default: as at the seed.
    #[arg(long, value_parser = waiter_cli::args::parse_list, allow_hyphen_values = true)]
    rpy: Option<waiter_cli::args::Numbers>,
    /// Seed q1,...,qn (default: the ready pose).
    #[arg(long, value_parser = waiter_cli::args::parse_list, allow_hyphen_values = true)]
    seed: Option<waiter_cli::args::Numbers>,
    #[command(flatten)]
    robot: waiter_cli::args::RobotArgs,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

fn request(args: &ProfileArgs) -> Result<Request> {
    let order = args.order;
    // the order first: every other option is read against it
    if !(1..=waiter_scurve::MAX_ORDER).contains(&order) {
        return Err(invalid(
            "--order",
            &order.to_string(),
            &format!("must be in 1..={}", waiter_scurve::MAX_ORDER),
        ));
    }
    let mut layers: Vec<Option<LayerCaps>> = vec![None; order.saturating_sub(2)];
    if order == 3 {
        if let (Some(a), Some(d)) = (args.accel, args.decel) {
            layers[0] = Some(LayerCaps {
                speed_up: a,
                braking: d,
            });
        }
    } else {
        for (name, value) in [
            ("--accel", args.accel),
            ("--decel", args.decel),
            ("--jerk", args.jerk),
        ] {
            if let Some(value) = value {
                return Err(invalid(
                    name,
                    &value.to_string(),
                    &format!(
                        "applies to --order 3 only, and the order is {order}: give --layer K=SPEEDUP,BRAKING and --top"
                    ),
                ));
            }
        }
    }
    for spec in &args.layers {
        let (k, caps) = waiter_cli::args::parse_layer(spec)?;
        if !(2..order).contains(&k) {
            return Err(invalid(
                "--layer",
                spec,
                &format!("layer must be in 2..={}", order.saturating_sub(1)),
            ));
        }
        if layers[k - 2].is_some() {
            return Err(invalid(
                "--layer",
                spec,
                if k == 2 && order == 3 {
                    "layer 2 is given twice (--accel/--decel set it too)"
                } else {
                    "this layer is given twice"
                },
            ));
        }
        layers[k - 2] = Some(caps);
    }
    let layers = layers
        .into_iter()
        .enumerate()
        .map(|(i, caps)| {
            caps.ok_or_else(|| {
                invalid(
                    "--layer",
                    &format!("{}", i + 2),
                    if order == 3 {
                        "give --accel and --decel (or --layer 2=A1,A2)"
                    } else {
                        "missing: give --layer K=SPEEDUP,BRAKING"
                    },
                )
            })
        })
        .collect::<Result<Vec<_>>>()?;
    if let (Some(_), Some(jerk)) = (args.top, args.jerk) {
        return Err(invalid(
            "--jerk",
            &jerk.to_string(),
            "give the top-layer cap once: --jerk or --top, not both",
        ));
    }
    let top = match (args.top, args.jerk) {
        (Some(t), _) => t,
        (None, Some(j)) if order == 3 => j,
        _ if order <= 1 => 1.0,
        _ => {
            return Err(invalid(
                "--top",
                "none",
                if order == 3 {
                    "give --jerk"
                } else {
                    "give --top"
                },
            ))
        }
    };
    Ok(Request {
        order,
        distance: args.distance,
        velocity: args.velocity,
        layers,
        top,
    })
}

fn invalid(name: &'static str, value: &str, reason: &str) -> WaiterError {
    WaiterError::InvalidArgument {
        name,
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

fn run_profile(args: &ProfileArgs) -> Result<()> {
    let request = request(args)?;
    let method = parse_method(&args.method)?;
    waiter::profile::check_rate(args.rate)?;
    let solution = plan_profile(&request, method, args.effort_weight)?;
    waiter::profile::check_duration(&solution)?;
    waiter_cli::summary_to_stderr_if_stdout(args.samples.as_deref());
    if let Some(path) = &args.samples {
        write_samples_csv(&solution.profile, args.rate, path)?;
    }
    if args.json {
        outln!("{}", profile_json(&solution));
    } else {
        outln!("method      {}", solution.method.name());
        outln!("duration    {:.6} s", solution.duration());
        outln!("durations   {:?}", solution.profile.durations());
        outln!(
            "reached     v = {:.6} m/s, speed-up {:?}, braking {:?}",
            solution.reached.velocity,
            solution.reached.speed_up,
            solution.reached.braking
        );
        if let Some(i) = solution.iterations {
            outln!("iterations  {i}");
        }
        if let Some(path) = &args.samples {
            outln!("samples     {}", path.display());
        }
    }
    Ok(())
}

fn run_stability(args: &StabilityArgs) -> Result<()> {
    let direction = waiter_cli::args::fixed::<2>("--direction", &args.direction.0)?;
    if let Some(path) = &args.tray {
        return run_tray_stability(path, direction, args);
    }
    let payload = waiter::stability::load_payload(args.payload.as_deref())?;
    let report =
        waiter::stability::limits(&payload, direction, args.margin).map_err(|e| match e {
            WaiterError::Stability(waiter_stability::StabilityError::DirectionNotCovered {
                ..
            }) => invalid(
                "--direction",
                &format!("{},{}", direction[0], direction[1]),
                &format!(
                    "payload `{}` is known along its x axis only (tipping trials, no parts): \
                     give it `parts`, or ask along 1,0 or -1,0",
                    payload.name()
                ),
            ),
            other => other,
        })?;
    // an uncertain payload: the same at its nominal values, for the margin
    // the uncertainty costs
    let nominal = match payload.uncertainty() {
        Some(_) => {
            Some(waiter::stability::limits(&payload.nominal(), direction, args.margin)?.limits)
        }
        None => None,
    };
    if args.json {
        let mut value = waiter::stability::stability_json(&report);
        if let (Some(n), Some(map)) = (&nominal, value.as_object_mut()) {
            map.insert(
                "uncertainty".into(),
                waiter::stability::robust_margin_json(&report.limits, n),
            );
        }
        outln!("{value}");
    } else {
        outln!("payload            {}", payload.name());
        outln!(
            "speed-up tipping   {:.4} rad -> {:.4} m/s^2 ({:?})",
            report.speed_up.tipping_angle,
            report.speed_up.critical_acceleration,
            report.speed_up.source
        );
        outln!(
            "braking tipping    {:.4} rad -> {:.4} m/s^2 ({:?})",
            report.braking.tipping_angle,
            report.braking.critical_acceleration,
            report.braking.source
        );
        match report.sliding_acceleration {
            Some(s) => outln!("sliding            {s:.4} m/s^2"),
            None => outln!("sliding            unknown (no friction)"),
        }
        outln!(
            "limits             speed-up {:.4} m/s^2, braking {:.4} m/s^2",
            report.limits.speed_up,
            report.limits.braking
        );
        if let Some(n) = &nominal {
            outln!(
                "robust             for every parameter in the uncertainty box: {:.1}% and {:.1}% of the nominal {:.4} and {:.4} m/s^2",
                100.0 * report.limits.speed_up / n.speed_up,
                100.0 * report.limits.braking / n.braking,
                n.speed_up,
                n.braking
            );
        }
    }
    Ok(())
}

/// `waiter stability --tray FILE`: every object's limits along the tray
/// direction, the tightest and the objects that set them.
fn run_tray_stability(
    path: &std::path::Path,
    direction: [f64; 2],
    args: &StabilityArgs,
) -> Result<()> {
    let tray = waiter::tray::Tray::load(path)?;
    let mut settings = waiter_stability::LimitSettings::default();
    if let Some(m) = args.margin {
        settings.margin = m;
        settings.validate()?;
    }
    let report = tray.limits(direction, &settings)?;
    if args.json {
        outln!("{}", waiter::tray::tray_json(&report));
    } else {
        for o in &report.objects {
            outln!(
                "{:18} speed-up {:.4} m/s^2, braking {:.4} m/s^2 (along {:.3},{:.3} of its frame)",
                o.name,
                o.report.limits.speed_up,
                o.report.limits.braking,
                o.direction[0],
                o.direction[1]
            );
        }
        outln!(
            "tray               speed-up {:.4} m/s^2 ({}), braking {:.4} m/s^2 ({})",
            report.limits.speed_up,
            report.binding_speed_up,
            report.limits.braking,
            report.binding_braking
        );
    }
    Ok(())
}

fn run_fk(args: &FkArgs) -> Result<()> {
    let robot = args.robot.robot()?;
    let value = fk_json(&robot, &args.q.0)?;
    if args.json {
        outln!("{value}");
    } else {
        for (name, pose) in value.as_object().into_iter().flatten() {
            outln!(
                "{name:7} position {}  quaternion (w,x,y,z) {}",
                pose["position"],
                pose["quaternion"]
            );
        }
    }
    Ok(())
}

fn run_ik(args: &IkArgs) -> Result<()> {
    let robot = args.robot.robot()?;
    let position = waiter_cli::args::fixed::<3>("--position", &args.position.0)?;
    let rpy = args
        .rpy
        .as_ref()
        .map(|r| waiter_cli::args::fixed::<3>("--rpy", &r.0))
        .transpose()?;
    let (q, report) = solve_ik(
        &robot,
        position,
        rpy,
        args.seed.as_ref().map(|s| s.0.as_slice()),
    )?;
    if args.json {
        outln!("{}", ik_json(&q, &report));
    } else {
        outln!("q          {q:?}");
        outln!(
            "residual   {:.3e} m, {:.3e} rad",
            report.position_error,
            report.orientation_error
        );
        outln!("iterations {}", report.iterations);
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Profile(args) => run_profile(args),
        Command::Stability(args) => run_stability(args),
        Command::Fk(args) => run_fk(args),
        Command::Ik(args) => run_ik(args),
        Command::Plan(args) => waiter_cli::args::run_plan(args),
        Command::Plot(args) => waiter_cli::args::run_plot(args),
        Command::Reproduce(args) => run_reproduce(args),
        Command::Simulate(args) => waiter_cli::live::run_simulate(args),
        Command::Track(args) => waiter_cli::live::run_track(args),
    };
    // a summary that could not be written is a failure (exit 1)
    let result = result.and_then(|()| match waiter_cli::output_error() {
        Some(message) => Err(WaiterError::Io {
            path: "standard output".into(),
            action: "write",
            source: std::io::Error::other(message),
        }),
        None => Ok(()),
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("waiter: {}", waiter_cli::flags::message(&e));
            let code = e.exit_code();
            ExitCode::from(if code == 0 { EXIT_INVALID } else { code })
        }
    }
}
