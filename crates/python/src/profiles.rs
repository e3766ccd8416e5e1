//! `waiter.profile` and its `Profile`: one s-curve, its layers queried
//! with a vectorised `state_at`.

use std::sync::OnceLock;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple};

use waiter::error::WaiterError;
use waiter::profile::{parse_method, plan_profile, profile_json};
use waiter_mintime::Solution;

use waiter::path::profile_request;
use waiter_stability::TrayLimits;

use crate::{convert, effort, from_json_text, message, method_name, rows, to_py, Infeasible};

/// The arguments of `waiter.profile`, kept for pickling and `==`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ProfileArguments {
    distance: f64,
    velocity: f64,
    accel: f64,
    decel: f64,
    jerk: f64,
    order: usize,
    method: String,
    effort_weight: Option<f64>,
}

/// A minimum-time rest-to-rest s-curve: query it with `state_at`.
/// Immutable; pickles, copies and compares with `==`.
#[pyclass(module = "waiter", frozen)]
pub(crate) struct Profile {
    solution: Solution,
    arguments: ProfileArguments,
    summary: OnceLock<String>,
}

/// Arrays at least this long are evaluated without the GIL.
const DETACHED_SAMPLES: usize = 4096;

#[pymethods]
impl Profile {
    /// The summary, equal to `waiter profile --json`.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = self
            .summary
            .get_or_init(|| profile_json(&self.solution).to_string());
        from_json_text(py, text)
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
    /// number (int, float, NumPy scalar, 0-d array) a tuple of `order + 1`
    /// floats, for a one-dimensional sequence or array of `n` times an
    /// array of shape `(n, order + 1)` (evaluated in Rust, without the GIL
    /// for long arrays). Before 0 and after the duration the profile is at
    /// rest: every derivative is 0, the top one too. A NaN time is a
    /// ValueError.
    fn state_at<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let profile = &self.solution.profile;
        let layers = profile.order() + 1;
        let scalar = t.is_instance_of::<PyString>()
            || py
                .import("numpy")?
                .call_method1("ndim", (t,))?
                .extract::<usize>()?
                == 0;
        if scalar {
            let time = convert::number("t", t)?;
            if time.is_nan() {
                return Err(PyValueError::new_err("t is NaN: a time must be a number"));
            }
            let state = profile.state_at(time);
            return Ok(PyTuple::new(py, state.values())?.into_any());
        }
        let times = convert::vector("t", t, None)?;
        if let Some(i) = times.iter().position(|x| x.is_nan()) {
            return Err(PyValueError::new_err(format!(
                "t[{i}] is NaN: a time must be a number"
            )));
        }
        let evaluate = || {
            let mut out = Vec::with_capacity(times.len() * layers);
            for &time in &times {
                out.extend_from_slice(profile.state_at(time).values());
            }
            out
        };
        let out = if times.len() >= DETACHED_SAMPLES {
            py.detach(evaluate)
        } else {
            evaluate()
        };
        Ok(rows(py, &out, layers)?.into_any())
    }

    fn __repr__(&self) -> String {
        let a = &self.arguments;
        format!(
            "<waiter.Profile: order {}, {:.6} s over {} m ({}), V {} m/s, speed-up {} / braking {} m/s^2, jerk {} m/s^3>",
            self.solution.profile.order(),
            self.solution.duration(),
            a.distance,
            self.solution.method.name(),
            a.velocity,
            a.accel,
            a.decel,
            a.jerk
        )
    }

    /// The same request, and so the same profile.
    fn __eq__(&self, other: PyRef<'_, Profile>) -> bool {
        self.arguments == other.arguments
            && self.solution.profile.durations() == other.solution.profile.durations()
    }

    /// Pickle as `waiter.profile(...)` with the same arguments.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let a = &self.arguments;
        let function = py.import("waiter")?.getattr("profile")?;
        let arguments = (
            a.distance,
            a.velocity,
            a.accel,
            a.decel,
            a.jerk,
            a.order,
            a.method.clone(),
            a.effort_weight,
        )
            .into_pyobject(py)?;
        PyTuple::new(py, [function.into_any(), arguments.into_any()])
    }

    /// An immutable profile is its own copy.
    fn __copy__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    /// An immutable profile is its own deep copy.
    fn __deepcopy__<'py>(slf: PyRef<'py, Self>, _memo: &Bound<'py, PyAny>) -> PyRef<'py, Self> {
        slf
    }
}

/// The minimum-time rest-to-rest profile for distance (m), velocity cap
/// (m/s), speed-up and braking accelerations (m/s^2) and jerk (m/s^3).
/// Orders above 3 cap layer `k` at `J (J / A)^(k - 3)` as `waiter plan`
/// does; order 2 takes the smaller acceleration as its top layer. A profile
/// longer than the command line samples (3,600 s) is waiter.Infeasible, as
/// a too-long `plan` is.
#[pyfunction]
#[pyo3(
    signature = (distance, velocity, accel, decel, jerk, order = None, method = None, effort_weight = None),
    text_signature = "(distance, velocity, accel, decel, jerk, order=3, method='minimum-time', effort_weight=None)"
)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn profile<'py>(
    py: Python<'py>,
    distance: &Bound<'py, PyAny>,
    velocity: &Bound<'py, PyAny>,
    accel: &Bound<'py, PyAny>,
    decel: &Bound<'py, PyAny>,
    jerk: &Bound<'py, PyAny>,
    order: Option<&Bound<'py, PyAny>>,
    method: Option<&Bound<'py, PyAny>>,
    effort_weight: Option<&Bound<'py, PyAny>>,
) -> PyResult<Profile> {
    let mut caps = [0.0; 5];
    for (slot, (name, value)) in caps.iter_mut().zip([
        ("distance", distance),
        ("velocity", velocity),
        ("accel", accel),
        ("decel", decel),
        ("jerk", jerk),
    ]) {
        let x = convert::number(name, value)?;
        *slot = convert::within(name, x, 0.0, f64::MAX, false, "must be finite and > 0")?;
    }
    let [distance, velocity, accel, decel, jerk] = caps;
    let order =
        convert::integer("order", order, Some(3), 2..=waiter_scurve::MAX_ORDER)?.unwrap_or(3);
    let method_text = method_name(method, "minimum-time")?;
    let method = parse_method(&method_text).map_err(to_py)?;
    let effort_weight = effort(effort_weight)?;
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
        .map_err(|e| match &e {
            // too long is infeasible, from here as from `plan`
            WaiterError::InvalidArgument {
                name: "profile_duration",
                ..
            } => Infeasible::new_err(message(&e)),
            _ => to_py(e),
        })?;
    Ok(Profile {
        solution,
        arguments: ProfileArguments {
            distance,
            velocity,
            accel,
            decel,
            jerk,
            order,
            method: method_text,
            effort_weight,
        },
        summary: OnceLock::new(),
    })
}
