//! Many problems at once, in parallel (rayon) with the GIL released: the
//! vectorised allocation of stacked arrays, and the batch lines of JSON
//! problems (what `screwgrasp batch` writes, for Ray).

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use super::convert::{allocate_error, input_error, lines_arg, raise, settings, task, threads_arg};
use crate::allocate::{Allocation, Status, allocate};
use crate::contact::{Contact, ContactModel};
use crate::error::{InputError, InputErrorKind};
use crate::grasp::Grasp;
use crate::math::{Real, Vector3};
use crate::problem::{JsonLines, Problem, solution_line};
use crate::spatial::Wrench;

/// The most threads a call may ask for, as the CLI's `--jobs`.
const MAX_THREADS: usize = 1024;

/// Runs `f` on `threads` threads (rayon's global pool when None); 0 or
/// more than [`MAX_THREADS`] is an input error naming `threads`, as the
/// CLI's `--jobs` refuses them.
fn on_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    match threads {
        None => Ok(f()),
        Some(n) if !(1..=MAX_THREADS).contains(&n) => Err(input_error(&InputError::new(
            "threads",
            InputErrorKind::OutOfRange {
                value: n,
                min: 1,
                max: MAX_THREADS,
            },
        ))),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| pool.install(f))
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string())),
    }
}

/// An array's shape check, as an input error naming the argument.
fn shape(field: &str, found: &[usize], expected: &[usize]) -> PyResult<()> {
    if found == expected {
        Ok(())
    } else {
        Err(input_error(&InputError::new(
            field,
            InputErrorKind::MatrixShape {
                rows: expected.first().copied().unwrap_or(0),
                cols: expected.iter().skip(1).product(),
                found: format!("shape {found:?}, expected {expected:?}"),
            },
        )))
    }
}

/// Allocates `B` grasps of `k` contacts each, in parallel: `positions` and
/// `normals` `B × k × 3` (m; normals into the object), `friction` `B × k`
/// (μ), `wrenches` `B × 6` (the world's force, N, and torque about the
/// origin, N·m), every contact of `model` (`point`, `soft` with
/// `torsional_friction` `B × k` in m, or `frictionless`). Returns a dict of
/// stacked arrays (NaN where a grasp is not optimal) and a status per
/// grasp; an invalid grasp raises `InputError` naming `[b].contacts[i]…`
/// (or `[b].path` where the screw path is asked of a grasp it does not
/// take), and `torsional_friction` with a model other than `soft` is refused.
#[pyfunction]
#[pyo3(signature = (positions, normals, friction, wrenches, model = "point", torsional_friction = None, objective = "min_normal_sum", friction_margin = 0.0, path = "auto", engine = "auto", threads = None))]
#[allow(clippy::too_many_arguments)]
fn allocate_batch<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray3<'py, Real>,
    normals: PyReadonlyArray3<'py, Real>,
    friction: PyReadonlyArray2<'py, Real>,
    wrenches: PyReadonlyArray2<'py, Real>,
    model: &str,
    torsional_friction: Option<PyReadonlyArray2<'py, Real>>,
    objective: &str,
    #[pyo3(from_py_with = super::convert::friction_margin_arg)] friction_margin: Real,
    path: &str,
    engine: &str,
    #[pyo3(from_py_with = threads_arg)] threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let t = task(objective, friction_margin)?;
    let s = settings(path, engine, None)?;
    let (p, n, mu, w) = (
        positions.as_array(),
        normals.as_array(),
        friction.as_array(),
        wrenches.as_array(),
    );
    let (b, k) = (p.shape()[0], p.shape()[1]);
    shape("positions", p.shape(), &[b, k, 3])?;
    shape("normals", n.shape(), &[b, k, 3])?;
    shape("friction", mu.shape(), &[b, k])?;
    shape("wrenches", w.shape(), &[b, 6])?;
    let gamma = torsional_friction.as_ref().map(|g| g.as_array());
    match (model, &gamma) {
        ("soft", Some(g)) => shape("torsional_friction", g.shape(), &[b, k])?,
        ("soft", None) => {
            return Err(raise(
                "torsional_friction",
                "RequiredForModel",
                "torsional_friction: is required for soft contacts",
            ));
        }
        ("point" | "frictionless", Some(_)) => {
            // As the problem format: a torsional coefficient on a contact
            // that has no torsion is refused, not silently ignored.
            return Err(raise(
                "torsional_friction",
                "NotForModel",
                &format!("torsional_friction: is only for soft contacts, not {model} ones"),
            ));
        }
        ("point" | "frictionless", None) => {}
        (other, _) => {
            return Err(input_error(&InputError::new(
                "model",
                InputErrorKind::UnknownName {
                    found: other.to_string(),
                    allowed: &["frictionless", "point", "soft"],
                },
            )));
        }
    }
    let mut problems: Vec<(Grasp, Wrench)> = Vec::with_capacity(b);
    for g in 0..b {
        let at = format!("[{g}]");
        let contacts = (0..k)
            .map(|i| {
                let v = |a: &numpy::ndarray::ArrayView3<'_, Real>| {
                    Vector3::new(a[(g, i, 0)], a[(g, i, 1)], a[(g, i, 2)])
                };
                let m = match (model, &gamma) {
                    ("soft", Some(gm)) => ContactModel::Soft {
                        friction: mu[(g, i)],
                        torsional_friction: gm[(g, i)],
                    },
                    ("frictionless", _) => ContactModel::Frictionless,
                    _ => ContactModel::Point {
                        friction: mu[(g, i)],
                    },
                };
                Contact::new(v(&p), v(&n), m).map_err(|e| e.within(&format!("contacts[{i}]")))
            })
            .collect::<Result<Vec<_>, _>>()
            .and_then(Grasp::new)
            .map_err(|e| input_error(&e.within(&at)))?;
        let wrench = Wrench::new(
            Vector3::new(w[(g, 0)], w[(g, 1)], w[(g, 2)]),
            Vector3::new(w[(g, 3)], w[(g, 4)], w[(g, 5)]),
        );
        wrench
            .validate()
            .map_err(|e| input_error(&e.within(&format!("{at}.external_wrench"))))?;
        problems.push((contacts, wrench));
    }
    // A call that cannot start (the screw path asked of a grasp it does not
    // apply to) raises, as `allocate` does, naming the grasp.
    let solved: Vec<Allocation> = py
        .detach(|| {
            on_threads(threads, || {
                problems
                    .par_iter()
                    .map(|(g, w)| allocate(g, w, &t, &s))
                    .collect::<Vec<_>>()
            })
        })?
        .into_iter()
        .enumerate()
        .map(|(g, a)| a.map_err(|e| allocate_error(&e, &format!("[{g}]"))))
        .collect::<PyResult<_>>()?;
    let nan = Real::NAN;
    let mut forces = Array3::from_elem((b, k, 3), nan);
    let mut tangential = Array3::from_elem((b, k, 3), nan);
    let mut normal = Array2::from_elem((b, k), nan);
    let mut torsion = Array2::from_elem((b, k), nan);
    let mut usage = Array2::from_elem((b, k), nan);
    let mut value = Array1::from_elem(b, nan);
    let mut residual = Array1::from_elem(b, nan);
    let mut twist = Array2::from_elem((b, 6), nan);
    let mut iterations = Array1::from_elem(b, 0i64);
    let mut status = Vec::with_capacity(b);
    for (g, a) in solved.iter().enumerate() {
        status.push(a.status.name());
        iterations[g] = i64::from(a.solver.iterations);
        match &a.status {
            Status::Optimal(o) => {
                value[g] = o.objective_value;
                residual[g] = o.residual;
                for (i, c) in o.contacts.iter().enumerate() {
                    for r in 0..3 {
                        forces[(g, i, r)] = c.force[r];
                        tangential[(g, i, r)] = c.tangential_force[r];
                    }
                    normal[(g, i)] = c.normal_force;
                    torsion[(g, i)] = c.torsion;
                    usage[(g, i)] = c.friction_usage;
                }
            }
            Status::Infeasible(c) => {
                for r in 0..3 {
                    twist[(g, r)] = c.twist.angular[r];
                    twist[(g, 3 + r)] = c.twist.linear[r];
                }
            }
            Status::SolverFailure(_) => {}
        }
    }
    let d = PyDict::new(py);
    d.set_item("status", status)?;
    d.set_item("forces", forces.into_pyarray(py))?;
    d.set_item("normal_forces", normal.into_pyarray(py))?;
    d.set_item("tangential_forces", tangential.into_pyarray(py))?;
    d.set_item("torsions", torsion.into_pyarray(py))?;
    d.set_item("friction_usage", usage.into_pyarray(py))?;
    d.set_item("objective_value", value.into_pyarray(py))?;
    d.set_item("residual", residual.into_pyarray(py))?;
    d.set_item("escape_twist", twist.into_pyarray(py))?;
    d.set_item("iterations", iterations.into_pyarray(py))?;
    Ok(d)
}

/// The `screwgrasp batch` output line (JSON text) of each problem text, in
/// parallel, in order: `files[i]` and `lines[i]` (1-based) are echoed as
/// the line's `file` and `line` (defaults: `"<lines>"` and `i + 1`); where
/// `errors[i]` is not None, the line could not be read (as
/// [`jsonl_lines`] reports) and its solution is `invalid_input` with that
/// error. `path` and `engine` as for `allocate` (`batch --path/--engine`).
#[pyfunction]
#[pyo3(signature = (texts, files = None, lines = None, threads = None, errors = None, path = "auto", engine = "auto"))]
#[allow(clippy::too_many_arguments)]
fn solve_lines(
    py: Python<'_>,
    texts: Vec<String>,
    files: Option<Vec<String>>,
    #[pyo3(from_py_with = lines_arg)] lines: Option<Vec<usize>>,
    #[pyo3(from_py_with = threads_arg)] threads: Option<usize>,
    errors: Option<Vec<Option<String>>>,
    path: &str,
    engine: &str,
) -> PyResult<Vec<String>> {
    let settings = settings(path, engine, None)?;
    for (name, len) in [
        ("files", files.as_ref().map(Vec::len)),
        ("lines", lines.as_ref().map(Vec::len)),
        ("errors", errors.as_ref().map(Vec::len)),
    ] {
        if let Some(len) = len.filter(|l| *l != texts.len()) {
            return Err(input_error(&InputError::new(
                name,
                InputErrorKind::WrongLength {
                    expected: texts.len(),
                    found: len,
                },
            )));
        }
    }
    py.detach(|| {
        on_threads(threads, || {
            texts
                .par_iter()
                .enumerate()
                .map(|(i, text)| {
                    let file = files.as_ref().map_or("<lines>", |f| f[i].as_str());
                    let line = lines.as_ref().map_or(i + 1, |l| l[i]);
                    let p = match errors.as_ref().and_then(|e| e[i].clone()) {
                        Some(error) => Err(error),
                        None => Problem::from_json(text).map_err(|e| e.to_string()),
                    };
                    solution_line(file, Some(line), p, &settings).0
                })
                .collect()
        })
    })
}

/// The problem lines of the `.jsonl` file `path`, as `screwgrasp batch`
/// reads them: `(lines, texts, errors)`, the line numbers (1-based, blank
/// lines skipped but counted), the texts, and for a line that cannot be a
/// problem (not UTF-8, longer than 64 MiB) its error (its text empty),
/// else None. Split at `\n` bytes only.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn jsonl_lines(
    py: Python<'_>,
    path: std::path::PathBuf,
) -> PyResult<(Vec<usize>, Vec<String>, Vec<Option<String>>)> {
    if path.is_dir() {
        return Err(pyo3::exceptions::PyIsADirectoryError::new_err(format!(
            "{}: is a directory, not a .jsonl file",
            path.display()
        )));
    }
    let file = std::fs::File::open(&path)?;
    Ok(py.detach(|| {
        let (mut lines, mut texts, mut errors) = (Vec::new(), Vec::new(), Vec::new());
        for l in JsonLines::new(std::io::BufReader::new(file)) {
            lines.push(l.line);
            match l.text {
                Ok(t) => {
                    texts.push(t);
                    errors.push(None);
                }
                Err(e) => {
                    texts.push(String::new());
                    errors.push(Some(e));
                }
            }
        }
        (lines, texts, errors)
    }))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(allocate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(solve_lines, m)?)?;
    m.add_function(wrap_pyfunction!(jsonl_lines, m)?)?;
    Ok(())
}
