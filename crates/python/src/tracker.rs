//! `waiter.Tracker`: the closed loop of a plan, the tracker of `waiter
//! track` (`waiter::track::Tracker`), for rclpy and libfranka bridges.

use std::sync::Arc;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::{convert, panda, to_py, to_python, Plan};

/// The closed loop of a `Plan` for a velocity-controlled arm (the same
/// tracker as `waiter track`): `step(t, q)` with the measured joints (rad)
/// at stream time `t` (s since the first command) returns the joint
/// velocities to command, a NumPy array of shape (7,), every one through
/// the payload and joint-limit safety filter. An implausible measurement (a
/// time that does not advance by about a period, joints outside their
/// limits or far from the last) is a ValueError: send `brake()`'s command
/// instead. `stop(t)` and `retarget(t, point)` replace the reference
/// (`point` relative to the tray's start, m; a target the arm cannot
/// follow is `waiter.Infeasible` and the motion goes on). `arm_lag` (s,
/// default 0) is the time constant of the arm's first-order velocity lag:
/// the filter then judges the tray the lagging arm moves and the commands
/// lead it (a level plan; a tilting plan instead compares the tray with
/// its reference that long ago, where the lagging arm is).
///
/// ```python
/// import waiter
/// plan = waiter.plan()
/// tracker = waiter.Tracker(plan)
/// q = plan.q[0].copy()
/// for k in range(len(plan.t)):
///     dq = tracker.step(k * plan.period, q)   # q measured on the robot
///     q += dq * plan.period                  # here an ideal arm
/// ```
#[pyclass(module = "waiter")]
pub(crate) struct Tracker {
    /// Borrows `plan` (declared first: dropped before it).
    tracker: waiter::track::Tracker<'static>,
    plan: Arc<waiter::plan::Plan>,
    dq: Vec<f64>,
    done: bool,
    status: Option<waiter::track::TrackStatus>,
    arm_lag: f64,
    /// The `waiter.Plan` it was made from (pickled with it).
    plan_object: Py<Plan>,
    /// Nothing has been asked of it yet (it pickles then).
    fresh: bool,
}

#[pymethods]
impl Tracker {
    #[new]
    #[pyo3(signature = (plan, arm_lag = None), text_signature = "(plan, arm_lag=0.0)")]
    fn new(plan: &Bound<'_, PyAny>, arm_lag: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let arm_lag = match arm_lag {
            Some(v) => convert::number("arm_lag", v)?,
            None => 0.0,
        };
        let plan_object = plan
            .cast::<Plan>()
            .map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(format!(
                    "plan must be a waiter.Plan, got {}",
                    plan.get_type()
                        .name()
                        .map_or_else(|_| "?".to_string(), |n| n.to_string())
                ))
            })?
            .clone()
            .unbind();
        let plan = plan_object.get().plan.clone();
        // SAFETY: the plan lives in the Arc this struct holds for as long as
        // the tracker (dropped first); the robot is the static Panda.
        let borrowed: &'static waiter::plan::Plan = unsafe { &*Arc::as_ptr(&plan) };
        let tracker = waiter::track::Tracker::new(
            panda()?,
            borrowed,
            waiter::track::TrackerSettings {
                arm_lag,
                ..waiter::track::TrackerSettings::default()
            },
        )
        .map_err(to_py)?;
        let n = plan.dof();
        Ok(Self {
            tracker,
            plan,
            dq: vec![0.0; n],
            done: false,
            status: None,
            arm_lag,
            plan_object,
            fresh: true,
        })
    }

    /// Pickle (and copy) a tracker nothing has been asked of yet as
    /// `Tracker(plan, arm_lag)`; one that has stepped holds a control
    /// loop's live state (its last commands, the arm's modelled motion, its
    /// reference), which is not carried to another process: a TypeError
    /// saying so, not a tracker that starts over.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let this = slf.borrow();
        if !this.fresh {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "a waiter.Tracker that has stepped holds a control loop's live state and does \
                 not pickle or copy: pickle its plan and make a new Tracker",
            ));
        }
        let py = slf.py();
        let arguments = (this.plan_object.clone_ref(py), this.arm_lag).into_pyobject(py)?;
        PyTuple::new(py, [slf.get_type().into_any(), arguments.into_any()])
    }

    /// The command for the joints `q` (rad) measured at `t` (s): a NumPy
    /// array of shape (7,), rad/s.
    #[pyo3(text_signature = "($self, t, q)")]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.fresh = false;
        let t = convert::number("t", t)?;
        let q = convert::vector("q", q, Some(self.plan.dof()))?;
        let status = self.tracker.step(t, &q, &mut self.dq).map_err(to_py)?;
        self.done = status.done;
        self.status = Some(status);
        Ok(PyArray1::from_slice(py, &self.dq))
    }

    /// The braking command (rad/s, shape (7,)) for a tick whose
    /// measurement cannot be used: the tray brakes to rest within the
    /// payload's limits, and the reference becomes a stop.
    #[pyo3(text_signature = "($self)")]
    fn brake<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.fresh = false;
        self.tracker.brake(&mut self.dq).map_err(to_py)?;
        self.done = false;
        Ok(PyArray1::from_slice(py, &self.dq))
    }

    /// Stop at `t` (s): the time-optimal jerk-limited stop within the
    /// payload's braking limit. Returns `{"duration": s, "distance": m}`.
    #[pyo3(text_signature = "($self, t)")]
    fn stop<'py>(&mut self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        self.fresh = false;
        let t = convert::number("t", t)?;
        let m = self.tracker.stop(t).map_err(to_py)?;
        maneuver(py, &m)
    }

    /// Re-target at `t` (s) to rest at `point` (2 or 3 numbers, m, from the
    /// tray's start) on the current line of motion, after replaying it on
    /// the arm's kinematics. Returns `{"duration": s, "distance": m}`.
    #[pyo3(text_signature = "($self, t, point)")]
    fn retarget<'py>(
        &mut self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        point: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.fresh = false;
        let t = convert::number("t", t)?;
        let values = convert::vector("point", point, None)?;
        let relative = waiter::task::point(&values, "point").map_err(to_py)?;
        let m = self
            .tracker
            .retarget_from_start(t, relative, "point")
            .map_err(to_py)?;
        maneuver(py, &m)
    }

    /// The reference has ended and the tray is within 1 mm of its end.
    #[getter]
    fn done(&self) -> bool {
        self.done
    }

    /// Why the tracker stopped the motion on its own (a str), or None: it
    /// was held at the joints' limits for too long, or `brake()` answered
    /// a refused measurement. The tray then rests short of the plan's end.
    #[getter]
    fn stopped_itself(&self) -> Option<&'static str> {
        self.tracker.stopped_itself()
    }

    /// What the last `step` measured and what its safety filter found:
    /// `{"position_error": m, "orientation_error": rad, "done": bool,
    /// "filter": {"mode", "scale", "tipping_usage", "joint_usage",
    /// "admitted"}, "stopped_itself": None or why the tracker stopped the
    /// motion on its own}`, or None before the first step.
    #[getter]
    fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.status {
            None => Ok(py.None().into_bound(py)),
            Some(s) => to_python(
                py,
                &serde_json::json!({
                    "position_error": s.position_error,
                    "orientation_error": s.orientation_error,
                    "done": s.done,
                    "filter": s.filter,
                    "stopped_itself": s.stopped_itself,
                }),
            ),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "waiter.Tracker(plan of {:.3} s, arm_lag={:?}, done={})",
            self.plan.duration(),
            self.arm_lag,
            if self.done { "True" } else { "False" }
        )
    }
}

/// A stop or re-target as the dict `{"duration": s, "distance": m}`.
fn maneuver<'py>(py: Python<'py>, m: &waiter::track::Maneuver) -> PyResult<Bound<'py, PyAny>> {
    to_python(
        py,
        &serde_json::json!({"duration": m.duration, "distance": m.distance}),
    )
}
