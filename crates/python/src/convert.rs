//! Python arguments as a NumPy user passes them: any number-like (int,
//! float, NumPy scalars, 0-d arrays) for a number, any sequence or array
//! of the right length for a vector (`numpy.asarray(x, dtype=float)`), with
//! `TypeError` for the wrong kind of object (booleans included: `True` is
//! not a velocity) and `ValueError` naming the argument for a wrong value.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// The NumPy array of `value` (no copy when it is one already) and the
/// kind of its dtype (`b`, `i`, `u`, `f`, `c`, `O`, `U`, ...).
fn array<'py>(value: &Bound<'py, PyAny>) -> PyResult<(Bound<'py, PyAny>, char)> {
    let array = value
        .py()
        .import("numpy")?
        .call_method1("asarray", (value,))?;
    let kind: String = array.getattr("dtype")?.getattr("kind")?.extract()?;
    Ok((array, kind.chars().next().unwrap_or('?')))
}

fn type_name(value: &Bound<'_, PyAny>) -> String {
    value
        .get_type()
        .name()
        .map_or_else(|_| "?".into(), |n| n.to_string())
}

/// A masked array is refused: its hidden values would be used.
fn refuse_masked(name: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
    if value.hasattr("mask")? && value.hasattr("filled")? {
        return Err(PyTypeError::new_err(format!(
            "{name} is a masked array: pass plain numbers (numpy.ma.filled or compressed)"
        )));
    }
    Ok(())
}

/// The deepest nesting of a payload dict accepted (a self-referencing dict
/// would recurse without end).
pub const MAX_JSON_DEPTH: usize = 32;

/// A number: an int or float (not a bool), a NumPy scalar or a 0-d array.
///
/// # Errors
/// `TypeError` naming `name` for anything else.
pub fn number(name: &str, value: &Bound<'_, PyAny>) -> PyResult<f64> {
    if value.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a number, not a bool ({})",
            value.repr()?
        )));
    }
    if value.is_exact_instance_of::<PyFloat>() {
        return value.extract();
    }
    if value.is_exact_instance_of::<PyInt>() {
        return value.extract().map_err(|_| {
            let digits = value.repr().map_or(0, |r| r.to_string().len());
            PyValueError::new_err(format!(
                "{name} is an int of {digits} digits: too large for a float"
            ))
        });
    }
    refuse_masked(name, value)?;
    if value.is_instance_of::<PyString>() || value.is_instance_of::<PyBytes>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a number, got {} {}",
            type_name(value),
            value.repr()?
        )));
    }
    let (array, kind) = array(value)?;
    let dims: usize = array.getattr("ndim")?.extract()?;
    if dims != 0 || !matches!(kind, 'i' | 'u' | 'f') {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a number, got {} {}",
            type_name(value),
            value.repr()?
        )));
    }
    array.call_method0("item")?.extract()
}

/// [`number`], `None` for `None`.
///
/// # Errors
/// As [`number`].
pub fn optional(name: &str, value: Option<&Bound<'_, PyAny>>) -> PyResult<Option<f64>> {
    match value {
        Some(v) if !v.is_none() => number(name, v).map(Some),
        _ => Ok(None),
    }
}

/// [`number`], `default` for `None`.
///
/// # Errors
/// As [`number`].
pub fn or(name: &str, value: Option<&Bound<'_, PyAny>>, default: f64) -> PyResult<f64> {
    Ok(optional(name, value)?.unwrap_or(default))
}

/// A flag: `True` or `False` (or a NumPy bool), `default` for `None`.
///
/// # Errors
/// `TypeError` naming `name` for anything else (`1` is not a flag).
pub fn flag(name: &str, value: Option<&Bound<'_, PyAny>>, default: bool) -> PyResult<bool> {
    let Some(value) = value.filter(|v| !v.is_none()) else {
        return Ok(default);
    };
    if value.is_instance_of::<PyBool>() {
        return value.extract();
    }
    let (array, kind) = array(value)?;
    let dims: usize = array.getattr("ndim")?.extract()?;
    if dims == 0 && kind == 'b' {
        return array.call_method0("item")?.extract();
    }
    Err(PyTypeError::new_err(format!(
        "{name} must be True or False, got {} {}",
        type_name(value),
        value.repr()?
    )))
}

/// A whole number in `range`, `default` for `None`.
///
/// # Errors
/// `TypeError` for a bool, a float or another object; `ValueError` naming
/// `name` for one outside `range` (however large: `2**70` too).
pub fn integer(
    name: &str,
    value: Option<&Bound<'_, PyAny>>,
    default: Option<usize>,
    range: std::ops::RangeInclusive<usize>,
) -> PyResult<Option<usize>> {
    let Some(value) = value.filter(|v| !v.is_none()) else {
        return Ok(default);
    };
    let integral = !value.is_instance_of::<PyBool>()
        && (value.is_instance_of::<PyInt>()
            || value.hasattr("__index__")? && {
                let (_, kind) = array(value)?;
                matches!(kind, 'i' | 'u')
            });
    if !integral {
        return Err(PyTypeError::new_err(format!(
            "{name} must be an integer, got {} {}",
            type_name(value),
            value.repr()?
        )));
    }
    let index = value.call_method0("__index__")?;
    let out_of_range = || {
        PyValueError::new_err(format!(
            "{name} is {}: must be an integer in [{}, {}]",
            index.repr().map_or_else(|_| "?".into(), |r| r.to_string()),
            range.start(),
            range.end()
        ))
    };
    let n: i64 = index.extract().map_err(|_| out_of_range())?;
    match usize::try_from(n) {
        Ok(n) if range.contains(&n) => Ok(Some(n)),
        _ => Err(out_of_range()),
    }
}

/// A one-dimensional vector of numbers: any sequence or array-like
/// (`numpy.asarray(value, dtype=float)`), of `len` numbers when given.
///
/// # Errors
/// `TypeError` for a string, booleans or non-numbers; `ValueError` naming
/// `name` for another shape or length.
pub fn vector(name: &str, value: &Bound<'_, PyAny>, len: Option<usize>) -> PyResult<Vec<f64>> {
    if value.is_instance_of::<PyString>() || value.is_instance_of::<PyBytes>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a sequence of numbers, got {} {}",
            type_name(value),
            value.repr()?
        )));
    }
    refuse_masked(name, value)?;
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        for (i, item) in value.try_iter()?.enumerate() {
            let item = item?;
            if item.is_instance_of::<PyBool>() {
                return Err(PyTypeError::new_err(format!(
                    "{name}[{i}] must be a number, not a bool ({})",
                    value.repr()?
                )));
            }
            if item.is_none() || item.is_instance_of::<PyString>() {
                return Err(PyTypeError::new_err(format!(
                    "{name}[{i}] must be a number, got {} {}",
                    type_name(&item),
                    item.repr()?
                )));
            }
        }
    }
    let (array, kind) = array(value)?;
    if !matches!(kind, 'i' | 'u' | 'f') {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a sequence of numbers, got {} {}",
            type_name(value),
            value.repr()?
        )));
    }
    let shape: Vec<usize> = array.getattr("shape")?.extract()?;
    if shape.len() != 1 {
        return Err(PyValueError::new_err(format!(
            "{name} must be one-dimensional, got shape {shape:?}"
        )));
    }
    if let Some(len) = len {
        if shape[0] != len {
            return Err(PyValueError::new_err(format!(
                "{name} has {} number{}: expected {len}",
                shape[0],
                if shape[0] == 1 { "" } else { "s" }
            )));
        }
    }
    let floats: numpy::PyReadonlyArray1<'_, f64> =
        array.call_method1("astype", ("float64",))?.extract()?;
    Ok(floats.as_array().to_vec())
}

/// Every number finite, else `ValueError` naming `name[i]`.
///
/// # Errors
/// `ValueError`.
pub fn finite(name: &str, values: &[f64]) -> PyResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(PyValueError::new_err(format!(
            "{name}[{i}] is {}: must be finite",
            waiter::error::short(values[i])
        ))),
        None => Ok(()),
    }
}

/// A finite number in `(low, high]` (or `[low, high]` when `closed`), else
/// `ValueError` naming `name` with `what`.
///
/// # Errors
/// `ValueError`.
pub fn within(
    name: &str,
    value: f64,
    low: f64,
    high: f64,
    closed: bool,
    what: &str,
) -> PyResult<f64> {
    let above = if closed { value >= low } else { value > low };
    if value.is_finite() && above && value <= high {
        Ok(value)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} is {}: {what}",
            waiter::error::short(value)
        )))
    }
}

/// A Python object as JSON: dicts with string keys, lists and tuples,
/// numbers (NumPy scalars and arrays too, via `tolist()`), strings, bools
/// and `None`, the path of a bad value named (`payload['parts'][0]['mass']
/// is nan`).
///
/// # Errors
/// `ValueError` for a NaN or infinite number, `TypeError` for another
/// object or a non-string key.
pub fn json(path: &str, value: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    json_at(path, value, 0)
}

fn json_at(path: &str, value: &Bound<'_, PyAny>, depth: usize) -> PyResult<serde_json::Value> {
    use serde_json::Value;
    if depth > MAX_JSON_DEPTH {
        return Err(PyValueError::new_err(format!(
            "{path} nests deeper than {MAX_JSON_DEPTH} levels (a dict or list that holds itself?)"
        )));
    }
    if value.is_none() {
        return Ok(Value::Null);
    }
    if value.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(value.extract()?));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(Value::String(value.extract()?));
    }
    if value.is_instance_of::<PyInt>() {
        if let Ok(i) = value.extract::<i64>() {
            return Ok(Value::from(i));
        }
    }
    if value.is_instance_of::<PyFloat>() || value.is_instance_of::<PyInt>() {
        let x: f64 = value.extract()?;
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "{path} is {}: must be a finite number",
                    waiter::error::short(x)
                ))
            });
    }
    if let Ok(dict) = value.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (key, item) in dict.iter() {
            let key: String = key.extract().map_err(|_| {
                PyTypeError::new_err(format!("{path} has a key that is not a string: {}", key))
            })?;
            let inner = json_at(&format!("{path}['{key}']"), &item, depth + 1)?;
            map.insert(key, inner);
        }
        return Ok(Value::Object(map));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, item) in value.try_iter()?.enumerate() {
            items.push(json_at(&format!("{path}[{i}]"), &item?, depth + 1)?);
        }
        return Ok(Value::Array(items));
    }
    if value.hasattr("tolist")? {
        // a NumPy array or scalar
        return json_at(path, &value.call_method0("tolist")?, depth + 1);
    }
    Err(PyTypeError::new_err(format!(
        "{path} holds a {} ({}), not a JSON value",
        type_name(value),
        value.repr()?
    )))
}
