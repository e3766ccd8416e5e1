//! The level planner: the tray path through the via points at each
//! segment's caps ([`crate::path`]), reachability, the closed-loop
//! resolved rate at 1 kHz, and the independent verification
//! ([`crate::verify`]). A tilting plan is the same pipeline with the tray
//! turned by a [`TiltReference`]; [`crate::tilt_search`] chooses its caps.

use nalgebra::{Matrix3, Vector3, Vector6};
use waiter_kinematics::{Chain, Frame, IkSettings, InverseKinematics};
use waiter_stability::{LimitSettings, RockingSettings};

use crate::carried::{Carried, Placed, PlannedObject};
use crate::error::{Result, WaiterError};
use crate::path::{plan_path, PathLimits, TrayPath};
use crate::request::*;
use crate::robot::Robot;
use crate::tilt::TiltReference;
use crate::tilt_screen::{Linearization, Progress};
use crate::verify::{verify, PayloadCheck, Reference};

/// The first stage of a plan: the start (checked), the objects carried
/// (each placed on the tray, with its balance condition) and the tray path
/// with every segment's profile; no stream yet. Cheap next to the stream
/// and its verification (a profile per segment), so the tilting search
/// bounds its candidates with it.
pub(crate) struct PathStage {
    /// The start configuration.
    pub start: Vec<f64>,
    /// The tray frame there.
    pub start_frame: Frame,
    /// The payload's limit settings (the request's margin).
    pub limit_settings: LimitSettings,
    /// The objects carried: the request's payload, or its tray's objects.
    pub objects: Vec<Placed>,
    /// The tray path.
    pub path: TrayPath,
}

/// The objects `request` carries, placed on the tray at `start_frame`:
/// its tray's, or its payload, whose `+x` is the first segment's
/// horizontal direction turned by the payload's yaw (the tray, and so the
/// payload, keeps its yaw).
fn placed_objects(
    request: &PlanRequest,
    start_frame: &Frame,
    first_horizontal: &Vector3<f64>,
    settings: &LimitSettings,
) -> Result<Vec<Placed>> {
    if let Some(tray) = &request.tray {
        return Ok(tray
            .carried(settings)?
            .into_iter()
            .map(|c| Placed::on_tray(c, &start_frame.rotation, first_horizontal))
            .collect());
    }
    let heading = first_horizontal.y.atan2(first_horizontal.x) + request.payload_yaw;
    let (sin, cos) = heading.sin_cos();
    // the payload's x axis in the tray frame: the first segment seen from
    // the tray, turned by the payload's yaw
    let along_tray = start_frame.rotation.transpose() * first_horizontal;
    let payload_angle = along_tray.y.atan2(along_tray.x) + request.payload_yaw;
    Ok(vec![Placed {
        carried: Carried::payload(&request.payload, payload_angle, settings)?,
        // base -> payload: the transpose of the payload's axes in the base
        // frame
        base_to_payload: [[cos, sin, 0.0], [-sin, cos, 0.0], [0.0, 0.0, 1.0]],
        first_direction: request.payload_direction(),
    }])
}

/// [`PathStage`] of a valid request.
pub(crate) fn path_stage(
    robot: &Robot,
    request: &PlanRequest,
    scale: f64,
    tilt_caps: Option<&TiltCaps>,
) -> Result<PathStage> {
    let (start, start_frame) = start_of(robot, request)?;
    let mut limit_settings = LimitSettings::default();
    if let Some(m) = request.margin {
        limit_settings.margin = m;
    }
    let origin = start_frame.translation;
    let relative: Vec<Vector3<f64>> = request
        .points
        .iter()
        .map(|p| Vector3::new(p[0], p[1], p[2]))
        .collect();
    // The payload's +x: the first segment with a horizontal part, turned
    // by the payload's yaw; the tray (and so the payload) keeps its yaw.
    let first_horizontal = {
        let mut from = Vector3::zeros();
        let mut found = Vector3::x();
        for &to in &relative {
            let d = to - from;
            let h = d.x.hypot(d.y);
            if h > 0.0 {
                found = Vector3::new(d.x / h, d.y / h, 0.0);
                break;
            }
            from = to;
        }
        found
    };
    let objects = placed_objects(request, &start_frame, &first_horizontal, &limit_settings)?;
    let path_objects: Vec<_> = objects.iter().map(Placed::path_object).collect();
    let path_limits = PathLimits {
        objects: &path_objects,
        margin: limit_settings.margin,
        gravity: limit_settings.gravity,
        overrides: (request.accel, request.decel),
        settings: &limit_settings,
        velocity: request.velocity * tilt_caps.map_or(1.0, |_| scale),
        jerk: tilt_caps.map_or(request.jerk, |t| t.jerk),
        order: request.order,
        method: request.method,
        effort_weight: request.effort_weight,
        scale: tilt_caps.map_or(scale, |_| 1.0),
        tilt: tilt_caps.map(|t| t.load_angle),
        higher: tilt_caps.map_or(&[], |t| &t.higher),
    };
    let path = plan_path(origin, &relative, request.blend, &path_limits)?;
    Ok(PathStage {
        start,
        start_frame,
        limit_settings,
        objects,
        path,
    })
}

/// One plan: a level tray (`tilt` `None`), or a tilting one with the
/// profile's caps; the request is valid.
pub(crate) fn plan_with(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
    scale: f64,
    tilt_caps: Option<&TiltCaps>,
) -> Result<Plan> {
    let stage = path_stage(robot, request, scale, tilt_caps)?;
    plan_from_stage(robot, request, settings, scale, tilt_caps, stage, None)
}

/// The rest of [`plan_with`] after its [`PathStage`]: reachability, the
/// stream and its verification.
pub(crate) fn plan_from_stage(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
    scale: f64,
    tilt_caps: Option<&TiltCaps>,
    stage: PathStage,
    record: Option<&mut Linearization>,
) -> Result<Plan> {
    let chain = robot.working_chain();
    let PathStage {
        start,
        start_frame,
        limit_settings,
        objects,
        path,
    } = stage;
    let reports = objects
        .iter()
        .map(|o| o.first_limits(&limit_settings))
        .collect::<Result<Vec<_>>>()?;
    let (nominal_limits, nominals) = nominal_limits(&objects, &reports, &limit_settings)?;
    let solution = path.segments()[0].solution.clone();
    let caps = path.segments()[0].limits;

    check_reachable(chain, &start, &start_frame, &path)?;
    let (reference, in_tray) = stream_reference(
        request,
        settings,
        tilt_caps,
        &start_frame,
        &objects,
        &limit_settings,
        &path,
    )?;
    let (positions, velocities) = generate(chain, &start, &reference, settings, record)?;
    // a straight move: its horizontal direction (base frame)
    let straight = (path.segments().len() == 1).then(|| {
        let u = path.segments()[0].direction;
        let h = u.x.hypot(u.y);
        [u.x / h, u.y / h]
    });
    let blocks = objects
        .iter()
        .map(|o| o.rocking_blocks(straight, limit_settings.gravity))
        .collect::<Result<Vec<_>>>()?;
    let rockings: Vec<RockingSettings> = objects
        .iter()
        .map(|o| RockingSettings {
            gravity: limit_settings.gravity,
            friction: o.carried.payload.friction(),
            ..RockingSettings::default()
        })
        .collect();
    let bound = (limit_settings.margin * (1.0 + settings.verify.acceleration_tolerance)).min(1.0);
    let on_tray = request.tray.is_some();
    let checks: Vec<PayloadCheck> = objects
        .iter()
        .zip(&blocks)
        .zip(&rockings)
        .map(|((o, blocks), rocking)| PayloadCheck {
            name: on_tray.then_some(o.carried.name.as_str()),
            balance: &o.carried.balance,
            in_tray: o.carried.in_tray,
            offset: o.carried.offset,
            centre: on_tray
                .then(|| o.carried.balance.mass_distribution())
                .flatten()
                .map(|m| {
                    let c = m.centre_of_mass;
                    o.carried.offset + o.carried.in_tray * Vector3::new(c[0], c[1], c[2])
                }),
            bound,
            gravity: limit_settings.gravity,
            blocks,
            rocking,
        })
        .collect();
    let tilt_reference = reference.tilt;
    let verification = verify(
        chain,
        &start,
        &velocities,
        &reference,
        &checks,
        &settings.verify,
    )
    .map_err(|mut failure| {
        // name the segment moving at the failing tick
        if path.segments().len() > 1 {
            failure.segment = Some(path.segment_at(reference.time(failure.tick)) + 1);
        }
        WaiterError::Verification(failure)
    })?;
    let (time_scale, period) = (reference.time_scale, reference.period);
    // the object that sets the speed-up limit along the first segment
    // gives the summary's report
    let binding = |pick: fn(&waiter_stability::TrayLimits) -> f64| {
        (0..reports.len())
            .min_by(|&a, &b| pick(&reports[a].limits).total_cmp(&pick(&reports[b].limits)))
            .unwrap_or(0)
    };
    let (up, down) = (binding(|l| l.speed_up), binding(|l| l.braking));
    // a path without a horizontal part is capped by the vertical limit
    // alone: no object binds
    let horizontal = path
        .segments()
        .iter()
        .any(|s| s.direction.x.hypot(s.direction.y) > 0.0);
    let planned = objects
        .iter()
        .zip(&reports)
        .zip(&verification.payloads)
        .zip(nominals)
        .enumerate()
        .map(|(i, (((o, report), v), nominal))| PlannedObject {
            name: o.carried.name.clone(),
            limits: report.limits,
            nominal_limits: nominal,
            binds_speed_up: horizontal && i == up,
            binds_braking: horizontal && i == down,
            max_tipping_usage: v.balance.max_tipping_usage,
            max_sliding_usage: v.balance.max_sliding_usage,
            max_tilt_rad: v.max_tilt_rad,
        })
        .collect();
    let first = &objects[0];
    let r = first.base_to_payload;
    Ok(Plan {
        joint_names: chain.joints().iter().map(|j| j.name.clone()).collect(),
        limit_report: reports[up],
        nominal_limits,
        limits: caps,
        solution,
        path,
        time_scale,
        period,
        positions,
        velocities,
        verification,
        fit_scale: scale,
        base_to_payload: Matrix3::from_row_slice(&[
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
        ]),
        balance: first.carried.balance.clone(),
        margin: limit_settings.margin,
        velocity_cap: request.velocity * scale,
        jerk_cap: tilt_caps.map_or(request.jerk * scale, |t| t.jerk),
        tilt: None,
        tilt_declined: None,
        tilt_reference,
        start_rotation: start_frame.rotation,
        in_tray,
        redundancy: settings.redundancy.unwrap_or(Redundancy::MinimumNorm),
        objects: planned,
        carried: objects.into_iter().map(|o| o.carried).collect(),
    })
}

/// For uncertain objects, the limits along the first segment at their
/// nominal values: the tightest over the objects, a known object counting
/// with its `reports` entry (`None` when none is uncertain), and each
/// object's (`None` for a known one).
fn nominal_limits(
    objects: &[Placed],
    reports: &[waiter_stability::LimitReport],
    settings: &LimitSettings,
) -> Result<(
    Option<waiter_stability::TrayLimits>,
    Vec<Option<waiter_stability::TrayLimits>>,
)> {
    let each = objects
        .iter()
        .map(|o| match o.carried.payload.uncertainty() {
            Some(_) => Ok(Some(
                o.carried
                    .payload
                    .nominal()
                    .limits(o.first_direction, settings)?
                    .limits,
            )),
            None => Ok(None),
        })
        .collect::<Result<Vec<_>>>()?;
    if each.iter().all(Option::is_none) {
        return Ok((None, each));
    }
    let mut tightest = waiter_stability::TrayLimits {
        speed_up: f64::INFINITY,
        braking: f64::INFINITY,
    };
    for (report, nominal) in reports.iter().zip(&each) {
        // a known object's own limits along the first segment
        let limits = nominal.unwrap_or(report.limits);
        tightest.speed_up = tightest.speed_up.min(limits.speed_up);
        tightest.braking = tightest.braking.min(limits.braking);
    }
    Ok((Some(tightest), each))
}

/// Every via point and the end must be reachable with the tray at its start
/// orientation: IK from the start, point by point.
///
/// # Errors
/// [`WaiterError::Unreachable`] naming the segment (exit 3).
fn check_reachable(
    chain: &Chain,
    start: &[f64],
    start_frame: &Frame,
    path: &TrayPath,
) -> Result<()> {
    let mut ik = InverseKinematics::new(chain, IkSettings::default())?;
    let mut seed = start.to_vec();
    let mut q_goal = vec![0.0; chain.dof()];
    for (i, point) in path.points()[1..].iter().enumerate() {
        let mut goal = *start_frame;
        goal.translation = *point;
        ik.solve(chain, &goal.to_isometry(), &seed, &mut q_goal)
            .map_err(|source| WaiterError::Unreachable {
                segment: i + 1,
                source,
            })?;
        seed.copy_from_slice(&q_goal);
    }

    Ok(())
}

/// The reference a candidate's stream follows (its ticks, time scale and
/// tilt) and the payload's axes in the tray frame.
#[allow(clippy::too_many_arguments)]
pub(crate) fn stream_reference<'a>(
    request: &PlanRequest,
    settings: &PlanSettings,
    tilt_caps: Option<&TiltCaps>,
    start_frame: &Frame,
    objects: &[Placed],
    limit_settings: &LimitSettings,
    path: &'a TrayPath,
) -> Result<(Reference<'a>, Matrix3<f64>)> {
    let period = 1.0 / settings.rate;
    let duration = path.duration();
    if duration > MAX_STREAM_DURATION {
        return Err(WaiterError::TooLong {
            duration,
            limit: MAX_STREAM_DURATION,
        });
    }
    let steps = (duration * settings.rate - 1e-9).ceil().max(1.0) as usize;
    let time_scale = duration / (steps as f64 * period);
    let in_tray = objects[0].carried.in_tray;
    let tilt_reference = match (tilt_caps, request.tilt) {
        (Some(_), Some(asked)) => Some(TiltReference {
            start_rotation: start_frame.rotation,
            centre_of_mass: common_centre_of_mass(objects)?,
            gravity: limit_settings.gravity,
            max_tilt: asked.max_tilt,
            compensation: tilt_caps.map_or(1.0, |t| t.compensation),
        }),
        _ => None,
    };
    let reference = Reference {
        start: *start_frame,
        path,
        time_scale,
        period,
        steps,
        tilt: tilt_reference,
    };
    Ok((reference, in_tray))
}

/// The point a tilting tray turns about and compensates (tray frame, m):
/// the payload's centre of mass, or the common centre of mass of a tray's
/// objects (each object's own mass at its own centre of mass, at its
/// place).
///
/// # Errors
/// [`WaiterError::InvalidArgument`] naming an object without parts.
fn common_centre_of_mass(objects: &[Placed]) -> Result<Vector3<f64>> {
    let without_parts = |c: &Carried| WaiterError::InvalidArgument {
        name: if c.on_tray { "tray" } else { "payload" },
        value: format!("`{}`", c.name),
        reason: "a tilting tray needs the payload's parts (its centre of mass and \
                 inertia) for the rotation terms"
            .into(),
    };
    if let [only] = objects {
        let c = &only.carried;
        let (Some(distribution), Some(_)) = (c.balance.mass_distribution(), c.payload.geometry())
        else {
            return Err(without_parts(c));
        };
        let m = distribution.centre_of_mass;
        return Ok(c.in_tray * Vector3::new(m[0], m[1], m[2]));
    }
    crate::carried::common_centre_of_mass(objects.iter().map(|o| &o.carried)).map_err(without_parts)
}

/// The start configuration (the request's, else the robot's default: the
/// ready pose for the Panda, the middle of the joint ranges for a custom
/// chain) and the tray frame there, checked: the right length, finite,
/// strictly inside the joint limits and the tray level within
/// [`PlanRequest::max_start_tilt`]. Each refusal is invalid input naming
/// `start`, and says when the start was the default one.
///
/// # Errors
/// [`WaiterError::InvalidArgument`] naming `start`; kinematics errors for
/// a start of the wrong length.
pub fn start_of(robot: &Robot, request: &PlanRequest) -> Result<(Vec<f64>, Frame)> {
    let chain = robot.working_chain();
    let (start, given) = match &request.start {
        Some(s) => (s.clone(), true),
        None => (robot.default_configuration(), false),
    };
    let which = if given {
        String::new()
    } else if robot.is_panda() {
        "the default start (the ready pose): ".to_string()
    } else {
        "the default start (the middle of every joint's range): ".to_string()
    };
    let hint = if given {
        ""
    } else {
        "; give a start configuration"
    };
    // Typed errors for a bad start (length, NaN) before anything else, and
    // a start on or beyond a position limit is refused as the robot would.
    if start.len() != chain.dof() {
        return Err(WaiterError::InvalidArgument {
            name: "start",
            value: format!("{} numbers", start.len()),
            reason: format!(
                "the chain has {} joints: give one position each (rad)",
                chain.dof()
            ),
        });
    }
    for (i, (q, joint)) in start.iter().zip(chain.joints()).enumerate() {
        let l = joint.limits;
        if !(*q > l.lower && *q < l.upper) {
            return Err(WaiterError::InvalidArgument {
                name: "start",
                value: format!("{which}q{} = {}", i + 1, crate::error::short(*q)),
                reason: format!(
                    "must be strictly inside joint {} `{}`'s limits [{}, {}] rad{hint}",
                    i + 1,
                    joint.name,
                    crate::error::short(l.lower),
                    crate::error::short(l.upper)
                ),
            });
        }
    }
    let start_frame = chain.tip_frame(&start)?;
    // The tray must start level (its normal along world +z) unless a tilt
    // was asked for: "level" is not "as at the start pose".
    let normal = start_frame.rotation.column(2);
    let tilt = normal.x.hypot(normal.y).atan2(normal.z);
    if tilt.is_nan() || tilt > request.max_start_tilt {
        return Err(WaiterError::InvalidArgument {
            name: "start",
            value: format!("{which}a tray {} degrees off level", degrees(tilt)),
            reason: format!(
                "the tray must start level within {} degrees (max_start_tilt {} rad){hint}",
                degrees(request.max_start_tilt),
                crate::error::short(request.max_start_tilt)
            ),
        });
    }
    Ok((start, start_frame))
}

/// An angle (rad) in degrees for a message: three decimals, or three
/// significant digits below a thousandth of a degree.
fn degrees(angle: f64) -> String {
    let d = angle.to_degrees();
    if d.abs() >= 1e-3 || d == 0.0 {
        format!("{d:.3}")
    } else {
        format!("{d:.3e}")
    }
}

/// Closed-loop resolved rate along the reference, integrated as the robot
/// integrates (`q[k+1] = q[k] + dq[k] * period`). Command 0 and the two
/// after the profile ends are zero (the stream starts and ends at rest);
/// the reference starts moving at tick 1 ([`Reference`]).
pub(crate) fn generate(
    chain: &Chain,
    start: &[f64],
    reference: &Reference,
    settings: &PlanSettings,
    mut record: Option<&mut Linearization>,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let n = chain.dof();
    let ticks = reference.steps + 3;
    let mut positions = vec![0.0; ticks * n];
    let mut velocities = vec![0.0; ticks * n];
    let mut rate = resolved_rate(
        chain,
        settings.redundancy.unwrap_or(Redundancy::MinimumNorm),
        settings.resolved_rate,
    )?;
    let mut q = start.to_vec();
    let mut dq = vec![0.0; n];
    // the pose ahead of each tick is the next tick's own: computed once
    let mut ahead = reference.pose(1);
    let mut progress = Progress::new(reference);
    for k in 0..ticks {
        positions[k * n..(k + 1) * n].copy_from_slice(&q);
        if k == 0 || k > reference.steps {
            dq.fill(0.0);
        } else {
            let tip: Frame = chain.tip_frame(&q)?;
            let (now, turned) = ahead;
            ahead = reference.pose(k + 1);
            let (next, turned_next) = ahead;
            let feed_forward = (next - now) / reference.period;
            let linear = feed_forward + (now - tip.translation) * settings.position_gain;
            let mut angular = waiter_kinematics::orientation_error(&turned, &tip.rotation)
                * settings.orientation_gain;
            // the rotation from this tick's orientation to the next's, as
            // the position's feed-forward (world frame)
            let turning = if reference.tilt.is_some() {
                waiter_kinematics::rotation_log(&(turned_next * turned.transpose()))
                    / reference.period
            } else {
                Vector3::zeros()
            };
            angular += turning;
            let twist = Vector6::new(
                linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
            );
            rate.step(chain, &q, &twist, start, &mut dq)?;
            if let Some(record) = record.as_deref_mut() {
                // the feed-forward alone: the feedback stays in the base's
                // null-space term, so the base predicts itself exactly
                let feed = Vector6::new(
                    feed_forward.x,
                    feed_forward.y,
                    feed_forward.z,
                    turning.x,
                    turning.y,
                    turning.z,
                );
                record.push(progress.at(reference, k), &rate, &feed, &dq)?;
            }
        }
        velocities[k * n..(k + 1) * n].copy_from_slice(&dq);
        for (qi, dqi) in q.iter_mut().zip(&dq) {
            *qi += dqi * reference.period;
        }
    }
    Ok((positions, velocities))
}

/// A level plan of a valid request at `scale` (the robot's limits known:
/// [`crate::plan::plan_scaled`] checks them).
///
/// # Errors
/// As [`crate::plan::plan_scaled`].
pub(crate) fn plan_level(
    robot: &Robot,
    request: &PlanRequest,
    settings: &PlanSettings,
    scale: f64,
) -> Result<Plan> {
    request.validate()?;
    settings.validate()?;
    plan_with(robot, request, settings, scale, None)
}
