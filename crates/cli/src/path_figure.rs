//! `waiter plot` of a path through via points: top and side views, the
//! speed, and the payload's load inside its admissible region.

use std::path::Path;

use plotters::prelude::*;

use waiter::error::Result;
use waiter::plan::Plan;

use crate::figures::{draw_legend, plot_error, range, write_svg, PALETTE};

/// `waiter plot` of a path: the top view (the polyline through the points,
/// the planned path, each via point's blend circle), the side view (height
/// against the horizontal distance travelled), the speed against time with
/// the cap, and the payload's load (its horizontal acceleration in the
/// payload frame, scaled to the effective gravity `g / (g + a_z)`) inside
/// its admissible region with the margin, sampled at every other tick.
///
/// # Errors
/// [`WaiterError::Io`] if plotters fails; [`WaiterError::Stability`] for the
/// payload's limits.
pub fn path_svg(plan: &Plan, payload: &waiter_stability::Payload, velocity: f64) -> Result<String> {
    let path = &plan.path;
    let scale = plan.time_scale;
    let times: Vec<f64> = (0..plan.ticks())
        .step_by(2)
        .map(|k| (k.saturating_sub(1) as f64 * plan.period * scale).min(path.duration()))
        .collect();
    let states: Vec<_> = times.iter().map(|&t| path.state_at(t)).collect();
    let origin = path.points()[0];
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1200, 1000)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root
            .titled(
                &format!(
                    "waiter plan: {} segments, {:.3} s (stop-and-go {:.3} s), blend {} m",
                    path.segments().len(),
                    path.duration(),
                    path.stop_and_go_duration(),
                    path.blend()
                ),
                ("sans-serif", 20),
            )
            .map_err(plot_error)?;
        let areas = root.split_evenly((2, 2));
        // top view, equal axes (cm from the start)
        let cm = |v: f64| 100.0 * v;
        let xy: Vec<(f64, f64)> = states
            .iter()
            .map(|s| (cm(s.position.x - origin.x), cm(s.position.y - origin.y)))
            .collect();
        let corners: Vec<(f64, f64)> = path
            .points()
            .iter()
            .map(|p| (cm(p.x - origin.x), cm(p.y - origin.y)))
            .collect();
        let (x0, x1) = range(corners.iter().map(|p| p.0).chain(xy.iter().map(|p| p.0)));
        let (y0, y1) = range(corners.iter().map(|p| p.1).chain(xy.iter().map(|p| p.1)));
        let half = 0.5 * (x1 - x0).max(y1 - y0) + cm(path.blend());
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let mut top = ChartBuilder::on(&areas[0])
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .caption("top view", ("sans-serif", 16))
            .build_cartesian_2d(cx - half..cx + half, cy - half..cy + half)
            .map_err(plot_error)?;
        top.configure_mesh()
            .x_desc("x [cm]")
            .y_desc("y [cm]")
            .draw()
            .map_err(plot_error)?;
        top.draw_series(LineSeries::new(corners.iter().copied(), BLACK.mix(0.4)))
            .map_err(plot_error)?
            .label("points")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.4)));
        top.draw_series(LineSeries::new(
            xy.iter().copied(),
            PALETTE[0].stroke_width(2),
        ))
        .map_err(plot_error)?
        .label("tray")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], PALETTE[0]));
        let blend = cm(path.blend());
        for &(x, y) in &corners[1..corners.len() - 1] {
            let circle: Vec<(f64, f64)> = (0..=64)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / 64.0;
                    (x + blend * a.cos(), y + blend * a.sin())
                })
                .collect();
            top.draw_series(LineSeries::new(circle, PALETTE[3].mix(0.7)))
                .map_err(plot_error)?;
        }
        top.draw_series(corners.iter().map(|&p| Circle::new(p, 4, BLACK.filled())))
            .map_err(plot_error)?;
        draw_legend(&mut top, SeriesLabelPosition::MiddleRight)?;
        // side view: height against the horizontal distance travelled
        let mut travelled = 0.0;
        let mut side = Vec::with_capacity(states.len());
        for (k, s) in states.iter().enumerate() {
            if k > 0 {
                let d = s.position - states[k - 1].position;
                travelled += d.x.hypot(d.y);
            }
            side.push((cm(travelled), cm(s.position.z - origin.z)));
        }
        let (sx0, sx1) = range(side.iter().map(|p| p.0));
        let (sz0, sz1) = range(side.iter().map(|p| p.1).chain([-1.0, 1.0]));
        let mut chart = ChartBuilder::on(&areas[1])
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .caption("side view", ("sans-serif", 16))
            .build_cartesian_2d(sx0..sx1, sz0..sz1)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("horizontal distance travelled [cm]")
            .y_desc("height [cm]")
            .draw()
            .map_err(plot_error)?;
        chart
            .draw_series(LineSeries::new(side, PALETTE[1].stroke_width(2)))
            .map_err(plot_error)?;
        // speed against time, with the cap
        let speed: Vec<(f64, f64)> = times
            .iter()
            .zip(&states)
            .map(|(t, s)| (t / scale, s.velocity.norm() * scale))
            .collect();
        let (t0, t1) = range(speed.iter().map(|p| p.0));
        let mut chart = ChartBuilder::on(&areas[2])
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .caption("speed along the path", ("sans-serif", 16))
            .build_cartesian_2d(t0..t1, 0.0..velocity * 1.15)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc("|v| [m/s]")
            .draw()
            .map_err(plot_error)?;
        chart
            .draw_series(LineSeries::new(speed, PALETTE[2].stroke_width(2)))
            .map_err(plot_error)?;
        chart
            .draw_series(LineSeries::new(
                [(t0, velocity), (t1, velocity)],
                BLACK.mix(0.6),
            ))
            .map_err(plot_error)?;
        // the load inside the admissible region (payload frame)
        let settings = waiter_stability::LimitSettings::default();
        let g = settings.gravity;
        let heading = {
            let d = path.points()[1] - origin;
            d.y.atan2(d.x)
        };
        let (sin, cos) = heading.sin_cos();
        let load: Vec<(f64, f64)> = states
            .iter()
            .map(|s| {
                let a = s.acceleration * scale * scale;
                let f = g / (g + a.z);
                (f * (cos * a.x + sin * a.y), f * (-sin * a.x + cos * a.y))
            })
            .collect();
        let mut region = Vec::with_capacity(181);
        for k in 0..=180 {
            let a = std::f64::consts::TAU * k as f64 / 180.0;
            let reach = payload
                .limits([a.cos(), a.sin()], &settings)?
                .limits
                .speed_up;
            region.push((reach * a.cos(), reach * a.sin()));
        }
        let extent = region
            .iter()
            .chain(&load)
            .fold(0.0f64, |m, p| m.max(p.0.abs()).max(p.1.abs()))
            .min(4.0 * plan.limits.speed_up.max(plan.limits.braking))
            * 1.1;
        let mut chart = ChartBuilder::on(&areas[3])
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .caption(
                "payload load in its admissible region (margin)",
                ("sans-serif", 16),
            )
            .build_cartesian_2d(-extent..extent, -extent..extent)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("a_x g / (g + a_z) [m/s^2], payload frame")
            .y_desc("a_y g / (g + a_z) [m/s^2]")
            .draw()
            .map_err(plot_error)?;
        chart
            .draw_series(LineSeries::new(
                region
                    .iter()
                    .map(|&(x, y)| (x.clamp(-extent, extent), y.clamp(-extent, extent))),
                BLACK.mix(0.6),
            ))
            .map_err(plot_error)?;
        chart
            .draw_series(LineSeries::new(load, PALETTE[4].stroke_width(2)))
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

/// Write [`path_svg`] to `file` atomically.
///
/// # Errors
/// As [`path_svg`], and [`WaiterError::Io`].
pub fn write_path_svg(
    plan: &Plan,
    payload: &waiter_stability::Payload,
    velocity: f64,
    file: &Path,
) -> Result<()> {
    write_svg(file, &path_svg(plan, payload, velocity)?)
}
