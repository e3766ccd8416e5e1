//! `waiter plot --tray`: the tray from above with every object's footprint,
//! the region its zero-moment point may reach (static and with the margin)
//! and the zero-moment point's trace over the replayed stream; beside it,
//! each object's tipping usage against time.

use std::path::Path;

use plotters::prelude::*;

use waiter::error::{Result, WaiterError};
use waiter::plan::Plan;
use waiter::robot::Robot;

use crate::figures::{draw_legend, plot_error, range, write_svg, PALETTE};

/// A point of object frame `heading` at `offset`, in the tray frame (mm).
fn placed(offset: &nalgebra::Vector3<f64>, heading: f64, p: [f64; 2]) -> (f64, f64) {
    let (sin, cos) = heading.sin_cos();
    (
        1e3 * (offset.x + cos * p[0] - sin * p[1]),
        1e3 * (offset.y + sin * p[0] + cos * p[1]),
    )
}

/// The figure of a tray plan:
///
/// - the tray from above (tray frame, mm): each object's footprint (its
///   parts' contact hull), the boundary its zero-moment point reaches at the
///   static tipping limit and at the margin (`p = c - h r u`, `r` the
///   support region's reach along `u`: for an object carrying others, the
///   stack's), and the zero-moment point at every replayed tick, rotation
///   terms included;
/// - each object's tipping usage against time, with the bound.
///
/// # Errors
/// [`WaiterError::InvalidArgument`] for an object without parts (no
/// footprint or zero-moment point); kinematics errors; [`WaiterError::Io`]
/// if plotters fails.
pub fn tray_svg(robot: &Robot, plan: &Plan) -> Result<String> {
    let g = plan.balance.region().gravity();
    let mut footprints = Vec::with_capacity(plan.carried.len());
    let mut regions = Vec::with_capacity(plan.carried.len());
    let mut traces = Vec::with_capacity(plan.carried.len());
    let mut usages = Vec::with_capacity(plan.carried.len());
    for (i, c) in plan.carried.iter().enumerate() {
        let (Some(geometry), Some(mass)) = (c.payload.geometry(), c.balance.mass_distribution())
        else {
            return Err(WaiterError::InvalidArgument {
                name: "tray",
                value: format!("`{}`", c.name),
                reason: "the tray figure draws each object's footprint: give it parts".into(),
            });
        };
        let mut outline: Vec<(f64, f64)> = geometry
            .footprint()
            .vertices()
            .iter()
            .map(|v| placed(&c.offset, c.heading, *v))
            .collect();
        outline.extend(outline.first().copied());
        footprints.push(outline);
        let [cx, cy, h] = mass.centre_of_mass;
        let boundary = |level: f64| -> Vec<(f64, f64)> {
            (0..=360)
                .filter_map(|k| {
                    let angle = std::f64::consts::TAU * k as f64 / 360.0;
                    let u = [angle.cos(), angle.sin()];
                    let reach = c.balance.region().reach(u).ok()?.critical;
                    let r = level * reach / g;
                    reach.is_finite().then(|| {
                        placed(&c.offset, c.heading, [cx - h * r * u[0], cy - h * r * u[1]])
                    })
                })
                .collect()
        };
        regions.push((boundary(1.0), boundary(plan.margin)));
        let states = plan.object_load_trace(robot, i)?;
        traces.push(
            states
                .iter()
                .filter_map(|s| s.zero_moment_point)
                .map(|p| placed(&c.offset, c.heading, p))
                .collect::<Vec<_>>(),
        );
        usages.push(
            states
                .iter()
                .enumerate()
                .map(|(k, s)| (k as f64 * plan.period, s.tipping_usage))
                .collect::<Vec<_>>(),
        );
    }
    let (up, down) = waiter::summary::binding_objects(plan);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1300, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root
            .titled(
                &format!(
                    "waiter plan --tray: {} objects, {:.3} s; binding: `{up}` speeding up, `{down}` braking",
                    plan.carried.len(),
                    plan.duration()
                ),
                ("sans-serif", 18),
            )
            .map_err(plot_error)?;
        let (left, right) = root.split_horizontally(700);
        // the tray from above, equal axes
        let all = || {
            footprints
                .iter()
                .flatten()
                .chain(regions.iter().flat_map(|r| r.0.iter()))
        };
        let (x0, x1) = range(all().map(|p| p.0));
        let (y0, y1) = range(all().map(|p| p.1));
        let half = 0.5 * (x1 - x0).max(y1 - y0) * 1.1;
        let (mx, my) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let (x0, x1, y0, y1) = (mx - half, mx + half, my - half, my + half);
        let clamp = |p: &(f64, f64)| (p.0.clamp(x0, x1), p.1.clamp(y0, y1));
        let mut chart = ChartBuilder::on(&left)
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .caption(
                "the tray from above: footprints, tipping regions, zero-moment points",
                ("sans-serif", 16),
            )
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("tray x [mm]")
            .y_desc("tray y [mm]")
            .draw()
            .map_err(plot_error)?;
        for (i, c) in plan.carried.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(footprints[i].iter().map(clamp), BLACK))
                .map_err(plot_error)?;
            chart
                .draw_series(LineSeries::new(
                    regions[i].0.iter().map(clamp),
                    color.mix(0.5),
                ))
                .map_err(plot_error)?;
            chart
                .draw_series(LineSeries::new(
                    regions[i].1.iter().map(clamp),
                    color.mix(0.25),
                ))
                .map_err(plot_error)?;
            chart
                .draw_series(LineSeries::new(
                    traces[i].iter().map(clamp),
                    color.stroke_width(2),
                ))
                .map_err(plot_error)?
                .label(format!(
                    "{} (tipping {:.3})",
                    c.name, plan.objects[i].max_tipping_usage
                ))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        // each object's tipping usage
        let t1 = (plan.ticks().saturating_sub(1) as f64 * plan.period).max(1e-3);
        let bound = plan.verification.balance.bound;
        let (_, u1) = range(usages.iter().flatten().map(|p| p.1).chain([bound]));
        let mut chart = ChartBuilder::on(&right)
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .caption("tipping usage of the static limit", ("sans-serif", 16))
            .build_cartesian_2d(0.0..t1, 0.0..u1 * 1.05)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc("usage")
            .draw()
            .map_err(plot_error)?;
        chart
            .draw_series(LineSeries::new([(0.0, bound), (t1, bound)], BLACK.mix(0.5)))
            .map_err(plot_error)?
            .label(format!("bound {bound:.3}"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.5)));
        for (i, c) in plan.carried.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(
                    usages[i].iter().map(|p| (p.0, p.1.min(u1 * 1.05))),
                    color.stroke_width(2),
                ))
                .map_err(plot_error)?
                .label(c.name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

/// Write [`tray_svg`] to `file` atomically.
///
/// # Errors
/// As [`tray_svg`], and [`WaiterError::Io`].
pub fn write_tray_svg(robot: &Robot, plan: &Plan, file: &Path) -> Result<()> {
    write_svg(file, &tray_svg(robot, plan)?)
}
