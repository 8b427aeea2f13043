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

/// An integer from Python as a count or an index: a bool, a value that is
/// not an integer (a float, a string), a negative one and one beyond 64
/// bits are input errors naming `field`, where PyO3's own conversion raised
/// `TypeError` or `OverflowError`. numpy integers are integers.
pub(crate) fn count(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<usize> {
    use pyo3::types::{PyBool, PyFloat, PyString};
    let error = |kind| input_error(&InputError::new(field, kind));
    let wrong = |found| {
        error(InputErrorKind::WrongType {
            expected: "an integer",
            found,
        })
    };
    if obj.is_instance_of::<PyBool>() {
        return Err(wrong("a bool"));
    }
    match obj.extract::<i64>() {
        Ok(n) => {
            usize::try_from(n).map_err(|_| error(InputErrorKind::Negative { value: n as Real }))
        }
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) => {
            // 2**63 to 2**64 - 1 fit a count (the callers judge its range).
            if let Ok(n) = obj.extract::<u64>() {
                return usize::try_from(n).map_err(|_| error(InputErrorKind::IntegerTooLarge));
            }
            if obj.lt(0)? {
                let value = obj.extract::<Real>().unwrap_or(Real::NEG_INFINITY);
                Err(error(InputErrorKind::Negative { value }))
            } else {
                Err(error(InputErrorKind::IntegerTooLarge))
            }
        }
        Err(_) if obj.is_instance_of::<PyFloat>() => Err(wrong("a float")),
        Err(_) if obj.is_instance_of::<PyString>() => Err(wrong("a string")),
        Err(_) => Err(wrong("another Python type")),
    }
}

/// [`count`] of each item of a sequence, named `field[k]`.
pub(crate) fn counts(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vec<usize>> {
    let items: Vec<Bound<'_, PyAny>> = obj.extract().map_err(|_| {
        input_error(&InputError::new(
            field,
            InputErrorKind::WrongType {
                expected: "a sequence of integers",
                found: "another Python type",
            },
        ))
    })?;
    items
        .iter()
        .enumerate()
        .map(|(k, item)| count(item, &format!("{field}[{k}]")))
        .collect()
}

/// [`count`] of an optional argument: None stays None.
fn optional_count(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Option<usize>> {
    if obj.is_none() {
        Ok(None)
    } else {
        count(obj, field).map(Some)
    }
}

/// `threads` for `from_py_with`: None (one per core) or a count, checked
/// against the limit where the pool is built.
pub(crate) fn threads_arg(obj: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
    optional_count(obj, "threads")
}

/// `max_iterations` for `from_py_with`: None (the default) or 1 to
/// `u32::MAX`.
pub(crate) fn max_iterations_arg(obj: &Bound<'_, PyAny>) -> PyResult<Option<u32>> {
    let Some(n) = optional_count(obj, "max_iterations")? else {
        return Ok(None);
    };
    match u32::try_from(n) {
        Ok(m) if m >= 1 => Ok(Some(m)),
        _ => Err(input_error(&InputError::new(
            "max_iterations",
            InputErrorKind::OutOfRange {
                value: n,
                min: 1,
                max: u32::MAX as usize,
            },
        ))),
    }
}

/// `cone_edges` for `from_py_with`.
pub(crate) fn cone_edges_arg(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    count(obj, "cone_edges")
}

/// `linf_points` for `from_py_with`.
pub(crate) fn linf_points_arg(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    count(obj, "linf_points")
}

/// `lines` for `from_py_with`: None or a sequence of line numbers.
pub(crate) fn lines_arg(obj: &Bound<'_, PyAny>) -> PyResult<Option<Vec<usize>>> {
    if obj.is_none() {
        Ok(None)
    } else {
        counts(obj, "lines").map(Some)
    }
}

/// An agent's `contacts` for `from_py_with`: indices into the grasp.
pub(crate) fn contacts_arg(obj: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    counts(obj, "contacts")
}

/// A matrix of numbers from nested sequences or a 2-D numpy array of any
/// numeric dtype, as rows; a ragged, non-numeric or not 2-D value is an
/// input error naming `field` (PyO3's and numpy's own conversions raised
/// `TypeError` or a plain `ValueError`).
pub(crate) fn matrix(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vec<Vec<Real>>> {
    float_lists(
        obj,
        field,
        2,
        "a 2-D array of numbers (rows of equal length)",
        "ragged rows or something that is not numbers",
    )?
    .extract()
}

/// `obj` through `numpy.asarray(obj, dtype="float64")`, as the nested lists of
/// `ndim` levels, or an input error naming `field` that it is not
/// `expected` (found: `unreadable` where numpy cannot read it, else an
/// array of another dimension).
fn float_lists<'py>(
    obj: &Bound<'py, PyAny>,
    field: &str,
    ndim: usize,
    expected: &'static str,
    unreadable: &'static str,
) -> PyResult<Bound<'py, PyAny>> {
    let wrong = |found: &'static str| {
        input_error(&InputError::new(
            field,
            InputErrorKind::WrongType { expected, found },
        ))
    };
    if holds_bool(obj, ndim) {
        return Err(wrong("a bool among the numbers"));
    }
    let py = obj.py();
    let kwargs = pyo3::types::PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    let Ok(array) = py
        .import("numpy")?
        .call_method("asarray", (obj,), Some(&kwargs))
    else {
        return Err(wrong(unreadable));
    };
    let found: usize = array.getattr("ndim")?.extract()?;
    if found != ndim {
        return Err(wrong("an array of another dimension"));
    }
    array.call_method0("tolist")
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

/// How deep a dict handed to `Problem.from_dict` may nest (as the JSON
/// reader's limit).
const MAX_DEPTH: usize = 128;

/// A Python value as JSON, for `Problem.from_dict`: dicts with string keys,
/// lists and tuples, strings, booleans, ints, floats and None, and numpy
/// scalars and arrays (through `item()` and `tolist()`). A non-finite float
/// or a value of another type is an input error naming its path in the
/// document (`contacts[0].friction`), where a round trip through JSON text
/// once named a line and column of text the caller never wrote, or raised
/// a `TypeError` for a numpy scalar.
pub(crate) fn py_to_json(v: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    json_at(v, "", 0)
}

/// [`py_to_json`] of the value at `path`, `depth` levels down.
fn json_at(v: &Bound<'_, PyAny>, path: &str, depth: usize) -> PyResult<serde_json::Value> {
    use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
    use serde_json::Value;
    if depth > MAX_DEPTH {
        return Err(raise(
            path,
            "TooDeep",
            &format!("{path}: nests deeper than {MAX_DEPTH} levels"),
        ));
    }
    let wrong = |expected: &'static str| {
        input_error(&InputError::new(
            path,
            InputErrorKind::WrongType {
                expected,
                found: "another Python type",
            },
        ))
    };
    if v.is_none() {
        return Ok(Value::Null);
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(Value::from(i));
        }
        if let Ok(u) = v.extract::<u64>() {
            return Ok(Value::from(u));
        }
        // Beyond 64 bits: as a float, as JSON text would read it.
        let x: Real = v.extract()?;
        return number(x, path);
    }
    if v.is_instance_of::<PyFloat>() {
        return number(v.extract()?, path);
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, item) in d.iter() {
            let Ok(key) = k.extract::<String>() else {
                return Err(wrong("a dict with string keys"));
            };
            let at = crate::error::join_path(path, &key);
            map.insert(key, json_at(&item, &at, depth + 1)?);
        }
        return Ok(Value::Object(map));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        return items
            .iter()
            .enumerate()
            .map(|(i, item)| json_at(item, &format!("{path}[{i}]"), depth + 1))
            .collect::<PyResult<Vec<_>>>()
            .map(Value::Array);
    }
    // numpy: an array as nested lists, a scalar as its Python value.
    for method in ["tolist", "item"] {
        if v.hasattr(method)? {
            let plain = v.call_method0(method)?;
            if !plain.is(v) {
                return json_at(&plain, path, depth + 1);
            }
        }
    }
    Err(wrong(
        "a JSON value (dict, list, str, number, bool or None)",
    ))
}

/// A float as a JSON number: finite, else an input error at `path`.
fn number(x: Real, path: &str) -> PyResult<serde_json::Value> {
    serde_json::Number::from_f64(x)
        .map(serde_json::Value::Number)
        .ok_or_else(|| {
            input_error(&InputError::new(
                path,
                InputErrorKind::NotFinite { value: x },
            ))
        })
}

/// A flat sequence of numbers from a Python sequence or a numpy array of any
/// numeric dtype; a nested or non-numeric value is an input error naming
/// `field` (PyO3's own extraction raised `TypeError` for a `(1, 6)` array).
pub(crate) fn floats(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vec<Real>> {
    if let Ok(v) = obj.extract::<Vec<Real>>() {
        if !holds_bool(obj, 1) {
            return Ok(v);
        }
    }
    float_lists(
        obj,
        field,
        1,
        "a flat list of numbers",
        "something that is not numbers",
    )?
    .extract()
}

/// `position` for `from_py_with`.
pub(crate) fn position_arg(obj: &Bound<'_, PyAny>) -> PyResult<Vec<Real>> {
    floats(obj, "position")
}

/// `normal` for `from_py_with`.
pub(crate) fn normal_arg(obj: &Bound<'_, PyAny>) -> PyResult<Vec<Real>> {
    floats(obj, "normal")
}

/// `wrench` for `from_py_with` (named `external_wrench`, as the
/// conversion of its six numbers names it).
pub(crate) fn wrench_arg(obj: &Bound<'_, PyAny>) -> PyResult<Vec<Real>> {
    floats(obj, "external_wrench")
}

/// Whether `x` is a bool, Python's or numpy's (`np.True_`, or an array of
/// them): numeric conversions take `True` for 1.0, which is never what a
/// caller who passed it meant.
fn is_bool(x: &Bound<'_, PyAny>) -> bool {
    use pyo3::types::{PyBool, PyFloat, PyInt};
    if x.is_exact_instance_of::<PyFloat>() || x.is_exact_instance_of::<PyInt>() {
        return false;
    }
    x.is_instance_of::<PyBool>() || dtype_kind(x).is_some_and(|k| k == "b")
}

/// numpy's one-letter dtype kind of `x` (`"f"`, `"b"`, `"O"`), if it has one.
fn dtype_kind(x: &Bound<'_, PyAny>) -> Option<String> {
    x.getattr("dtype")
        .and_then(|d| d.getattr("kind"))
        .and_then(|k| k.extract::<String>())
        .ok()
}

/// Whether `obj`, a number or up to `depth` levels of lists, tuples or
/// numpy arrays, holds a bool anywhere (`[1, True, 0]` reads as numbers in
/// PyO3 and in `numpy.asarray`; a bool array is one as a whole).
fn holds_bool(obj: &Bound<'_, PyAny>, depth: usize) -> bool {
    use pyo3::types::{PyList, PyTuple};
    if is_bool(obj) {
        return true;
    }
    let sequence = obj.is_instance_of::<PyList>()
        || obj.is_instance_of::<PyTuple>()
        || dtype_kind(obj).is_some_and(|k| k == "O");
    depth > 0
        && sequence
        && obj
            .try_iter()
            .is_ok_and(|items| items.flatten().any(|item| holds_bool(&item, depth - 1)))
}

/// A real number from Python: a float, an int or a numpy scalar. A bool,
/// a string or another type is an input error naming `field`, where PyO3's
/// own conversion raised `TypeError` (and took `True` for 1). Its range is
/// judged where the value is used.
fn real(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Real> {
    use pyo3::types::PyString;
    let wrong = |found| {
        input_error(&InputError::new(
            field,
            InputErrorKind::WrongType {
                expected: "a number",
                found,
            },
        ))
    };
    // A Python float is the common case: no attribute lookups.
    if obj.is_exact_instance_of::<pyo3::types::PyFloat>() {
        return obj.extract::<Real>();
    }
    if is_bool(obj) {
        return Err(wrong("a bool"));
    }
    if obj.is_instance_of::<PyString>() {
        return Err(wrong("a string"));
    }
    obj.extract::<Real>()
        .map_err(|_| wrong("another Python type"))
}

/// [`real`] of an optional argument: None stays None.
fn optional_real(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Option<Real>> {
    if obj.is_none() {
        Ok(None)
    } else {
        real(obj, field).map(Some)
    }
}

/// [`floats`] of an optional argument: None stays None.
fn optional_floats(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Option<Vec<Real>>> {
    if obj.is_none() {
        Ok(None)
    } else {
        floats(obj, field).map(Some)
    }
}

/// [`matrix`] of an optional argument: None stays None.
fn optional_matrix(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Option<Vec<Vec<Real>>>> {
    if obj.is_none() {
        Ok(None)
    } else {
        matrix(obj, field).map(Some)
    }
}

/// `from_py_with` converters of numeric arguments, each naming the
/// format's field (`mu` is the format's `friction`).
macro_rules! numeric_args {
    ($($(#[$doc:meta])* $name:ident -> $t:ty = $conv:ident($field:literal);)*) => {
        $(
            $(#[$doc])*
            pub(crate) fn $name(obj: &Bound<'_, PyAny>) -> PyResult<$t> {
                $conv(obj, $field)
            }
        )*
    };
}

numeric_args! {
    /// μ.
    mu_arg -> Real = real("friction");
    /// γ (m).
    gamma_arg -> Real = real("torsional_friction");
    /// The least normal force (N).
    min_normal_force_arg -> Real = real("min_normal_force");
    /// The largest normal force (N), or None.
    max_normal_force_arg -> Option<Real> = optional_real("max_normal_force");
    /// The friction margin, 0 to 1.
    friction_margin_arg -> Real = real("friction_margin");
    /// A check's relative tolerance.
    tolerance_arg -> Real = real("tolerance");
    /// A friction margin overriding a problem's, or None.
    optional_friction_margin_arg -> Option<Real> = optional_real("friction_margin");
    /// An agent's total normal force limit (N), or None.
    max_total_normal_force_arg -> Option<Real> = optional_real("max_total_normal_force");
    /// The metrics' torque scale (m), or None.
    torque_scale_arg -> Option<Real> = optional_real("torque_scale");
    /// An agent's joint effort limits, or None.
    max_joint_torque_arg -> Option<Vec<Real>> = optional_floats("max_joint_torque");
    /// An agent's joint bias efforts, or None.
    joint_torque_bias_arg -> Option<Vec<Real>> = optional_floats("joint_torque_bias");
    /// A disturbance box's force half widths (N), or None.
    force_half_widths_arg -> Option<Vec<Real>> = optional_floats("disturbance.force_half_widths");
    /// A disturbance box's torque half widths (N·m), or None.
    torque_half_widths_arg -> Option<Vec<Real>> = optional_floats("disturbance.torque_half_widths");
    /// A disturbance's listed wrenches, rows of six, or None.
    wrenches_arg -> Option<Vec<Vec<Real>>> = optional_matrix("disturbance.wrenches");
    /// An optional external wrench, six numbers.
    optional_wrench_arg -> Option<Vec<Real>> = optional_floats("external_wrench");
}
