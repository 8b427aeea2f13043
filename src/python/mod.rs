//! The Python package's native module, `screwgrasp._core` (the `python`
//! feature; built by maturin, see `pyproject.toml`).
//!
//! It wraps the public API and nothing else: every number comes from the
//! crate's own functions. Conventions are the crate's: SI units, the object
//! frame, wrenches `(force ; torque about the origin)`, normals into the
//! object, and `Σ w_i + w_ext = 0`. Input errors raise
//! `screwgrasp.InputError` (a `ValueError`) with the field path in
//! `.field`; how a solve ended (optimal, infeasible, solver failure) is a
//! status, never an exception. The pure-Python parts of the package
//! (MuJoCo, Ray, the batch wrapper) live beside this file in
//! `src/python/screwgrasp/`.
// PyO3's macros expand to unsafe FFI glue; the crate's own code stays safe.
#![allow(unsafe_code)]

mod batch;
mod convert;
mod families;
mod types;

use pyo3::prelude::*;

// Named `screwgrasp.InputError`, where the package exports it, so that it
// pickles (a Ray worker's error reaches the driver as this class).
pyo3::create_exception!(
    screwgrasp,
    InputError,
    pyo3::exceptions::PyValueError,
    "Invalid input: `field` is the JSON path of the offending field (`contacts[2].normal`), `kind` what is wrong (`NotFinite`, `Negative`, ...)."
);

/// The native module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    types::register(m)?;
    batch::register(m)?;
    families::register(m)?;
    Ok(())
}
