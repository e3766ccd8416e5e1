//! The Python module `waiter`: the same engine as the command line, from
//! NumPy (pyo3, stable ABI 3.8+; built by maturin, see `pyproject.toml`).
//!
//! - `waiter.plan(...)` -> `Plan`: NumPy arrays `t` (ticks,), `q` and `dq`
//!   (ticks, 7), the summary as a dict equal to `waiter plan --json`, and
//!   `write(path, format)`.
//! - `waiter.profile(distance, velocity, accel, decel, jerk, order, method)`
//!   -> `Profile` with a vectorised `state_at(t)`.
//! - `waiter.stability(payload, direction)`, `waiter.fk(q)`,
//!   `waiter.ik(position, rpy, seed)`: the dicts the command line prints.
//!
//! Errors become Python exceptions: `ValueError` for invalid input (exit 2
//! on the command line, with the same message), `waiter.Infeasible` for an
//! infeasible or unsafe request (exit 3), `OSError` for a file (exit 1).
//!
//! # Limitations
//! - The `Tracker` of the closed-loop issue is not bound yet (it has not
//!   landed).
//! - Arrays are copied out of the plan once (`q`, `dq`: 2 x 7 x ticks
//!   doubles); the plan itself stays in Rust.

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use waiter::error::{WaiterError, EXIT_INFEASIBLE, EXIT_IO};
use waiter::path::{profile_request, DEFAULT_BLEND};
use waiter::plan::{
    plan as plan_move, plan_fit, PlanRequest, PlanSettings, DEFAULT_JERK, DEFAULT_VELOCITY,
    LEVEL_TOLERANCE,
};
use waiter::profile::{parse_method, plan_profile, profile_json};
use waiter::robot::Robot;
use waiter::stream::Format;
use waiter_mintime::Solution;
use waiter_stability::{Payload, TrayLimits};

create_exception!(
    waiter,
    Infeasible,
    PyException,
    "The request is valid but cannot be carried out safely: no profile, a point out of reach, or a failed verification (the command line's exit status 3)."
);

/// The Python exception for `error`: the command line's message, its class
/// by the exit status.
fn to_py(error: WaiterError) -> PyErr {
    let message = error.to_string();
    match error.exit_code() {
        EXIT_INFEASIBLE => Infeasible::new_err(message),
        EXIT_IO => PyOSError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// A JSON value as the Python object `json.loads` makes of it.
fn to_python<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?
        .call_method1("loads", (value.to_string(),))
}

/// The payload from `None` (the plywood block), a file path or a dict.
fn payload_from(py: Python<'_>, payload: Option<&Bound<'_, PyAny>>) -> PyResult<Payload> {
    match payload {
        None => waiter::stability::load_payload(None).map_err(to_py),
        Some(p) if p.is_instance_of::<PyString>() => {
            let path: PathBuf = p.extract()?;
            waiter::stability::load_payload(Some(&path)).map_err(to_py)
        }
        Some(p) if p.is_instance_of::<PyDict>() => {
            let text: String = py.import("json")?.call_method1("dumps", (p,))?.extract()?;
            Payload::from_json(&text).map_err(|e| to_py(e.into()))
        }
        Some(p) => {
            // a pathlib.Path and the like
            let path: PathBuf = p.extract().map_err(|_| {
                PyValueError::new_err("payload must be None, a file path or a dict")
            })?;
            waiter::stability::load_payload(Some(&path)).map_err(to_py)
        }
    }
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

/// `(dx, dy)` or `(dx, dy, dz)` as a 3D offset.
fn point(values: Vec<f64>, name: &'static str) -> PyResult<[f64; 3]> {
    waiter::task::point(&values, name).map_err(to_py)
}

/// A planned, verified tray move (or path): the joint-velocity stream and
/// what verification measured. Times in s, angles in rad, lengths in m.
#[pyclass(module = "waiter", frozen)]
struct Plan {
    plan: waiter::plan::Plan,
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

    /// The summary, equal to `waiter plan --json`.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &waiter::summary::plan_json(&self.plan))
    }

    /// Write the stream to `path` atomically: `format` is `csv`, `jsonl` or
    /// `ros-json` (as `waiter plan --out PATH --format FORMAT`).
    #[pyo3(signature = (path, format = "csv"))]
    fn write(&self, path: PathBuf, format: &str) -> PyResult<()> {
        let format: Format = format.parse().map_err(to_py)?;
        waiter::stream::write_stream(&self.plan, format, &path).map_err(to_py)
    }

    fn __repr__(&self) -> String {
        format!(
            "Plan({} segment(s), {:.3} s, {} ticks)",
            self.plan.path.segments().len(),
            self.plan.duration(),
            self.plan.ticks()
        )
    }
}

/// `values` (row-major, `cols` per row) as a 2D array.
fn rows<'py>(py: Python<'py>, values: &[f64], cols: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = values.len() / cols.max(1);
    PyArray1::from_slice(py, values).reshape([n, cols])
}

/// Plan, generate and verify a tray move at 1 kHz (as `waiter plan`).
///
/// `move` is the end and `via` the via points, each `(dx, dy)` or
/// `(dx, dy, dz)` from the start tray position in the base frame (m);
/// `blend` the largest distance the tray may pass from a via point (m);
/// `payload` `None` (the plywood block), a payload file's path or a payload
/// dict; `start` the start configuration (rad; `None` = the ready pose);
/// `tilt` tilts the tray to cancel the inertial load (as `waiter plan
/// --tilt`), up to `max_tilt` (rad), with `order` 5 unless given.
#[pyfunction]
#[pyo3(signature = (
    r#move = None, via = None, blend = DEFAULT_BLEND, payload = None, velocity = DEFAULT_VELOCITY,
    jerk = DEFAULT_JERK, accel = None, decel = None, margin = None, order = None,
    method = "minimum-time", effort_weight = None, payload_yaw = 0.0, start = None,
    max_start_tilt = LEVEL_TOLERANCE, fit = false, tilt = false,
    max_tilt = waiter::tilt::DEFAULT_MAX_TILT
))]
#[allow(clippy::too_many_arguments)]
fn plan(
    py: Python<'_>,
    r#move: Option<Vec<f64>>,
    via: Option<Vec<Vec<f64>>>,
    blend: f64,
    payload: Option<&Bound<'_, PyAny>>,
    velocity: f64,
    jerk: f64,
    accel: Option<f64>,
    decel: Option<f64>,
    margin: Option<f64>,
    order: Option<usize>,
    method: &str,
    effort_weight: Option<f64>,
    payload_yaw: f64,
    start: Option<Vec<f64>>,
    max_start_tilt: f64,
    fit: bool,
    tilt: bool,
    max_tilt: f64,
) -> PyResult<Plan> {
    let mut points = Vec::new();
    for v in via.unwrap_or_default() {
        points.push(point(v, "via")?);
    }
    points.push(match r#move {
        Some(m) => point(m, "move")?,
        None => waiter::plan::DEFAULT_MOVE,
    });
    let request = PlanRequest {
        payload: payload_from(py, payload)?,
        payload_yaw,
        start,
        max_start_tilt,
        points,
        blend,
        velocity,
        jerk,
        accel,
        decel,
        margin,
        order: order.unwrap_or(if tilt {
            waiter::tilt::MIN_TILT_ORDER
        } else {
            3
        }),
        method: parse_method(method).map_err(to_py)?,
        effort_weight,
        tilt: tilt.then_some(waiter::tilt::Tilt {
            max_tilt,
            ..waiter::tilt::Tilt::default()
        }),
    };
    let robot = panda()?;
    let settings = PlanSettings::default();
    // the plan runs without the GIL: other Python threads go on
    let planned = py
        .detach(|| {
            if fit {
                plan_fit(robot, &request, &settings, |_| {})
            } else {
                plan_move(robot, &request, &settings)
            }
        })
        .map_err(to_py)?;
    Ok(Plan { plan: planned })
}

/// A minimum-time rest-to-rest s-curve: query it with `state_at`.
#[pyclass(module = "waiter", frozen)]
struct Profile {
    solution: Solution,
}

#[pymethods]
impl Profile {
    /// The summary, equal to `waiter profile --json`.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &profile_json(&self.solution))
    }

    /// Total duration (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.solution.duration()
    }

    /// The profile order (3 = jerk-limited).
    #[getter]
    fn order(&self) -> usize {
        self.solution.profile.order()
    }

    /// The `2^n - 1` segment durations (s).
    #[getter]
    fn durations(&self) -> Vec<f64> {
        self.solution.profile.durations().to_vec()
    }

    /// Every layer at `t` (s), position first (m, m/s, m/s^2, ...): for a
    /// float a tuple of `order + 1` floats, for an array of shape `(n,)` an
    /// array of shape `(n, order + 1)` (evaluated in Rust, no Python loop).
    /// Times are clamped to the profile.
    fn state_at<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let profile = &self.solution.profile;
        let layers = profile.order() + 1;
        if let Ok(time) = t.extract::<f64>() {
            let state = profile.state_at(time);
            return Ok(pyo3::types::PyTuple::new(py, state.values())?.into_any());
        }
        let times: PyReadonlyArray1<'py, f64> = t.extract().map_err(|_| {
            PyValueError::new_err("t must be a float or a one-dimensional float64 array")
        })?;
        let times = times.as_array();
        let mut out = Vec::with_capacity(times.len() * layers);
        for &time in times.iter() {
            out.extend_from_slice(profile.state_at(time).values());
        }
        Ok(rows(py, &out, layers)?.into_any())
    }

    fn __repr__(&self) -> String {
        format!(
            "Profile(order {}, {:.6} s, {})",
            self.solution.profile.order(),
            self.solution.duration(),
            self.solution.method.name()
        )
    }
}

/// The minimum-time rest-to-rest profile for distance (m), velocity cap
/// (m/s), speed-up and braking accelerations (m/s^2) and jerk (m/s^3).
/// Orders above 3 cap layer `k` at `J (J / A)^(k - 3)` as `waiter plan`
/// does; order 2 takes the smaller acceleration as its top layer.
#[pyfunction]
#[pyo3(signature = (distance, velocity, accel, decel, jerk, order = 3, method = "minimum-time", effort_weight = None))]
#[allow(clippy::too_many_arguments)]
fn profile(
    py: Python<'_>,
    distance: f64,
    velocity: f64,
    accel: f64,
    decel: f64,
    jerk: f64,
    order: usize,
    method: &str,
    effort_weight: Option<f64>,
) -> PyResult<Profile> {
    let method = parse_method(method).map_err(to_py)?;
    if !(2..=waiter_scurve::MAX_ORDER).contains(&order) {
        return Err(PyValueError::new_err(format!(
            "order is {order}: must be in 2..={}",
            waiter_scurve::MAX_ORDER
        )));
    }
    let caps = TrayLimits {
        speed_up: accel,
        braking: decel,
    };
    let request = profile_request(order, distance, velocity, jerk, caps);
    let solution = py
        .detach(|| {
            let s = plan_profile(&request, method, effort_weight)?;
            waiter::profile::check_duration(&s)?;
            Ok::<_, WaiterError>(s)
        })
        .map_err(to_py)?;
    Ok(Profile { solution })
}

/// The payload's limits along `direction` (payload frame) with `margin`:
/// the dict `waiter stability --json` prints.
#[pyfunction]
#[pyo3(signature = (payload = None, direction = (1.0, 0.0), margin = None))]
fn stability<'py>(
    py: Python<'py>,
    payload: Option<&Bound<'py, PyAny>>,
    direction: (f64, f64),
    margin: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let payload = payload_from(py, payload)?;
    let report =
        waiter::stability::limits(&payload, [direction.0, direction.1], margin).map_err(to_py)?;
    to_python(py, &waiter::stability::stability_json(&report))
}

/// Forward kinematics of the Panda at `q` (rad): the dict `waiter fk
/// --json` prints (flange and tray poses).
#[pyfunction]
fn fk<'py>(py: Python<'py>, q: Vec<f64>) -> PyResult<Bound<'py, PyAny>> {
    to_python(py, &waiter::robot::fk_json(panda()?, &q).map_err(to_py)?)
}

/// Inverse kinematics of the Panda's tray frame: `position` (m) and `rpy`
/// (rad; `None` keeps the ready pose's orientation), from `seed` (rad;
/// `None` = the ready pose). Returns the dict `waiter ik --json` prints.
#[pyfunction]
#[pyo3(signature = (position, rpy = None, seed = None))]
fn ik<'py>(
    py: Python<'py>,
    position: (f64, f64, f64),
    rpy: Option<(f64, f64, f64)>,
    seed: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (q, report) = waiter::robot::solve_ik(
        panda()?,
        [position.0, position.1, position.2],
        rpy.map(|r| [r.0, r.1, r.2]),
        seed.as_deref(),
    )
    .map_err(to_py)?;
    to_python(py, &waiter::robot::ik_json(&q, &report))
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

/// The Python module `waiter`.
#[pymodule]
#[pyo3(name = "waiter")]
fn waiter_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("Infeasible", m.py().get_type::<Infeasible>())?;
    m.add_class::<Plan>()?;
    m.add_class::<Profile>()?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(profile, m)?)?;
    m.add_function(wrap_pyfunction!(stability, m)?)?;
    m.add_function(wrap_pyfunction!(fk, m)?)?;
    m.add_function(wrap_pyfunction!(ik, m)?)?;
    m.add_function(wrap_pyfunction!(_rust_profile_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(_rust_plan_seconds, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
