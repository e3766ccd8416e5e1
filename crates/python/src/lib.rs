//! The Python module `waiter`: the same engine as the command line, from
//! NumPy (pyo3, stable ABI 3.8+; built by maturin, see `pyproject.toml`).
//!
//! - `waiter.plan(...)` -> `Plan`: NumPy arrays `t` (ticks,), `q` and `dq`
//!   (ticks, 7), the summary as a dict equal to `waiter plan --json`, and
//!   `write(path, format)`; it pickles, copies and compares with `==`.
//! - `waiter.profile(distance, velocity, accel, decel, jerk, order, method)`
//!   -> `Profile` with a vectorised `state_at(t)`.
//! - `waiter.Tracker(plan)`: the closed loop for a velocity-controlled arm
//!   (`step(t, q)` -> the (7,) command, `stop(t)`, `retarget(t, point)`,
//!   `brake()`, `.done`), the same tracker as `waiter track`.
//! - `waiter.stability(payload, direction)`, `waiter.fk(q)`,
//!   `waiter.ik(position, rpy, seed)`: the dicts the command line prints.
//!
//! Arguments are what a NumPy user passes ([`convert`]): any number-like
//! for a number, any sequence or array for a vector; a bool is not a
//! number. Errors become Python exceptions: `TypeError` for the wrong kind
//! of argument, `ValueError` for invalid input (exit 2 on the command
//! line, the message naming the Python argument), `waiter.Infeasible` for
//! an infeasible or unsafe request (exit 3; an `ik` target out of reach and
//! a profile too long to sample too), `OSError` for a file (exit 1).
//!
//! # Limitations
//! - A `Tracker` pickles and copies only before anything is asked of it
//!   (as `Tracker(plan, arm_lag)`); once stepped it holds a control loop's
//!   live state and refuses with a `TypeError`.
//! - Arrays are copied out of the plan once per read (`q`, `dq`: 2 x 7 x
//!   ticks doubles); the plan itself stays in Rust.
//! - A plan pickles as its arguments and is planned again when unpickled
//!   (the planner is deterministic: the copy is equal); a payload given as
//!   a file path is read again then.

mod convert;
mod inputs;
mod profiles;
mod tracker;

use inputs::{payload_from, tray_from};
use profiles::{profile, Profile};
use tracker::Tracker;

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};

use waiter::error::{WaiterError, EXIT_INFEASIBLE, EXIT_IO};
use waiter::path::{profile_request, DEFAULT_BLEND};
use waiter::plan::{
    plan as plan_move, plan_fit, PlanRequest, PlanSettings, DEFAULT_JERK, DEFAULT_VELOCITY,
    LEVEL_TOLERANCE,
};
use waiter::profile::{parse_method, plan_profile};
use waiter::robot::Robot;
use waiter::stream::Format;
use waiter_stability::TrayLimits;

create_exception!(
    waiter,
    Infeasible,
    PyException,
    "The request is valid but cannot be carried out safely: no profile, a point out of reach, or a failed verification (the command line's exit status 3)."
);

/// The Python exception for `error`: the command line's message with the
/// Python argument's name, its class by the exit status.
fn to_py(error: WaiterError) -> PyErr {
    let message = message(&error);
    match error.exit_code() {
        EXIT_INFEASIBLE => Infeasible::new_err(message),
        EXIT_IO => PyOSError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// The library's message with the Python argument's name.
fn message(error: &WaiterError) -> String {
    match error {
        WaiterError::InvalidArgument {
            name,
            value,
            reason,
        } => {
            let name = match *name {
                "points" => "move/via",
                "profile_duration" => "distance/velocity",
                other => other,
            };
            format!("{name} is {value}: {reason}")
        }
        other => other.to_string(),
    }
}

/// A JSON value as the Python object `json.loads` makes of it.
fn to_python<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    from_json_text(py, &value.to_string())
}

fn from_json_text<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// The compiled-in Panda, loaded once (robot models are immutable).
fn panda() -> PyResult<&'static Robot> {
    static PANDA: std::sync::OnceLock<Robot> = std::sync::OnceLock::new();
    if let Some(robot) = PANDA.get() {
        return Ok(robot);
    }
    let robot = Robot::panda().map_err(to_py)?;
    Ok(PANDA.get_or_init(|| robot))
}

/// `(dx, dy)` or `(dx, dy, dz)` (m), finite, from any sequence or array.
fn point(name: &str, value: &Bound<'_, PyAny>) -> PyResult<[f64; 3]> {
    let values = convert::vector(name, value, None)?;
    convert::finite(name, &values)?;
    for (i, d) in values.iter().enumerate() {
        convert::within(
            &format!("{name}[{i}]"),
            *d,
            -1e3,
            1e3,
            true,
            "must be within 1 km (m)",
        )?;
    }
    match values[..] {
        [x, y] => Ok([x, y, 0.0]),
        [x, y, z] => Ok([x, y, z]),
        _ => Err(PyValueError::new_err(format!(
            "{name} has {} numbers: expected 2 or 3 (dx, dy[, dz] in m)",
            values.len()
        ))),
    }
}

/// `work` on a thread of its own while this one waits without the GIL and
/// looks for signals every 20 ms: Ctrl-C raises `KeyboardInterrupt` at
/// once (the abandoned work finishes in the background, its result
/// dropped).
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    let (sender, receiver) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("waiter-plan".into())
        .spawn(move || {
            let _ = sender.send(work());
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start the planner thread: {e}")))?;
    // (a Mutex makes the receiver shareable with the GIL-free closure)
    let receiver = std::sync::Mutex::new(receiver);
    loop {
        let received = py.detach(|| match receiver.lock() {
            Ok(r) => r.recv_timeout(std::time::Duration::from_millis(20)),
            Err(_) => Err(std::sync::mpsc::RecvTimeoutError::Disconnected),
        });
        match received {
            Ok(value) => return Ok(value),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => py.check_signals()?,
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err("the planner thread failed"))
            }
        }
    }
}

/// A planned, verified tray move (or path): the joint-velocity stream and
/// what verification measured. Times in s, angles in rad, lengths in m.
/// Immutable; pickles (as its arguments, planned again: equal), copies and
/// compares with `==` (the same stream and summary).
#[pyclass(module = "waiter", frozen)]
struct Plan {
    plan: Arc<waiter::plan::Plan>,
    /// The normalised arguments of `waiter.plan`, for pickling.
    arguments: Py<PyDict>,
    /// The summary's JSON text, made on the first read.
    summary: OnceLock<String>,
}

#[pymethods]
impl Plan {
    /// Time of the last command (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.plan.duration()
    }

    /// Number of commands (one per control period).
    #[getter]
    fn ticks(&self) -> usize {
        self.plan.ticks()
    }

    /// Control period (s).
    #[getter]
    fn period(&self) -> f64 {
        self.plan.period
    }

    /// Joint names.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.plan.joint_names.clone()
    }

    /// Command times (s): shape `(ticks,)`.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let period = self.plan.period;
        PyArray1::from_iter(py, (0..self.plan.ticks()).map(|k| k as f64 * period))
    }

    /// Joint positions each command starts from (rad): shape `(ticks, dof)`.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, &self.plan.positions, self.plan.dof())
    }

    /// Joint-velocity commands (rad/s): shape `(ticks, dof)`.
    #[getter]
    fn dq<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, &self.plan.velocities, self.plan.dof())
    }

    /// The summary, equal to `waiter plan --json` (computed once; each
    /// read is a new dict).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = self
            .summary
            .get_or_init(|| waiter::summary::plan_json(&self.plan).to_string());
        from_json_text(py, text)
    }

    /// Write the stream to `path` atomically: `format` is `csv`, `jsonl` or
    /// `ros-json` (as `waiter plan --out PATH --format FORMAT`).
    #[pyo3(signature = (path, format = "csv"))]
    fn write(&self, path: PathBuf, format: &str) -> PyResult<()> {
        let format: Format = format.parse().map_err(to_py)?;
        waiter::stream::write_stream(&self.plan, format, &path).map_err(to_py)
    }

    fn __repr__(&self) -> String {
        let plan = &self.plan;
        let tilt = match (&plan.tilt, &plan.tilt_declined) {
            (Some(t), _) => format!(", tilted up to {:.4} rad", t.max_rad),
            (None, Some(_)) => ", level (faster than tilting)".into(),
            _ => String::new(),
        };
        format!(
            "<waiter.Plan: {} segment(s), {:.4} m, {:.3} s, {} ticks at {} Hz, limits speed-up {:.4} / braking {:.4} m/s^2, tipping {:.3} of the static limit{tilt}>",
            plan.path.segments().len(),
            plan.path.length(),
            plan.duration(),
            plan.ticks(),
            (1.0 / plan.period).round(),
            plan.limits.speed_up,
            plan.limits.braking,
            plan.verification.balance.max_tipping_usage,
        )
    }

    /// The same stream (positions and commands), period and joints.
    fn __eq__(&self, other: PyRef<'_, Plan>) -> bool {
        let (a, b) = (&self.plan, &other.plan);
        Arc::ptr_eq(a, b)
            || a.period == b.period
                && a.joint_names == b.joint_names
                && a.positions == b.positions
                && a.velocities == b.velocities
                && waiter::summary::plan_json(a) == waiter::summary::plan_json(b)
    }

    /// Pickle as `waiter.plan(**arguments)`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let plan = py.import("waiter")?.getattr("plan")?;
        let partial = py
            .import("functools")?
            .getattr("partial")?
            .call((plan,), Some(self.arguments.bind(py)))?;
        PyTuple::new(py, [partial.into_any(), PyTuple::empty(py).into_any()])
    }

    /// An immutable plan is its own copy.
    fn __copy__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    /// An immutable plan is its own deep copy.
    fn __deepcopy__<'py>(slf: PyRef<'py, Self>, _memo: &Bound<'py, PyAny>) -> PyRef<'py, Self> {
        slf
    }
}

/// `values` (row-major, `cols` per row) as a 2D array.
fn rows<'py>(py: Python<'py>, values: &[f64], cols: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = values.len() / cols.max(1);
    PyArray1::from_slice(py, values).reshape([n, cols])
}

/// Eq. 24's weight `R`, checked here so that the message names
/// `effort_weight`.
fn effort(value: Option<&Bound<'_, PyAny>>) -> PyResult<Option<f64>> {
    convert::optional("effort_weight", value)?
        .map(|r| {
            convert::within(
                "effort_weight",
                r,
                0.0,
                waiter_mintime::MAX_EFFORT_WEIGHT,
                true,
                "must be in [0, 1e3]",
            )
        })
        .transpose()
}

/// A method name, `default` for `None`.
fn method_name(value: Option<&Bound<'_, PyAny>>, default: &str) -> PyResult<String> {
    match value.filter(|v| !v.is_none()) {
        None => Ok(default.into()),
        Some(v) if v.is_instance_of::<PyString>() => v.extract(),
        Some(v) => Err(PyTypeError::new_err(format!(
            "method must be a str ('minimum-time', 'divide-and-concur' or 'optimize'), got {}",
            v.repr()?
        ))),
    }
}

/// Plan, generate and verify a tray move at 1 kHz (as `waiter plan`).
///
/// `move` is the end and `via` the via points, each `(dx, dy)` or
/// `(dx, dy, dz)` (any sequence or array) from the start tray position in
/// the base frame (m); `blend` the largest distance the tray may pass from
/// a via point (m); `payload` `None` (the plywood block), a payload file's
/// path or a payload dict; `tray` (instead of `payload`, `payload_yaw` and
/// `friction`) a tray file's path or its dict (as `waiter plan --tray`:
/// every object carried and judged at its place; `Plan.summary["objects"]`
/// names the binding one); `friction` overrides the payload's friction
/// coefficient (without one, sliding is not judged); `start` the start
/// configuration (7 joints, rad; `None` = the ready pose); `tilt` tilts the
/// tray to cancel the inertial load (as `waiter plan --tilt`), up to
/// `max_tilt` (rad), with `order` 5 unless given; `tracked` plans for
/// `waiter.Tracker` as `waiter track` does (the commands within 90% of every
/// joint limit, so the tracker has room to correct; a tilting plan must be
/// so to be tracked). Every argument is checked, used or not. Ctrl-C
/// interrupts a long plan.
///
/// Raises TypeError (a wrong kind of argument), ValueError (invalid
/// input), waiter.Infeasible (unsafe or impossible) or OSError (a file).
#[pyfunction]
#[pyo3(
    signature = (
        r#move = None, via = None, blend = None, payload = None, velocity = None, jerk = None,
        accel = None, decel = None, margin = None, order = None, method = None,
        effort_weight = None, payload_yaw = None, start = None, max_start_tilt = None,
        fit = None, tilt = None, max_tilt = None, friction = None, tray = None, tracked = None
    ),
    text_signature = "(move=None, via=None, blend=0.03, payload=None, velocity=0.3, jerk=9.0, accel=None, decel=None, margin=None, order=None, method='minimum-time', effort_weight=None, payload_yaw=0.0, start=None, max_start_tilt=0.001, fit=False, tilt=False, max_tilt=0.35, friction=None, tray=None, tracked=False)"
)]
#[allow(clippy::too_many_arguments)]
fn plan<'py>(
    py: Python<'py>,
    r#move: Option<&Bound<'py, PyAny>>,
    via: Option<&Bound<'py, PyAny>>,
    blend: Option<&Bound<'py, PyAny>>,
    payload: Option<&Bound<'py, PyAny>>,
    velocity: Option<&Bound<'py, PyAny>>,
    jerk: Option<&Bound<'py, PyAny>>,
    accel: Option<&Bound<'py, PyAny>>,
    decel: Option<&Bound<'py, PyAny>>,
    margin: Option<&Bound<'py, PyAny>>,
    order: Option<&Bound<'py, PyAny>>,
    method: Option<&Bound<'py, PyAny>>,
    effort_weight: Option<&Bound<'py, PyAny>>,
    payload_yaw: Option<&Bound<'py, PyAny>>,
    start: Option<&Bound<'py, PyAny>>,
    max_start_tilt: Option<&Bound<'py, PyAny>>,
    fit: Option<&Bound<'py, PyAny>>,
    tilt: Option<&Bound<'py, PyAny>>,
    max_tilt: Option<&Bound<'py, PyAny>>,
    friction: Option<&Bound<'py, PyAny>>,
    tray: Option<&Bound<'py, PyAny>>,
    tracked: Option<&Bound<'py, PyAny>>,
) -> PyResult<Plan> {
    let mut via_points = Vec::new();
    if let Some(list) = via.filter(|v| !v.is_none()) {
        if list.is_instance_of::<PyString>() {
            return Err(PyTypeError::new_err("via must be a sequence of points"));
        }
        for (i, item) in list.try_iter()?.enumerate() {
            via_points.push(point(&format!("via[{i}]"), &item?)?);
        }
    }
    let end = match r#move.filter(|m| !m.is_none()) {
        Some(m) => point("move", m)?,
        None => waiter::plan::DEFAULT_MOVE,
    };
    let start = match start.filter(|s| !s.is_none()) {
        Some(s) => {
            let q = convert::vector("start", s, Some(7))?;
            convert::finite("start", &q)?;
            Some(q)
        }
        None => None,
    };
    let tilt_on = convert::flag("tilt", tilt, false)?;
    let fit = convert::flag("fit", fit, false)?;
    let tracked = convert::flag("tracked", tracked, false)?;
    // (for the closed loop, as `waiter track` plans: within the tracked
    // share of every joint limit)
    let share = if tracked {
        waiter::tilt::TRACKED_JOINT_SHARE
    } else {
        1.0
    };
    let tilt_settings = waiter::tilt::Tilt {
        max_tilt: convert::or("max_tilt", max_tilt, waiter::tilt::DEFAULT_MAX_TILT)?,
        joint_share: waiter::tilt::Tilt::default().joint_share.min(share),
        ..waiter::tilt::Tilt::default()
    };
    // checked whether it is used or not
    tilt_settings.validate().map_err(to_py)?;
    let method = method_name(method, "minimum-time")?;
    let mut payload_value = payload_from(payload)?;
    let friction = convert::optional("friction", friction)?;
    if let Some(mu) = friction {
        convert::within(
            "friction",
            mu,
            waiter_stability::MIN_FRICTION,
            waiter_stability::MAX_FRICTION,
            true,
            "must be in [1e-3, 10]",
        )?;
        payload_value = payload_value
            .with_friction(mu)
            .map_err(|e| to_py(e.into()))?;
    }
    let tray_value = tray_from(tray)?;
    if tray_value.is_some() {
        for (name, given) in [
            ("payload", payload.is_some_and(|g| !g.is_none())),
            ("friction", friction.is_some()),
        ] {
            if given {
                return Err(PyValueError::new_err(format!(
                    "{name} with tray: the tray gives every object and its friction"
                )));
            }
        }
    }
    let mut points = via_points.clone();
    points.push(end);
    let request = PlanRequest {
        payload: payload_value,
        payload_yaw: convert::or("payload_yaw", payload_yaw, 0.0)?,
        start,
        max_start_tilt: convert::or("max_start_tilt", max_start_tilt, LEVEL_TOLERANCE)?,
        points,
        blend: convert::or("blend", blend, DEFAULT_BLEND)?,
        velocity: convert::or("velocity", velocity, DEFAULT_VELOCITY)?,
        jerk: convert::or("jerk", jerk, DEFAULT_JERK)?,
        accel: convert::optional("accel", accel)?,
        decel: convert::optional("decel", decel)?,
        margin: convert::optional("margin", margin)?,
        order: convert::integer(
            "order",
            order,
            Some(if tilt_on {
                waiter::tilt::MIN_TILT_ORDER
            } else {
                3
            }),
            2..=waiter_scurve::MAX_ORDER,
        )?
        .unwrap_or(3),
        method: parse_method(&method).map_err(to_py)?,
        effort_weight: effort(effort_weight)?,
        tray: tray_value,
        tilt: tilt_on.then_some(tilt_settings),
    };
    request.validate().map_err(to_py)?;
    // what pickling replays: the normalised arguments
    let arguments = PyDict::new(py);
    arguments.set_item("move", end.to_vec())?;
    arguments.set_item(
        "via",
        via_points.iter().map(|p| p.to_vec()).collect::<Vec<_>>(),
    )?;
    arguments.set_item("blend", request.blend)?;
    // a copy: the caller's dict may change after this call
    let payload_copy = match payload.filter(|p| !p.is_none()) {
        Some(p) if p.is_instance_of::<PyDict>() => {
            Some(to_python(py, &convert::json("payload", p)?)?)
        }
        Some(p) if !p.is_instance_of::<PyString>() => {
            Some(p.py().import("os")?.call_method1("fspath", (p,))?)
        }
        other => other.cloned(),
    };
    arguments.set_item("payload", payload_copy)?;
    arguments.set_item("velocity", request.velocity)?;
    arguments.set_item("jerk", request.jerk)?;
    arguments.set_item("accel", request.accel)?;
    arguments.set_item("decel", request.decel)?;
    arguments.set_item("margin", request.margin)?;
    arguments.set_item("order", request.order)?;
    arguments.set_item("method", &method)?;
    arguments.set_item("effort_weight", request.effort_weight)?;
    arguments.set_item("payload_yaw", request.payload_yaw)?;
    arguments.set_item("start", request.start.clone())?;
    arguments.set_item("max_start_tilt", request.max_start_tilt)?;
    arguments.set_item("fit", fit)?;
    arguments.set_item("tilt", tilt_on)?;
    arguments.set_item("max_tilt", tilt_settings.max_tilt)?;
    arguments.set_item("friction", friction)?;
    let tray_copy = match tray.filter(|t| !t.is_none()) {
        Some(t) if t.is_instance_of::<PyDict>() => Some(to_python(py, &convert::json("tray", t)?)?),
        Some(t) if !t.is_instance_of::<PyString>() => {
            Some(t.py().import("os")?.call_method1("fspath", (t,))?)
        }
        other => other.cloned(),
    };
    arguments.set_item("tray", tray_copy)?;
    arguments.set_item("tracked", tracked)?;
    // a tray file's mount places the tray frame on the Panda
    let robot = match request.tray.as_ref().and_then(|t| t.mount.as_ref()) {
        Some(mount) => Arc::new(panda()?.with_mount(mount).map_err(to_py)?),
        None => Arc::new(panda()?.clone()),
    };
    let planned = interruptible(py, move || {
        let mut settings = PlanSettings::default();
        settings.verify.joint_share = share;
        if fit {
            plan_fit(&robot, &request, &settings, |_| {})
        } else {
            plan_move(&robot, &request, &settings)
        }
    })?
    .map_err(to_py)?;
    Ok(Plan {
        plan: Arc::new(planned),
        arguments: arguments.unbind(),
        summary: OnceLock::new(),
    })
}

/// The payload's limits along `direction` (payload frame, any sequence of
/// two numbers) with `margin`: the dict `waiter stability --json` prints.
/// With `tray` (a tray file's path or its dict, instead of `payload`):
/// every object's limits along `direction` in the tray frame, the tightest
/// and the binding objects, as `waiter stability --tray --json`.
#[pyfunction]
#[pyo3(
    signature = (payload = None, direction = None, margin = None, tray = None),
    text_signature = "(payload=None, direction=(1.0, 0.0), margin=None, tray=None)"
)]
fn stability<'py>(
    py: Python<'py>,
    payload: Option<&Bound<'py, PyAny>>,
    direction: Option<&Bound<'py, PyAny>>,
    margin: Option<&Bound<'py, PyAny>>,
    tray: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let direction = match direction.filter(|d| !d.is_none()) {
        Some(d) => {
            let v = convert::vector("direction", d, Some(2))?;
            convert::finite("direction", &v)?;
            [v[0], v[1]]
        }
        None => [1.0, 0.0],
    };
    if let Some(tray) = tray_from(tray)? {
        if payload.is_some_and(|p| !p.is_none()) {
            return Err(PyValueError::new_err(
                "payload with tray: the tray gives every object",
            ));
        }
        let mut settings = waiter_stability::LimitSettings::default();
        if let Some(m) = convert::optional("margin", margin)? {
            settings.margin = m;
        }
        let report = tray.limits(direction, &settings).map_err(to_py)?;
        return to_python(py, &waiter::tray::tray_json(&report));
    }
    let payload = payload_from(payload)?;
    let margin = convert::optional("margin", margin)?;
    let report = waiter::stability::limits(&payload, direction, margin).map_err(to_py)?;
    to_python(py, &waiter::stability::stability_json(&report))
}

/// Seven joint positions (rad), finite and within the Panda's limits.
fn joints(name: &str, value: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let q = convert::vector(name, value, Some(7))?;
    convert::finite(name, &q)?;
    for (i, (qi, joint)) in q.iter().zip(panda()?.working_chain().joints()).enumerate() {
        let l = joint.limits;
        if !(l.lower..=l.upper).contains(qi) {
            return Err(PyValueError::new_err(format!(
                "{name}[{i}] is {}: outside joint {} `{}`'s limits [{}, {}] rad",
                waiter::error::short(*qi),
                i + 1,
                joint.name,
                l.lower,
                l.upper
            )));
        }
    }
    Ok(q)
}

/// Forward kinematics of the Panda at `q` (7 joints, rad, within the joint
/// limits; any sequence or array): the dict `waiter fk --json` prints
/// (flange and tray poses).
#[pyfunction]
fn fk<'py>(py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let q = joints("q", q)?;
    to_python(py, &waiter::robot::fk_json(panda()?, &q).map_err(to_py)?)
}

/// Inverse kinematics of the Panda's tray frame: `position` (3 numbers, m)
/// and `rpy` (3 numbers, rad; `None` keeps the seed's orientation), from
/// `seed` (7 joints, rad; `None` = the ready pose); any sequences or
/// arrays. Returns the dict `waiter ik --json` prints; a target out of
/// reach, or one the solver does not reach, is waiter.Infeasible.
#[pyfunction]
#[pyo3(signature = (position, rpy = None, seed = None))]
fn ik<'py>(
    py: Python<'py>,
    position: &Bound<'py, PyAny>,
    rpy: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let position = convert::vector("position", position, Some(3))?;
    convert::finite("position", &position)?;
    let rpy = match rpy.filter(|r| !r.is_none()) {
        Some(r) => {
            let v = convert::vector("rpy", r, Some(3))?;
            convert::finite("rpy", &v)?;
            Some([v[0], v[1], v[2]])
        }
        None => None,
    };
    let seed = match seed.filter(|s| !s.is_none()) {
        Some(s) => Some(joints("seed", s)?),
        None => None,
    };
    let (q, report) = waiter::robot::solve_ik(
        panda()?,
        [position[0], position[1], position[2]],
        rpy,
        seed.as_deref(),
    )
    .map_err(|e| match &e {
        WaiterError::Kinematics(waiter_kinematics::KinematicsError::OutOfReach { .. }) => {
            Infeasible::new_err(e.to_string())
        }
        _ => to_py(e),
    })?;
    to_python(py, &waiter::robot::ik_json(&q, &report))
}

/// The Panda's joint limits, in joint order: a list of dicts `{"name",
/// "lower", "upper" (rad), "velocity" (rad/s), "acceleration" (rad/s^2),
/// "jerk" (rad/s^3)}`, the limits every plan is verified against.
#[pyfunction]
fn joint_limits<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
    let joints: Vec<serde_json::Value> = panda()?
        .working_chain()
        .joints()
        .iter()
        .map(|j| {
            let l = j.limits;
            serde_json::json!({"name": j.name, "lower": l.lower, "upper": l.upper,
                "velocity": l.velocity, "acceleration": l.acceleration, "jerk": l.jerk})
        })
        .collect();
    to_python(py, &serde_json::Value::Array(joints))
}

/// The Rust side of `examples/overhead.py`: `rounds` calls of
/// [`profile`]'s Rust work for the arguments given, timed in Rust (s per
/// call), so the script can print the Python overhead beside it.
#[pyfunction]
#[pyo3(signature = (rounds, distance, velocity, accel, decel, jerk))]
fn _rust_profile_seconds(
    py: Python<'_>,
    rounds: usize,
    distance: f64,
    velocity: f64,
    accel: f64,
    decel: f64,
    jerk: f64,
) -> PyResult<f64> {
    let caps = TrayLimits {
        speed_up: accel,
        braking: decel,
    };
    py.detach(|| {
        let start = std::time::Instant::now();
        for _ in 0..rounds.max(1) {
            let request = profile_request(3, distance, velocity, jerk, caps);
            let s = plan_profile(&request, waiter_mintime::Method::MinimumTime, None)?;
            waiter::profile::check_duration(&s)?;
            std::hint::black_box(s);
        }
        Ok::<_, WaiterError>(start.elapsed().as_secs_f64() / rounds.max(1) as f64)
    })
    .map_err(to_py)
}

/// The Rust side of `examples/overhead.py` for the default plan: s per
/// call of the pipeline, timed in Rust.
#[pyfunction]
fn _rust_plan_seconds(py: Python<'_>, rounds: usize) -> PyResult<f64> {
    let robot = Robot::panda().map_err(to_py)?;
    let request = PlanRequest::paper_default().map_err(to_py)?;
    let settings = PlanSettings::default();
    py.detach(|| {
        let start = std::time::Instant::now();
        for _ in 0..rounds.max(1) {
            std::hint::black_box(plan_move(&robot, &request, &settings)?);
        }
        Ok::<_, WaiterError>(start.elapsed().as_secs_f64() / rounds.max(1) as f64)
    })
    .map_err(to_py)
}

/// waiter: carry an object on a robot's tray, without grasping it, as fast
/// as it allows and without tipping it over.
///
/// Plans the minimum-time s-curve a payload tolerates (its tipping,
/// sliding and lift-off limits), turns a tray move into a verified 1 kHz
/// joint-velocity stream for the Franka Emika Panda, and answers the
/// questions around it: a payload's limits, one s-curve, FK and IK. The
/// same engine as the `waiter` command line; SI units and radians.
///
/// Example::
///
///     import numpy as np
///     import waiter
///
///     plan = waiter.plan(move=(0, 0.4))          # the paper's default move
///     plan.duration, plan.dq.shape               # 2.023, (2024, 7)
///     p = waiter.profile(0.4, 0.3, 0.7, 0.4, 9.0)
///     p.state_at(np.linspace(0, p.duration, 5))  # (5, 4): p, v, a, j
///
/// Exceptions: TypeError (a wrong kind of argument), ValueError (invalid
/// input), waiter.Infeasible (unsafe or impossible), OSError (a file).
#[pymodule]
#[pyo3(name = "waiter")]
fn waiter_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("Infeasible", m.py().get_type::<Infeasible>())?;
    m.add_class::<Plan>()?;
    m.add_class::<Profile>()?;
    m.add_class::<Tracker>()?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(profile, m)?)?;
    m.add_function(wrap_pyfunction!(stability, m)?)?;
    m.add_function(wrap_pyfunction!(fk, m)?)?;
    m.add_function(wrap_pyfunction!(ik, m)?)?;
    m.add_function(wrap_pyfunction!(joint_limits, m)?)?;
    m.add_function(wrap_pyfunction!(_rust_profile_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(_rust_plan_seconds, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
