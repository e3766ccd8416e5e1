//! SVG figures (plotters): the paper's Figs. 4-7, the rocking of the
//! plywood block, and `waiter plot` of a planned move.

use std::path::Path;

use plotters::prelude::*;
use rayon::prelude::*;
use waiter_mintime::{
    divide_and_concur, minimum_time, optimize, Objective, OptimizeSettings, Request,
};
use waiter_scurve::SCurve;
use waiter_stability::{simulate_observed, RockingSettings, PAPER_GRAVITY};

use waiter::error::{Result, WaiterError};
use waiter::output::write_atomically;
use waiter::paper::EXPERIMENT;
use waiter::plan::Plan;

/// Figure size (px): readable at 800 x 600.
pub const SIZE: (u32, u32) = (800, 600);

/// Size of `waiter plot` (px): five stacked panels.
pub const PLOT_SIZE: (u32, u32) = (1000, 1500);

/// One curve.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// `(x, y)` points.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
}

/// One panel of stacked line plots sharing the x axis.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Y axis label with units.
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series>,
    /// Horizontal limit lines: label, value.
    pub limits: Vec<(String, f64)>,
}

/// The palette for series, in order.
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

pub(crate) fn plot_error(e: impl std::fmt::Display) -> WaiterError {
    WaiterError::Io {
        path: "figure".into(),
        action: "draw",
        source: std::io::Error::other(format!("plotting failed: {e}")),
    }
}

/// Draw a chart's legend at `position`: white, framed.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(plot_error)
}

pub(crate) fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// Stacked line panels as an SVG string.
///
/// # Errors
/// [`WaiterError::Io`] if plotters fails.
pub fn panels_svg(title: &str, x_label: &str, panels: &[Panel]) -> Result<String> {
    panels_svg_sized(title, x_label, panels, SIZE)
}

/// [`panels_svg`] at a given size (px).
///
/// # Errors
/// [`WaiterError::Io`] if plotters fails.
pub fn panels_svg_sized(
    title: &str,
    x_label: &str,
    panels: &[Panel],
    size: (u32, u32),
) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(plot_error)?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        let (x0, x1) = range(
            panels
                .iter()
                .flat_map(|p| p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0))),
        );
        for (area, panel) in areas.iter().zip(panels) {
            let (y0, y1) = range(
                panel
                    .series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|q| q.1))
                    .chain(panel.limits.iter().map(|l| l.1)),
            );
            let mut chart = ChartBuilder::on(area)
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(70)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(plot_error)?;
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(panel.y_label.as_str())
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(plot_error)?;
            for s in &panel.series {
                let color = s.color;
                chart
                    .draw_series(LineSeries::new(
                        s.points.iter().copied(),
                        color.stroke_width(2),
                    ))
                    .map_err(plot_error)?
                    .label(s.name.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
            }
            for (name, value) in &panel.limits {
                let v = *value;
                chart
                    .draw_series(LineSeries::new([(x0, v), (x1, v)], BLACK.mix(0.6)))
                    .map_err(plot_error)?
                    .label(name.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.6))
                    });
            }
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

pub(crate) fn write_svg(path: &Path, svg: &str) -> Result<()> {
    write_atomically(path, |w| {
        w.write_all(svg.as_bytes())
            .map_err(|source| WaiterError::Io {
                path: path.display().to_string(),
                action: "write",
                source,
            })
    })
}

fn layer_series(profile: &SCurve, layer: usize, name: &str, color: RGBColor) -> Series {
    let n = 600;
    let points = (0..=n)
        .map(|i| {
            let t = profile.duration() * i as f64 / n as f64;
            (t, profile.state_at(t).layer(layer))
        })
        .collect();
    Series {
        name: name.into(),
        points,
        color,
    }
}

fn profile_panels(profile: &SCurve, layers: &[(usize, &str, &str)]) -> Vec<Panel> {
    layers
        .iter()
        .enumerate()
        .map(|(i, &(layer, name, unit))| Panel {
            y_label: unit.into(),
            series: vec![layer_series(
                profile,
                layer,
                name,
                PALETTE[i % PALETTE.len()],
            )],
            limits: Vec::new(),
        })
        .collect()
}

/// A heat map of `values[iy][ix]` over `xs` x `ys` with a colour bar.
///
/// # Errors
/// [`WaiterError::Io`] if plotters fails.
pub fn heat_map_svg(
    title: &str,
    axes: (&str, &str),
    xs: &[f64],
    ys: &[f64],
    values: &[Vec<f64>],
    bar_label: &str,
) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(plot_error)?;
        let (map, bar) = root.split_horizontally(640);
        let (lo, hi) = values
            .iter()
            .flatten()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let colour = |v: f64| {
            let u = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
            ViridisRGB::get_color(u)
        };
        let dx = xs.get(1).map_or(1.0, |x| x - xs[0]);
        let dy = ys.get(1).map_or(1.0, |y| y - ys[0]);
        let mut chart = ChartBuilder::on(&map)
            .margin(10)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (xs[0] - dx / 2.0)..(xs[xs.len() - 1] + dx / 2.0),
                (ys[0] - dy / 2.0)..(ys[ys.len() - 1] + dy / 2.0),
            )
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc(axes.0)
            .y_desc(axes.1)
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .disable_mesh()
            .draw()
            .map_err(plot_error)?;
        chart
            .draw_series(ys.iter().enumerate().flat_map(|(iy, &y)| {
                xs.iter().enumerate().map(move |(ix, &x)| {
                    Rectangle::new(
                        [(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)],
                        colour(values[iy][ix]).filled(),
                    )
                })
            }))
            .map_err(plot_error)?;
        let steps = 50;
        let mut bar_chart = ChartBuilder::on(&bar)
            .margin(10)
            .margin_top(40)
            .y_label_area_size(90)
            .x_label_area_size(40)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(plot_error)?;
        // Readable at the figure's 800 px width: 16 px tick labels with two
        // decimals, an 18 px caption.
        bar_chart
            .configure_mesh()
            .disable_x_axis()
            .disable_mesh()
            .y_labels(6)
            .y_label_formatter(&|v| format!("{v:.2}"))
            .y_label_style(("sans-serif", 16))
            .y_desc(bar_label)
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(plot_error)?;
        bar_chart
            .draw_series((0..steps).map(|i| {
                let a = lo + (hi - lo) * i as f64 / steps as f64;
                let b = lo + (hi - lo) * (i + 1) as f64 / steps as f64;
                Rectangle::new([(0.0, a), (1.0, b)], colour(0.5 * (a + b)).filled())
            }))
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

/// A grid: x values, y values, and `values[iy][ix]`.
pub type Grid = (Vec<f64>, Vec<f64>, Vec<Vec<f64>>);

/// Fig. 4: the minimum total time over a grid of `A1 x A2` (the paper's
/// experiment J = 9, V = 0.3, S = 0.4), computed in parallel; `progress`
/// is told each finished row.
///
/// # Errors
/// Planner errors (none expected on this grid).
pub fn fig4_grid(progress: &(dyn Fn() + Sync)) -> Result<Grid> {
    let (j, v, s) = EXPERIMENT;
    let axis: Vec<f64> = (0..=40).map(|i| 0.2 + 0.025 * i as f64).collect();
    let rows: Vec<Vec<f64>> = axis
        .par_iter()
        .map(|&a2| {
            let row = axis
                .iter()
                .map(|&a1| {
                    minimum_time(&Request::jerk_limited(s, v, a1, a2, j)).map(|x| x.duration())
                })
                .collect::<std::result::Result<Vec<_>, _>>();
            progress();
            row
        })
        .collect::<std::result::Result<Vec<_>, _>>()?;
    Ok((axis.clone(), axis, rows))
}

/// Every figure of `waiter reproduce --figures DIR`, written atomically.
/// Returns the files written.
///
/// # Errors
/// [`WaiterError::Io`], planner errors.
pub fn write_figures(dir: &Path, progress: &(dyn Fn() + Sync)) -> Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|source| WaiterError::Io {
        path: dir.display().to_string(),
        action: "create",
        source,
    })?;
    let mut written = Vec::new();
    let mut put = |name: &str, svg: String| -> Result<()> {
        let path = dir.join(name);
        write_svg(&path, &svg)?;
        written.push(path);
        Ok(())
    };

    let (xs, ys, grid) = fig4_grid(progress)?;
    put(
        "fig4_total_time.svg",
        heat_map_svg(
            "Fig. 4: minimum total time, J = 9 m/s^3, V = 0.3 m/s, S = 0.4 m",
            ("A1 speed-up peak [m/s^2]", "A2 braking peak [m/s^2]"),
            &xs,
            &ys,
            &grid,
            "total time [s]",
        )?,
    )?;

    let fig5 = divide_and_concur(&Request::jerk_limited(0.2, 0.8, 8.0, 4.0, 100.0))?;
    put(
        "fig5_divide_and_concur.svg",
        panels_svg(
            "Fig. 5: divide and concur, J = 100, A1 = 8, A2 = 4, V = 0.8, S = 0.2",
            "t [s]",
            &profile_panels(
                &fig5.profile,
                &[
                    (0, "position", "p [m]"),
                    (1, "velocity", "v [m/s]"),
                    (2, "acceleration", "a [m/s^2]"),
                ],
            ),
        )?,
    )?;

    let fig7_request = Request::jerk_limited(0.2, 0.8, 10.0, 15.0, 100.0);
    let weights = [1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2];
    let mut a1 = Vec::new();
    let mut a2 = Vec::new();
    for &weight in &weights {
        let s = optimize(
            &fig7_request,
            &OptimizeSettings {
                objective: Objective::TimeEffort { weight },
                ..OptimizeSettings::default()
            },
        )?;
        a1.push((weight.log10(), s.reached.speed_up[0]));
        a2.push((weight.log10(), s.reached.braking[0]));
    }
    put(
        "fig6_effort_weight.svg",
        panels_svg(
            "Fig. 6: reached peaks against the effort weight R (eq. 24), Fig. 7 inputs",
            "log10 R [log10(s^2 / (m/s^2)^2)]",
            &[Panel {
                y_label: "reached peak [m/s^2]".into(),
                series: vec![
                    Series {
                        name: "A1 (speed-up)".into(),
                        points: a1,
                        color: PALETTE[0],
                    },
                    Series {
                        name: "A2 (braking)".into(),
                        points: a2,
                        color: PALETTE[1],
                    },
                ],
                limits: Vec::new(),
            }],
        )?,
    )?;

    let fig7 = optimize(&fig7_request, &OptimizeSettings::default())?;
    put(
        "fig7_optimized.svg",
        panels_svg(
            "Fig. 7: optimized where divide and concur fails, J = 100, A1 = 10, A2 = 15, V = 0.8, S = 0.2",
            "t [s]",
            &profile_panels(
                &fig7.profile,
                &[(0, "position", "p [m]"), (1, "velocity", "v [m/s]"), (2, "acceleration", "a [m/s^2]"), (3, "jerk", "j [m/s^3]")],
            ),
        )?,
    )?;

    let plywood = waiter::stability::load_payload(None)?;
    let block = plywood.rocking_block([1.0, 0.0], PAPER_GRAVITY)?;
    let (j, v, s) = EXPERIMENT;
    let mut series = Vec::new();
    for (i, (name, a1, a2)) in [
        ("stable: A1 = A2 = 0.4", 0.4, 0.4),
        ("wobble: A1 = 0.86, A2 = 0.4", 0.86, 0.4),
        ("tips over: A1 = 0.4, A2 = 1.2", 0.4, 1.2),
    ]
    .into_iter()
    .enumerate()
    {
        let profile = minimum_time(&Request::jerk_limited(s, v, a1, a2, j))?.profile;
        let mut points = Vec::new();
        simulate_observed(
            &block,
            |t| profile.state_at(t).acceleration(),
            profile.duration(),
            &RockingSettings::default(),
            |sample| {
                if points
                    .last()
                    .is_none_or(|&(t, _): &(f64, f64)| sample.time - t >= 2e-3)
                {
                    points.push((sample.time, sample.signed_tilt()));
                }
            },
        )?;
        series.push(Series {
            name: name.into(),
            points,
            color: PALETTE[i],
        });
    }
    let wobble = Panel {
        y_label: "tilt [rad], wobble only".into(),
        series: vec![series[1].clone()],
        limits: Vec::new(),
    };
    put(
        "rocking_tilt.svg",
        panels_svg(
            "Plywood block rocking (equivalent block of Table III), J = 9, V = 0.3, S = 0.4",
            "t [s]",
            &[
                Panel {
                    y_label: "tilt [rad] (+ back, - forward)".into(),
                    series,
                    limits: vec![
                        (
                            "tips backward (0.0874 rad)".into(),
                            block.rear.atan2(block.height),
                        ),
                        (
                            "tips forward (-0.0571 rad)".into(),
                            -block.front.atan2(block.height),
                        ),
                    ],
                },
                wobble,
            ],
        )?,
    )?;
    Ok(written)
}

/// `waiter plot`: the tray's position, velocity, acceleration (with the
/// speed-up and braking limits) and jerk, and the seven joint velocities
/// with their limits, over time.
///
/// # Errors
/// [`WaiterError::Io`].
pub fn plan_svg(plan: &Plan, velocity_limits: &[f64]) -> Result<String> {
    let p = &plan.solution.profile;
    let scale = plan.time_scale;
    let ticks = plan.ticks();
    let tray =
        |layer: usize, name: &str, unit: &str, color: RGBColor, limits: Vec<(String, f64)>| Panel {
            y_label: unit.into(),
            series: vec![Series {
                name: name.into(),
                points: (0..ticks)
                    .step_by(2)
                    .map(|k| {
                        let t = k as f64 * plan.period;
                        (
                            t,
                            p.state_at(t * scale).layer(layer) * scale.powi(layer as i32),
                        )
                    })
                    .collect(),
                color,
            }],
            limits,
        };
    let joints = Panel {
        y_label: "dq [rad/s]".into(),
        series: (0..plan.dof())
            .map(|i| Series {
                name: format!("dq{}", i + 1),
                points: (0..ticks)
                    .step_by(2)
                    .map(|k| (k as f64 * plan.period, plan.velocity(k)[i]))
                    .collect(),
                color: PALETTE[i % PALETTE.len()],
            })
            .collect(),
        limits: {
            let largest = plan.velocities.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            // Only the limits near the plotted range, so the curves stay readable.
            let mut l: Vec<f64> = velocity_limits.to_vec();
            l.sort_by(f64::total_cmp);
            l.dedup();
            l.into_iter()
                .filter(|&v| v <= 4.0 * largest.max(0.1))
                .flat_map(|v| [(format!("dq_max {v}"), v), (format!("-dq_max {v}"), -v)])
                .collect()
        },
    };
    panels_svg_sized(
        &format!("waiter plan: {:.3} s, {} ticks", plan.duration(), ticks),
        "t [s]",
        &[
            tray(
                0,
                "tray position along the move",
                "p [m]",
                PALETTE[0],
                Vec::new(),
            ),
            tray(1, "tray velocity", "v [m/s]", PALETTE[1], Vec::new()),
            tray(
                2,
                "tray acceleration",
                "a [m/s^2]",
                PALETTE[2],
                vec![
                    ("speed-up limit".into(), plan.limits.speed_up),
                    ("braking limit".into(), -plan.limits.braking),
                ],
            ),
            tray(3, "tray jerk", "j [m/s^3]", PALETTE[3], Vec::new()),
            joints,
        ],
        PLOT_SIZE,
    )
}

/// Write [`plan_svg`] to `path` atomically.
///
/// # Errors
/// [`WaiterError::Io`].
pub fn write_plan_svg(plan: &Plan, velocity_limits: &[f64], path: &Path) -> Result<()> {
    write_svg(path, &plan_svg(plan, velocity_limits)?)
}
