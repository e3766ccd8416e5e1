//! `waiter plot --tilt`: the tray's tilt against time beside the payload's
//! acceleration, and the zero-moment point traced inside the payload's
//! support region, on the tilting tray and on a level tray carrying the
//! same motion.

use std::path::Path;

use plotters::prelude::*;

use waiter::error::{Result, WaiterError};
use waiter::plan::Plan;
use waiter::robot::Robot;
use waiter_stability::TrayMotion;

use crate::figures::{draw_legend, plot_error, range, write_svg, PALETTE};

/// The figure of a tilting plan, sampled at every tick:
///
/// - the replayed tray's tilt from level and the angle of the load `a - g`
///   from the vertical (degrees) against time;
/// - the payload's centre-of-mass acceleration (along and across the
///   path, and vertical) against time;
/// - the zero-moment point in the payload frame (mm), inside the support
///   region (static limits and the margin): on the tilting tray (the
///   replayed stream, rotation terms included) and on a level tray with
///   the same centre-of-mass acceleration.
///
/// # Errors
/// [`WaiterError::InvalidArgument`] for a level plan; kinematics errors;
/// [`WaiterError::Io`] if plotters fails.
pub fn tilt_svg(robot: &Robot, plan: &Plan) -> Result<String> {
    let Some(report) = &plan.tilt else {
        return Err(WaiterError::InvalidArgument {
            name: "plan",
            value: "a level plan".into(),
            reason: "the tilt figure is drawn for a tilting plan (--tilt)".into(),
        });
    };
    let chain = robot.working_chain();
    let g = plan.balance.region().gravity();
    let mass = plan
        .balance
        .mass_distribution()
        .ok_or_else(|| WaiterError::InvalidArgument {
            name: "payload",
            value: "no parts".into(),
            reason: "the figure needs the payload's centre of mass".into(),
        })?;
    let [cx, cy, h] = mass.centre_of_mass;
    let ticks = plan.ticks();
    let time = |k: usize| k as f64 * plan.period;
    let path_time = |k: usize| {
        (k.saturating_sub(1) as f64 * plan.period * plan.time_scale).min(plan.path.duration())
    };
    let mut tilt = Vec::with_capacity(ticks);
    let mut load_angle = Vec::with_capacity(ticks);
    let mut along = Vec::with_capacity(ticks);
    let mut across = Vec::with_capacity(ticks);
    let mut vertical = Vec::with_capacity(ticks);
    let mut level_zmp = Vec::with_capacity(ticks);
    for k in 0..ticks {
        let tip = chain.tip_frame(plan.position(k))?;
        let n = tip.rotation.column(2);
        let state = plan.path.state_at(path_time(k));
        let a = state.acceleration * plan.time_scale * plan.time_scale;
        let u = plan.path.segments()[plan.path.segment_at(path_time(k))].direction;
        let side = nalgebra::Vector3::new(-u.y, u.x, 0.0).normalize();
        // signed: leaning along the moving segment's direction is positive
        let (sign_n, sign_a) = (n.dot(&u).signum(), a.dot(&u).signum());
        tilt.push((time(k), sign_n * n.x.hypot(n.y).atan2(n.z).to_degrees()));
        load_angle.push((time(k), sign_a * a.x.hypot(a.y).atan2(g + a.z).to_degrees()));
        along.push((time(k), a.dot(&u)));
        across.push((time(k), a.dot(&side)));
        vertical.push((time(k), a.z));
        let local = plan.base_to_payload * a;
        if let Ok(s) = plan.balance.evaluate(&TrayMotion::level(local.into(), g)) {
            level_zmp.push((1e3 * (cx - h * s.load[0]), 1e3 * (cy - h * s.load[1])));
        }
    }
    let tilted_zmp: Vec<(f64, f64)> = plan
        .load_trace(robot)?
        .iter()
        .map(|s| (1e3 * (cx - h * s.load[0]), 1e3 * (cy - h * s.load[1])))
        .collect();
    // the region's boundary in the footprint: p = c - h sigma at the
    // gauge's level sets 1 (static) and the margin
    let boundary = |level: f64| -> Vec<(f64, f64)> {
        (0..=360)
            .filter_map(|k| {
                let angle = std::f64::consts::TAU * k as f64 / 360.0;
                let u = [angle.cos(), angle.sin()];
                let reach = plan.balance.region().reach(u).ok()?.critical;
                let r = level * reach / g;
                reach
                    .is_finite()
                    .then(|| (1e3 * (cx - h * r * u[0]), 1e3 * (cy - h * r * u[1])))
            })
            .collect()
    };
    let outline = boundary(1.0);
    let margin = boundary(plan.margin);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1200, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root
            .titled(
                &format!(
                    "waiter plan --tilt: {:.3} s against {} level; up to {:.1} deg ({:.0}% compensation); {}{} at {:.0}%",
                    plan.duration(),
                    report
                        .level_duration
                        .map_or("(no plan)".to_string(), |d| format!("{d:.3} s")),
                    report.max_rad.to_degrees(),
                    100.0 * report.compensation,
                    report.binding.constraint,
                    report
                        .binding
                        .joint
                        .map_or(String::new(), |j| format!(" of joint {j}")),
                    100.0 * report.binding.usage
                ),
                ("sans-serif", 18),
            )
            .map_err(plot_error)?;
        let (left, right) = root.split_horizontally(620);
        let (top, bottom) = left.split_vertically(430);
        let (t0, t1) = (0.0, time(ticks.saturating_sub(1)).max(1e-3));
        // tilt and load angle
        let (y0, y1) = range(tilt.iter().chain(&load_angle).map(|p| p.1).chain([0.0]));
        let mut chart = ChartBuilder::on(&top)
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .caption("tray tilt and the load's angle", ("sans-serif", 16))
            .build_cartesian_2d(t0..t1, y0..y1)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc("from level, + along the path [deg]")
            .draw()
            .map_err(plot_error)?;
        chart
            .draw_series(LineSeries::new(load_angle, BLACK.mix(0.5)))
            .map_err(plot_error)?
            .label("load a - g from the vertical (planned)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.5)));
        chart
            .draw_series(LineSeries::new(tilt, PALETTE[0].stroke_width(2)))
            .map_err(plot_error)?
            .label("tray normal from vertical (replayed)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], PALETTE[0]));
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        // the centre of mass's acceleration
        let (a0, a1) = range(along.iter().chain(&across).chain(&vertical).map(|p| p.1));
        let mut chart = ChartBuilder::on(&bottom)
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .caption("payload acceleration (centre of mass)", ("sans-serif", 16))
            .build_cartesian_2d(t0..t1, a0..a1)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc("[m/s^2]")
            .draw()
            .map_err(plot_error)?;
        for (series, name, color) in [
            (along, "along the path", PALETTE[1]),
            (across, "across it", PALETTE[2]),
            (vertical, "vertical", PALETTE[4]),
        ] {
            chart
                .draw_series(LineSeries::new(series, color.stroke_width(2)))
                .map_err(plot_error)?
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        // the zero-moment point inside the support region: each axis spans
        // the region and the traces (the level trace clipped at twice the
        // region)
        let span = |axis: usize| -> (f64, f64) {
            let pick = |p: &(f64, f64)| if axis == 0 { p.0 } else { p.1 };
            let (lo, hi) = range(outline.iter().map(pick));
            let (width, mid) = (hi - lo, 0.5 * (hi + lo));
            let (tlo, thi) = range(tilted_zmp.iter().chain(&level_zmp).map(pick));
            (tlo.max(mid - width).min(lo), thi.min(mid + width).max(hi))
        };
        let (x0, x1) = span(0);
        let (y0, y1) = span(1);
        let clamp = |p: &(f64, f64)| (p.0.clamp(x0, x1), p.1.clamp(y0, y1));
        let mut chart = ChartBuilder::on(&right)
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .caption(
                "zero-moment point in the support region",
                ("sans-serif", 16),
            )
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("payload x [mm] (the first segment's direction)")
            .y_desc("payload y [mm]")
            .draw()
            .map_err(plot_error)?;
        chart
            .draw_series(LineSeries::new(outline.iter().map(clamp), BLACK))
            .map_err(plot_error)?
            .label("static tipping limit")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        chart
            .draw_series(LineSeries::new(margin.iter().map(clamp), BLACK.mix(0.4)))
            .map_err(plot_error)?
            .label(format!("margin {}", plan.margin))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.4)));
        chart
            .draw_series(LineSeries::new(
                level_zmp.iter().map(clamp),
                PALETTE[3].stroke_width(2),
            ))
            .map_err(plot_error)?
            .label("level tray, same acceleration")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], PALETTE[3]));
        chart
            .draw_series(LineSeries::new(
                tilted_zmp.iter().map(clamp),
                PALETTE[0].stroke_width(2),
            ))
            .map_err(plot_error)?
            .label("tilting tray (replayed, rotation terms)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], PALETTE[0]));
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

/// Write [`tilt_svg`] to `file` atomically.
///
/// # Errors
/// As [`tilt_svg`], and [`WaiterError::Io`].
pub fn write_tilt_svg(robot: &Robot, plan: &Plan, file: &Path) -> Result<()> {
    write_svg(file, &tilt_svg(robot, plan)?)
}
