//! The payload and the tray of `waiter.plan` and `waiter.stability`: from
//! `None`, a file path or a dict.

use std::path::PathBuf;

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use waiter_stability::Payload;

use crate::{convert, to_py};

/// The payload from `None` (the plywood block), a file path (`str` or
/// `os.PathLike`) or a dict (NumPy values allowed, each bad value named).
pub(crate) fn payload_from(payload: Option<&Bound<'_, PyAny>>) -> PyResult<Payload> {
    match payload.filter(|p| !p.is_none()) {
        None => waiter::stability::load_payload(None).map_err(to_py),
        Some(p) if p.is_instance_of::<PyDict>() => {
            let value = convert::json("payload", p)?;
            Payload::from_json(&value.to_string()).map_err(payload_error)
        }
        Some(p) if p.is_instance_of::<PyString>() || p.hasattr("__fspath__")? => {
            let path: PathBuf = p.extract()?;
            waiter::stability::load_payload(Some(&path)).map_err(to_py)
        }
        Some(p) => Err(PyTypeError::new_err(format!(
            "payload must be None, a file path or a dict, got {} {}",
            p.get_type().name()?,
            p.repr()?
        ))),
    }
}

/// The tray from `None` (none: the payload alone), a tray file's path
/// (`str` or `os.PathLike`; payload paths relative to the file) or a dict
/// (the file's content; payload paths relative to the working directory,
/// or payload dicts).
pub(crate) fn tray_from(tray: Option<&Bound<'_, PyAny>>) -> PyResult<Option<waiter::tray::Tray>> {
    match tray.filter(|t| !t.is_none()) {
        None => Ok(None),
        Some(t) if t.is_instance_of::<PyDict>() => {
            let value = convert::json("tray", t)?;
            waiter::tray::Tray::from_json(&value.to_string(), std::path::Path::new("."))
                .map(Some)
                .map_err(to_py)
        }
        Some(t) if t.is_instance_of::<PyString>() || t.hasattr("__fspath__")? => {
            let path: PathBuf = t.extract()?;
            waiter::tray::Tray::load(&path).map(Some).map_err(to_py)
        }
        Some(t) => Err(PyTypeError::new_err(format!(
            "tray must be None, a file path or a dict, got {} {}",
            t.get_type().name()?,
            t.repr()?
        ))),
    }
}

/// A payload dict's error, said of the dict: serde's line and column are
/// of a text the user never saw (dropped), a value of the wrong type is a
/// `TypeError`, and every message starts with `payload`.
fn payload_error(error: waiter_stability::StabilityError) -> PyErr {
    match error {
        waiter_stability::StabilityError::Json { source } => {
            let text = source.to_string();
            let text = text.split(" at line ").next().unwrap_or(&text).to_string();
            if text.starts_with("invalid type") {
                PyTypeError::new_err(format!("payload: {text}"))
            } else {
                PyValueError::new_err(format!("payload: {text}"))
            }
        }
        other => PyValueError::new_err(format!("payload: {other}")),
    }
}
