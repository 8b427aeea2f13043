//! From Python values to the crate's types and back: every failure an
//! `InputError` with the field named.

use pyo3::prelude::*;

use super::InputError as PyInputError;
use crate::allocate::{AllocateError, Objective, Settings, Task};
use crate::error::{InputError, InputErrorKind};
use crate::math::{Real, Vector3};
use crate::problem::ProblemError;
use crate::spatial::Wrench;

/// The kind of an input error as a short name (`NotFinite`, `Negative`).
fn kind_name(kind: &InputErrorKind) -> String {
    let debug = format!("{kind:?}");
    debug
        .split(|c: char| !c.is_alphanumeric())
        .next()
        .unwrap_or_default()
        .to_string()
}

/// `screwgrasp.InputError` for a crate input error, with `field` and `kind`.
pub(crate) fn input_error(e: &InputError) -> PyErr {
    raise(&e.field, &kind_name(&e.kind), &e.to_string())
}

/// `screwgrasp.InputError` with its message, field and kind.
pub(crate) fn raise(field: &str, kind: &str, message: &str) -> PyErr {
    let err = PyInputError::new_err(message.to_string());
    Python::attach(|py| {
        let value = err.value(py);
        // Setting attributes on a fresh exception instance cannot fail.
        let _ = value.setattr("field", field);
        let _ = value.setattr("kind", kind);
    });
    err
}

/// The error of a call that could not start; `within` prefixes the field
/// (`[g]` for a batch's grasp `g`, empty otherwise).
pub(crate) fn allocate_error(e: &AllocateError, within: &str) -> PyErr {
    match e {
        AllocateError::Input(e) if within.is_empty() => input_error(e),
        AllocateError::Input(e) => input_error(&e.clone().within(within)),
        AllocateError::ScrewPathUnavailable(reason) => {
            let field = if within.is_empty() {
                "path".to_string()
            } else {
                format!("{within}.path")
            };
            raise(
                &field,
                "ScrewPathUnavailable",
                &format!("{field}: the screw path does not apply: {reason}"),
            )
        }
    }
}

/// A problem that could not be read: its first field error (every line in
/// the message), or the syntax error.
pub(crate) fn problem_error(e: &ProblemError) -> PyErr {
    let message = e.lines().join("; ");
    match (e.fields().first(), e) {
        (Some(first), _) => raise(&first.field, &kind_name(&first.kind), &message),
        // Not JSON, or JSON the reader refuses (a key given twice): the
        // path where it happened, when inside the document.
        (
            None,
            ProblemError::Syntax {
                path: Some(path), ..
            },
        ) => raise(path, "Unreadable", &message),
        (None, _) => raise("", "Unreadable", &message),
    }
}

/// A 3-vector from a sequence of three numbers.
pub(crate) fn vec3(v: &[Real], field: &str) -> PyResult<Vector3> {
    match v {
        [x, y, z] => Ok(Vector3::new(*x, *y, *z)),
        _ => Err(input_error(&InputError::new(
            field,
            InputErrorKind::WrongLength {
                expected: 3,
                found: v.len(),
            },
        ))),
    }
}

/// A wrench from six numbers `(force ; torque about the origin)`, checked.
pub(crate) fn wrench(v: &[Real], field: &str) -> PyResult<Wrench> {
    if v.len() != 6 {
        return Err(input_error(&InputError::new(
            field,
            InputErrorKind::WrongLength {
                expected: 6,
                found: v.len(),
            },
        )));
    }
    let w = Wrench::new(
        Vector3::new(v[0], v[1], v[2]),
        Vector3::new(v[3], v[4], v[5]),
    );
    w.validate().map_err(|e| input_error(&e.within(field)))?;
    Ok(w)
}

/// The task of an objective name and a friction margin, checked.
pub(crate) fn task(objective: &str, friction_margin: Real) -> PyResult<Task> {
    let objective = Objective::from_name(objective).ok_or_else(|| {
        input_error(&InputError::new(
            "objective",
            InputErrorKind::UnknownName {
                found: objective.to_string(),
                allowed: &Objective::NAMES,
            },
        ))
    })?;
    let task = Task::new(objective).with_friction_margin(friction_margin);
    task.validate().map_err(|e| input_error(&e))?;
    Ok(task)
}

/// Settings from a path, an engine (names as on the command line) and an
/// iteration limit.
pub(crate) fn settings(
    path: &str,
    engine: &str,
    max_iterations: Option<u32>,
) -> PyResult<Settings> {
    let name = |field: &str, value: &str, allowed: &'static [&'static str]| {
        if allowed.contains(&value) {
            Ok(serde_json::Value::String(value.to_string()))
        } else {
            Err(input_error(&InputError::new(
                field,
                InputErrorKind::UnknownName {
                    found: value.to_string(),
                    allowed,
                },
            )))
        }
    };
    let mut object = serde_json::Map::new();
    object.insert(
        "path".into(),
        name("path", path, &["auto", "screw", "general"])?,
    );
    object.insert(
        "engine".into(),
        name("engine", engine, &["auto", "structured", "clarabel"])?,
    );
    if let Some(m) = max_iterations {
        object.insert("max_iterations".into(), m.into());
    }
    let settings: Settings = serde_json::from_value(serde_json::Value::Object(object))
        .map_err(|e| raise("settings", "Invalid", &e.to_string()))?;
    settings.validate().map_err(|e| input_error(&e))?;
    Ok(settings)
}

/// A metrics error as a Python exception: bad settings are input errors.
pub(crate) fn metrics_error(e: &crate::metrics::MetricsError) -> PyErr {
    match e {
        crate::metrics::MetricsError::Input(e) => input_error(e),
        e @ crate::metrics::MetricsError::Hull(_) => {
            pyo3::exceptions::PyRuntimeError::new_err(e.to_string())
        }
    }
}

/// A JSON text as Python objects (`json.loads`).
pub(crate) fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// A serialisable value as Python objects.
pub(crate) fn to_py<'py, T: serde::Serialize>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    json_to_py(py, &text)
}
