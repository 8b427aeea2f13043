//! The Python classes and functions that mirror the crate's API.

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{
    allocate_error, cone_edges_arg, contacts_arg, input_error, json_to_py, linf_points_arg, matrix,
    max_iterations_arg, normal_arg, position_arg, problem_error, py_to_json, settings, task, to_py,
    vec3, wrench_arg,
};
use crate::agent::{Agent, JointModel};
use crate::allocate::{
    Allocation, ContactForce, ReusableAllocator, Settings, Status, allocate, check_forces,
    force_closure, min_friction_for_closure,
};
use crate::contact::{Contact, ContactModel};
use crate::error::{InputError, InputErrorKind};
use crate::grasp::Grasp;
use crate::math::Real;
use crate::problem::{AnalysisOut, CheckOut, LocateOut, Problem, SolutionOut};
use crate::scaled::grasp_matrix;

/// One contact (object frame, SI): `position` (m), `normal` into the
/// object (any length, normalised), the model's coefficients, and normal
/// force bounds (N).
#[pyclass(name = "Contact", module = "screwgrasp", frozen)]
#[derive(Clone)]
pub(crate) struct PyContact {
    pub(crate) inner: Contact,
}

impl PyContact {
    fn make(
        position: Vec<Real>,
        normal: Vec<Real>,
        model: ContactModel,
        min_normal_force: Real,
        max_normal_force: Option<Real>,
    ) -> PyResult<PyContact> {
        let p = vec3(&position, "position")?;
        let n = vec3(&normal, "normal")?;
        let c = Contact::new(p, n, model)
            .and_then(|c| c.with_normal_force_bounds(min_normal_force, max_normal_force))
            .map_err(|e| input_error(&e))?;
        Ok(PyContact { inner: c })
    }
}

#[pymethods]
impl PyContact {
    /// A point contact with Coulomb friction `mu` (≥ 0).
    #[staticmethod]
    #[pyo3(signature = (position, normal, mu, min_normal_force = 0.0, max_normal_force = None))]
    fn point(
        #[pyo3(from_py_with = position_arg)] position: Vec<Real>,
        #[pyo3(from_py_with = normal_arg)] normal: Vec<Real>,
        #[pyo3(from_py_with = super::convert::mu_arg)] mu: Real,
        #[pyo3(from_py_with = super::convert::min_normal_force_arg)] min_normal_force: Real,
        #[pyo3(from_py_with = super::convert::max_normal_force_arg)] max_normal_force: Option<Real>,
    ) -> PyResult<PyContact> {
        let model = ContactModel::Point { friction: mu };
        PyContact::make(position, normal, model, min_normal_force, max_normal_force)
    }

    /// A soft finger: Coulomb `mu` and torsional `gamma` (m; the largest
    /// torsion is `gamma · n`), elliptic cone.
    #[staticmethod]
    #[pyo3(signature = (position, normal, mu, gamma, min_normal_force = 0.0, max_normal_force = None))]
    fn soft(
        #[pyo3(from_py_with = position_arg)] position: Vec<Real>,
        #[pyo3(from_py_with = normal_arg)] normal: Vec<Real>,
        #[pyo3(from_py_with = super::convert::mu_arg)] mu: Real,
        #[pyo3(from_py_with = super::convert::gamma_arg)] gamma: Real,
        #[pyo3(from_py_with = super::convert::min_normal_force_arg)] min_normal_force: Real,
        #[pyo3(from_py_with = super::convert::max_normal_force_arg)] max_normal_force: Option<Real>,
    ) -> PyResult<PyContact> {
        let model = ContactModel::Soft {
            friction: mu,
            torsional_friction: gamma,
        };
        PyContact::make(position, normal, model, min_normal_force, max_normal_force)
    }

    /// A frictionless contact (normal force only).
    #[staticmethod]
    #[pyo3(signature = (position, normal, min_normal_force = 0.0, max_normal_force = None))]
    fn frictionless(
        #[pyo3(from_py_with = position_arg)] position: Vec<Real>,
        #[pyo3(from_py_with = normal_arg)] normal: Vec<Real>,
        #[pyo3(from_py_with = super::convert::min_normal_force_arg)] min_normal_force: Real,
        #[pyo3(from_py_with = super::convert::max_normal_force_arg)] max_normal_force: Option<Real>,
    ) -> PyResult<PyContact> {
        let model = ContactModel::Frictionless;
        PyContact::make(position, normal, model, min_normal_force, max_normal_force)
    }

    /// The contact point (m).
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        self.inner.position.as_slice().to_vec().into_pyarray(py)
    }

    /// The unit inward normal.
    #[getter]
    fn normal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        self.inner.normal.as_slice().to_vec().into_pyarray(py)
    }

    /// `frictionless`, `point` or `soft`.
    #[getter]
    fn model(&self) -> &'static str {
        self.inner.model.name()
    }

    /// μ (0 for a frictionless contact).
    #[getter]
    fn mu(&self) -> Real {
        self.inner.model.friction()
    }

    /// γ (m; 0 unless soft).
    #[getter]
    fn gamma(&self) -> Real {
        self.inner.model.torsional_friction()
    }

    /// The least normal force (N).
    #[getter]
    fn min_normal_force(&self) -> Real {
        self.inner.min_normal_force
    }

    /// The largest normal force (N), None if unbounded.
    #[getter]
    fn max_normal_force(&self) -> Option<Real> {
        self.inner.max_normal_force
    }

    /// Pickling (Ray, multiprocessing): the constructor of its model and
    /// its arguments, validated again on loading.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, pyo3::types::PyTuple>)> {
        let py = slf.py();
        let c = slf.get().inner;
        let ctor = py.get_type::<PyContact>().getattr(c.model.name())?;
        let p = c.position.as_slice().to_vec();
        let n = c.normal.as_slice().to_vec();
        let (lo, hi) = (c.min_normal_force, c.max_normal_force);
        let args = match c.model {
            ContactModel::Frictionless => (p, n, lo, hi).into_pyobject(py)?,
            ContactModel::Point { friction } => (p, n, friction, lo, hi).into_pyobject(py)?,
            ContactModel::Soft {
                friction,
                torsional_friction,
            } => (p, n, friction, torsional_friction, lo, hi).into_pyobject(py)?,
        };
        Ok((ctor, args))
    }

    /// The constructor call that makes this contact again (every
    /// coefficient and bound in it; floats as Python's `repr` writes them,
    /// so that they read back exactly).
    fn __repr__(&self) -> String {
        let c = &self.inner;
        let v = |x: crate::math::Vector3| format!("[{:?}, {:?}, {:?}]", x.x, x.y, x.z);
        let coefficients = match c.model {
            ContactModel::Frictionless => String::new(),
            ContactModel::Point { friction } => format!(", mu={friction:?}"),
            ContactModel::Soft {
                friction,
                torsional_friction,
            } => format!(", mu={friction:?}, gamma={torsional_friction:?}"),
        };
        let max = c
            .max_normal_force
            .map_or(String::new(), |m| format!(", max_normal_force={m:?}"));
        format!(
            "Contact.{}(position={}, normal={}{coefficients}, min_normal_force={:?}{max})",
            c.model.name(),
            v(c.position),
            v(c.normal.into_inner()),
            c.min_normal_force,
        )
    }
}

/// An agent (finger, arm): the contacts it owns (indices into the grasp, in
/// the Jacobian's order) and its limits. `contact_jacobian` is `3k × m`
/// (rows `3j..3j+2`: the velocity of its `j`-th contact point per unit
/// joint velocity, object frame); `max_joint_torque` (N·m, or N for a
/// prismatic joint) bounds `|Jᵀ f_a + joint_torque_bias|`, with `f_a` the
/// forces (N) its contacts apply to the object, stacked in its order.
#[pyclass(name = "Agent", module = "screwgrasp", frozen)]
#[derive(Clone)]
pub(crate) struct PyAgent {
    inner: Agent,
}

#[pymethods]
impl PyAgent {
    #[new]
    #[pyo3(signature = (name, contacts, max_total_normal_force = None, contact_jacobian = None, max_joint_torque = None, joint_torque_bias = None))]
    fn new(
        name: String,
        #[pyo3(from_py_with = contacts_arg)] contacts: Vec<usize>,
        #[pyo3(from_py_with = super::convert::max_total_normal_force_arg)]
        max_total_normal_force: Option<Real>,
        contact_jacobian: Option<Bound<'_, PyAny>>,
        #[pyo3(from_py_with = super::convert::max_joint_torque_arg)] max_joint_torque: Option<
            Vec<Real>,
        >,
        #[pyo3(from_py_with = super::convert::joint_torque_bias_arg)] joint_torque_bias: Option<
            Vec<Real>,
        >,
    ) -> PyResult<PyAgent> {
        let mut agent = Agent::new(name, contacts);
        agent.max_total_normal_force = max_total_normal_force;
        match contact_jacobian {
            // Any numeric dtype (int64 and float32 arrays were a TypeError).
            Some(j) => {
                let rows = matrix(&j, "contact_jacobian")?;
                let mut model = JointModel::new(&rows).map_err(|e| input_error(&e))?;
                if let Some(b) = joint_torque_bias {
                    model = model.with_bias(b);
                }
                if let Some(m) = max_joint_torque {
                    model = model.with_max_torque(m);
                }
                agent.joints = Some(model);
            }
            None if max_joint_torque.is_some() || joint_torque_bias.is_some() => {
                let field = if max_joint_torque.is_some() {
                    "max_joint_torque"
                } else {
                    "joint_torque_bias"
                };
                return Err(input_error(&InputError::new(
                    field,
                    InputErrorKind::Needs {
                        other: "contact_jacobian",
                    },
                )));
            }
            None => {}
        }
        Ok(PyAgent { inner: agent })
    }

    /// Its name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// Its contacts' indices into the grasp, in the Jacobian's order.
    #[getter]
    fn contacts(&self) -> Vec<usize> {
        self.inner.contacts.clone()
    }

    /// `Σ n_i ≤` this (N), None if unbounded.
    #[getter]
    fn max_total_normal_force(&self) -> Option<Real> {
        self.inner.max_total_normal_force
    }

    /// `J` (`3k × m`), None without a joint model.
    #[getter]
    fn contact_jacobian<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<Real>>> {
        self.inner.joints.as_ref().map(|j| {
            let m = &j.jacobian;
            Array2::from_shape_fn((m.nrows(), m.ncols()), |(r, c)| m[(r, c)]).into_pyarray(py)
        })
    }

    /// The joints' effort limits (N·m or N), None if unbounded or without
    /// a joint model.
    #[getter]
    fn max_joint_torque(&self) -> Option<Vec<Real>> {
        self.inner
            .joints
            .as_ref()
            .and_then(|j| j.max_torque.clone())
    }

    /// The joints' bias efforts (N·m or N), None without a joint model.
    #[getter]
    fn joint_torque_bias(&self) -> Option<Vec<Real>> {
        self.inner.joints.as_ref().map(|j| j.bias.clone())
    }

    /// Pickling: the constructor and its arguments, validated again on
    /// loading.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, pyo3::types::PyTuple>)> {
        let py = slf.py();
        let a = slf.get();
        let args = (
            a.name(),
            a.contacts(),
            a.max_total_normal_force(),
            a.contact_jacobian(py),
            a.max_joint_torque(),
            a.joint_torque_bias(),
        )
            .into_pyobject(py)?;
        Ok((py.get_type::<PyAgent>().into_any(), args))
    }
}

/// A validated grasp: contacts, and optionally agents. Errors name
/// `contacts[i].field` or `agents[a].field`.
#[pyclass(name = "Grasp", module = "screwgrasp", frozen)]
#[derive(Clone)]
pub(crate) struct PyGrasp {
    pub(crate) inner: Grasp,
}

#[pymethods]
impl PyGrasp {
    #[new]
    #[pyo3(signature = (contacts, agents = None))]
    fn new(
        contacts: Vec<PyRef<'_, PyContact>>,
        agents: Option<Vec<PyRef<'_, PyAgent>>>,
    ) -> PyResult<PyGrasp> {
        let grasp =
            Grasp::new(contacts.iter().map(|c| c.inner).collect()).map_err(|e| input_error(&e))?;
        let grasp = match agents {
            Some(a) if !a.is_empty() => grasp
                .with_agents(a.iter().map(|a| a.inner.clone()).collect())
                .map_err(|e| input_error(&e))?,
            _ => grasp,
        };
        Ok(PyGrasp { inner: grasp })
    }

    /// The contacts, in order.
    #[getter]
    fn contacts(&self) -> Vec<PyContact> {
        self.inner
            .contacts()
            .iter()
            .map(|c| PyContact { inner: *c })
            .collect()
    }

    /// The agents' names, in order.
    #[getter]
    fn agent_names(&self) -> Vec<String> {
        self.inner.agents().iter().map(|a| a.name.clone()).collect()
    }

    /// The agents, in order.
    #[getter]
    fn agents(&self) -> Vec<PyAgent> {
        self.inner
            .agents()
            .iter()
            .map(|a| PyAgent { inner: a.clone() })
            .collect()
    }

    /// Pickling: the contacts and agents, validated again on loading.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, pyo3::types::PyTuple>)> {
        let py = slf.py();
        let g = slf.get();
        let args = (g.contacts(), g.agents()).into_pyobject(py)?;
        Ok((py.get_type::<PyGrasp>().into_any(), args))
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Grasp({} contacts, {} agents)",
            self.inner.len(),
            self.inner.agents().len()
        )
    }
}

/// A numpy vector.
type Vector<'py> = Bound<'py, PyArray1<Real>>;

/// A `k × 3` array of vectors.
fn rows3<'py>(py: Python<'py>, v: impl Iterator<Item = [Real; 3]>) -> Bound<'py, PyArray2<Real>> {
    let flat: Vec<Real> = v.flat_map(|r| r.into_iter()).collect();
    let k = flat.len() / 3;
    Array2::from_shape_vec((k, 3), flat)
        .unwrap_or_else(|_| Array2::zeros((0, 3)))
        .into_pyarray(py)
}

/// What `allocate` found: the status, the forces as numpy arrays (object
/// frame, N, N·m; empty unless optimal), the certificate of an infeasible
/// problem, per-agent results, and what the solve cost.
#[pyclass(name = "Allocation", module = "screwgrasp", frozen)]
pub(crate) struct PyAllocation {
    inner: Allocation,
    agent_names: Vec<String>,
}

impl PyAllocation {
    pub(crate) fn new(inner: Allocation, grasp: &Grasp) -> PyAllocation {
        PyAllocation {
            inner,
            agent_names: grasp.agents().iter().map(|a| a.name.clone()).collect(),
        }
    }
}

#[pymethods]
impl PyAllocation {
    /// `optimal`, `infeasible` or `solver_failure`.
    #[getter]
    fn status(&self) -> &'static str {
        self.inner.status.name()
    }

    /// The objective's name.
    #[getter]
    fn objective(&self) -> &'static str {
        self.inner.objective.name()
    }

    /// The objective at the optimum (N, or N² for `min_force_norm`); None
    /// unless optimal.
    #[getter]
    fn objective_value(&self) -> Option<Real> {
        self.inner.objective_value()
    }

    /// The largest component of `Σ w_i + w_ext` (N, N·m); None unless optimal.
    #[getter]
    fn residual(&self) -> Option<Real> {
        self.inner.optimum().map(|o| o.residual)
    }

    /// `f_i = n_i ν_i + t_i` (N, object frame), `k × 3`: the force each
    /// finger applies to the object.
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<Real>> {
        rows3(py, self.inner.contacts().iter().map(|c| c.force.into()))
    }

    /// `n_i` (N), each contact's normal force, pushing along its inward
    /// normal.
    #[getter]
    fn normal_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        self.inner.normal_forces().into_pyarray(py)
    }

    /// `t_i` (N, object frame), `k × 3`: each contact's tangential force,
    /// perpendicular to its normal.
    #[getter]
    fn tangential_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<Real>> {
        rows3(
            py,
            self.inner
                .contacts()
                .iter()
                .map(|c| c.tangential_force.into()),
        )
    }

    /// `τ_i` (N·m) about the inward normal.
    #[getter]
    fn torsions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        let v: Vec<Real> = self.inner.contacts().iter().map(|c| c.torsion).collect();
        Array1::from(v).into_pyarray(py)
    }

    /// The fraction of each contact's friction limit in use, 0 to 1, the
    /// limit reduced by the friction margin: `‖t‖ / ((1 − s) μ n)` for a
    /// point contact, the elliptic ratio for a soft finger, 0 for a
    /// frictionless contact or one that carries no load.
    #[getter]
    fn friction_usage<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        let v: Vec<Real> = self
            .inner
            .contacts()
            .iter()
            .map(|c| c.friction_usage)
            .collect();
        Array1::from(v).into_pyarray(py)
    }

    /// The verified certificate of an infeasible problem as `(angular,
    /// linear)`: ω (rad/s) and v (m/s) of the body point at the object
    /// frame's origin, else None. Moving the object so, the load would put
    /// in positive power that no admissible contact force can take out. A
    /// proof, not a predicted motion; normalised so that `|v(c)|² + |ω L|²
    /// = 1` at the contacts' centroid `c` with the problem's length scale
    /// `L` (any positive multiple proves as much).
    #[getter]
    fn escape_twist<'py>(&self, py: Python<'py>) -> Option<(Vector<'py>, Vector<'py>)> {
        self.inner.certificate().map(|c| {
            (
                c.twist.angular.as_slice().to_vec().into_pyarray(py),
                c.twist.linear.as_slice().to_vec().into_pyarray(py),
            )
        })
    }

    /// The certificate's agent terms, per agent: `{"name",
    /// "joint_velocities", "total_normal_multiplier"}`, and the limits it
    /// leans on (`blocking`: `[(agent name, limit)]`); None unless
    /// infeasible.
    #[getter]
    fn certificate<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(c) = self.inner.certificate() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        let agents = pyo3::types::PyList::empty(py);
        for (k, name) in self.agent_names.iter().enumerate() {
            let a = PyDict::new(py);
            let m = c.agents.get(k);
            a.set_item("name", name)?;
            a.set_item(
                "joint_velocities",
                m.and_then(|m| m.joint_velocities.clone()),
            )?;
            a.set_item(
                "total_normal_multiplier",
                m.and_then(|m| m.total_normal_multiplier),
            )?;
            agents.append(a)?;
        }
        d.set_item("agents", agents)?;
        let blocking: Vec<(String, String)> = c
            .blocking
            .iter()
            .map(|(a, l)| (self.agent_names[*a].clone(), l.name()))
            .collect();
        d.set_item("blocking", blocking)?;
        Ok(Some(d))
    }

    /// Per agent at the optimum: `{"name", "total_normal_force",
    /// "joint_torques", "joint_torque_usage", "active_limits"}`; empty
    /// unless optimal.
    #[getter]
    fn agents<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let Some(o) = self.inner.optimum() else {
            return Ok(Vec::new());
        };
        o.agents
            .iter()
            .zip(&self.agent_names)
            .map(|(f, name)| {
                let d = PyDict::new(py);
                d.set_item("name", name)?;
                d.set_item("total_normal_force", f.total_normal_force)?;
                d.set_item("joint_torques", f.joint_torques.clone())?;
                d.set_item("joint_torque_usage", f.joint_torque_usage)?;
                let active: Vec<String> = f.active_limits.iter().map(|l| l.name()).collect();
                d.set_item("active_limits", active)?;
                Ok(d)
            })
            .collect()
    }

    /// `{"path", "fallback", "engine", "iterations", "attempts",
    /// "solve_time_s", "trouble"}`.
    #[getter]
    fn solver<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.inner.solver;
        let d = PyDict::new(py);
        d.set_item("path", s.path.name())?;
        d.set_item("fallback", s.path.fallback().map(|f| f.code()))?;
        d.set_item("engine", s.engine.name())?;
        d.set_item("iterations", s.iterations)?;
        d.set_item("attempts", s.attempts)?;
        d.set_item("solve_time_s", s.solve_time.as_secs_f64())?;
        d.set_item("trouble", self.inner.trouble().map(|t| t.to_string()))?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        match &self.inner.status {
            Status::Optimal(o) => format!(
                "Allocation(optimal, {} = {})",
                self.inner.objective.name(),
                o.objective_value
            ),
            s => format!("Allocation({s})"),
        }
    }
}

/// Allocates contact forces that hold the object against `wrench` (six
/// numbers: the force the world applies, N, and its torque about the
/// origin, N·m), minimising `objective` with friction reduced by
/// `friction_margin`. Returns an `Allocation` (its `status` says how it
/// ended); raises `InputError` only when it cannot start.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(name = "allocate", signature = (grasp, wrench, objective = "min_normal_sum", friction_margin = 0.0, path = "auto", engine = "auto", max_iterations = None))]
fn py_allocate(
    py: Python<'_>,
    grasp: &PyGrasp,
    #[pyo3(from_py_with = wrench_arg)] wrench: Vec<Real>,
    objective: &str,
    #[pyo3(from_py_with = super::convert::friction_margin_arg)] friction_margin: Real,
    path: &str,
    engine: &str,
    #[pyo3(from_py_with = max_iterations_arg)] max_iterations: Option<u32>,
) -> PyResult<PyAllocation> {
    let w = super::convert::wrench(&wrench, "external_wrench")?;
    let t = task(objective, friction_margin)?;
    let s = settings(path, engine, max_iterations)?;
    let g = &grasp.inner;
    let a = py
        .detach(|| allocate(g, &w, &t, &s))
        .map_err(|e| allocate_error(&e, ""))?;
    Ok(PyAllocation::new(a, g))
}

/// A control loop's allocator for one grasp: kept solvers and warm starts
/// across calls of `solve(wrench)`.
///
/// Threads may share one: their solves take turns (each waits, with the
/// GIL released, for the one before it), since a warm start is one state.
#[pyclass(name = "ReusableAllocator", module = "screwgrasp", frozen)]
pub(crate) struct PyReusable {
    inner: std::sync::Mutex<ReusableAllocator>,
}

#[pymethods]
impl PyReusable {
    #[new]
    #[pyo3(signature = (grasp, objective = "min_normal_sum", friction_margin = 0.0, path = "auto", engine = "auto", max_iterations = None))]
    fn new(
        grasp: &PyGrasp,
        objective: &str,
        #[pyo3(from_py_with = super::convert::friction_margin_arg)] friction_margin: Real,
        path: &str,
        engine: &str,
        #[pyo3(from_py_with = max_iterations_arg)] max_iterations: Option<u32>,
    ) -> PyResult<PyReusable> {
        let t = task(objective, friction_margin)?;
        let s = settings(path, engine, max_iterations)?;
        let inner = ReusableAllocator::new(grasp.inner.clone(), t, s)
            .map_err(|e| allocate_error(&e, ""))?;
        Ok(PyReusable {
            inner: std::sync::Mutex::new(inner),
        })
    }

    /// Allocates against `wrench` (six numbers, as `allocate`).
    fn solve(
        &self,
        py: Python<'_>,
        #[pyo3(from_py_with = wrench_arg)] wrench: Vec<Real>,
    ) -> PyResult<PyAllocation> {
        let w = super::convert::wrench(&wrench, "external_wrench")?;
        // The lock is poisoned only by a panic inside a solve (a bug): its
        // warm start may be half-updated, so it is not used again. The
        // answer is paired with the grasp it was solved for, under the lock.
        let Some(a) = py.detach(|| {
            self.inner.lock().ok().map(|mut a| {
                a.solve(&w)
                    .map(|answer| PyAllocation::new(answer, a.grasp()))
            })
        }) else {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(
                "an earlier solve of this ReusableAllocator panicked; make a new one",
            ));
        };
        a.map_err(|e| allocate_error(&e, ""))
    }

    /// Replaces the grasp (contacts moved, μ or bounds changed, contacts
    /// added or gone): True when a kept clarabel solver takes the new
    /// grasp's program as it is (the same structure, only values changed),
    /// False when there is none to keep (our interior-point method keeps
    /// only its warm start) or it is rebuilt at the next solve. The warm
    /// start is kept either way (a program of another structure ignores
    /// it). A grasp the allocator cannot take raises and leaves it as it
    /// was.
    fn update_grasp(&self, py: Python<'_>, grasp: &PyGrasp) -> PyResult<bool> {
        let g = grasp.inner.clone();
        let Some(kept) = py.detach(|| self.inner.lock().ok().map(|mut a| a.update_grasp(g))) else {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(
                "an earlier solve of this ReusableAllocator panicked; make a new one",
            ));
        };
        kept.map_err(|e| allocate_error(&e, ""))
    }
}

/// Checks contact forces from anywhere (MuJoCo's, another solver's) as
/// every answer of `allocate` is checked: `forces` is `k × 3` (N, object
/// frame, applied by each finger to the object), `torsions` `k` numbers
/// (N·m about each inward normal; default none), `wrench` the world's
/// (force N ; torque N·m about the origin). Returns a dict: `passes` (every
/// relative violation at most `tolerance`, by default the allocator's own
/// 1e-9; a simulator's forces may balance only to 1e-6),
/// `balance_to_rounding` (the forces dwarf the load, so their balance is
/// judged only to their rounding), `residual` (the
/// largest component of `Σ w_i + w_ext`, N or N·m), the relative
/// `equilibrium`, `cone` (cone, bound and tangency) and `agents`
/// violations, and the `force_scale` (N: the load's `load_scale`, or the
/// largest contact force if larger) and `length_scale` (m) they are
/// relative to.
#[pyfunction]
#[pyo3(name = "check_forces", signature = (grasp, wrench, forces, torsions = None, friction_margin = 0.0, tolerance = crate::allocate::EQUILIBRIUM_TOL))]
#[allow(clippy::too_many_arguments)]
fn py_check_forces<'py>(
    py: Python<'py>,
    grasp: &PyGrasp,
    #[pyo3(from_py_with = wrench_arg)] wrench: Vec<Real>,
    forces: Bound<'py, PyAny>,
    torsions: Option<Bound<'py, PyAny>>,
    #[pyo3(from_py_with = super::convert::friction_margin_arg)] friction_margin: Real,
    #[pyo3(from_py_with = super::convert::tolerance_arg)] tolerance: Real,
) -> PyResult<Bound<'py, PyAny>> {
    crate::error::check_nonnegative("tolerance", tolerance).map_err(|e| input_error(&e))?;
    let g = &grasp.inner;
    let w = super::convert::wrench(&wrench, "external_wrench")?;
    task("min_normal_sum", friction_margin)?;
    let k = g.len();
    let rows = matrix(&forces, "forces")?;
    let torsions = match &torsions {
        Some(t) => super::convert::floats(t, "torsions")?,
        None => vec![0.0; k],
    };
    let wrong = |field: &str, expected: usize, found: usize| {
        input_error(&InputError::new(
            field,
            InputErrorKind::WrongLength { expected, found },
        ))
    };
    if rows.len() != k {
        return Err(wrong("forces", k, rows.len()));
    }
    if torsions.len() != k {
        return Err(wrong("torsions", k, torsions.len()));
    }
    let mut contact_forces = Vec::with_capacity(k);
    for (i, (row, (c, &tau))) in rows
        .iter()
        .zip(g.contacts().iter().zip(&torsions))
        .enumerate()
    {
        let field = format!("forces[{i}]");
        let f = vec3(row, &field)?;
        // Finite and at most 1e100 is all a force needs to be (a
        // simulator's 1e-120 is one; past 1e154 a norm overflows).
        let finite = |field: String, x: Real| {
            crate::error::check_measured(&field, x).map_err(|e| input_error(&e))
        };
        for k in 0..3 {
            finite(format!("{field}[{k}]"), f[k])?;
        }
        finite(format!("torsions[{i}]"), tau)?;
        contact_forces.push(ContactForce::at(c, f, tau, friction_margin));
    }
    let check = check_forces(g, &w, friction_margin, &contact_forces);
    to_py(py, &CheckOut::of(&check, tolerance))
}

/// Force closure: `(is_force_closure, margin)` (the internal-force margin,
/// None when not closed).
#[pyfunction]
#[pyo3(name = "force_closure")]
fn py_force_closure(grasp: &PyGrasp) -> (bool, Option<Real>) {
    let fc = force_closure(&grasp.inner, &Settings::default());
    (fc.is_force_closure, fc.margin)
}

/// The least μ (every point and soft contact) for force closure; None if
/// none up to 1e4.
#[pyfunction]
#[pyo3(name = "min_friction_for_closure")]
fn py_min_friction(grasp: &PyGrasp) -> Option<Real> {
    min_friction_for_closure(&grasp.inner, &Settings::default())
}

/// The normalised grasp matrix (`6 × columns`, torques about the contacts'
/// centroid over the length scale), its singular values (largest first) and
/// numerical rank.
#[pyfunction]
#[pyo3(name = "grasp_matrix")]
fn py_grasp_matrix<'py>(
    py: Python<'py>,
    grasp: &PyGrasp,
) -> (
    Bound<'py, PyArray2<Real>>,
    Bound<'py, PyArray1<Real>>,
    usize,
) {
    let gm = grasp_matrix(&grasp.inner);
    let (r, c) = (gm.matrix.nrows(), gm.matrix.ncols());
    let m = Array2::from_shape_fn((r, c), |(i, j)| gm.matrix[(i, j)]);
    (
        m.into_pyarray(py),
        gm.singular_values.clone().into_pyarray(py),
        gm.rank,
    )
}

/// A format-1 problem: grasp, load, objective, friction margin, object.
#[pyclass(name = "Problem", module = "screwgrasp", frozen)]
pub(crate) struct PyProblem {
    pub(crate) inner: Problem,
}

#[pymethods]
impl PyProblem {
    /// Reads a problem from JSON text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<PyProblem> {
        Problem::from_json(text)
            .map(|inner| PyProblem { inner })
            .map_err(|e| problem_error(&e))
    }

    /// Reads a problem file.
    #[staticmethod]
    fn from_file(path: std::path::PathBuf) -> PyResult<PyProblem> {
        Problem::from_file(&path)
            .map(|inner| PyProblem { inner })
            .map_err(|e| problem_error(&e.error))
    }

    /// A problem from its JSON object (a dict).
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<PyProblem> {
        PyProblem::from_json(&py_to_json(d)?.to_string())
    }

    /// The problem as format-1 JSON text.
    fn to_json(&self) -> String {
        self.inner.to_json().to_string()
    }

    /// Pickling: its format-1 JSON text, read again on loading.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let py = slf.py();
        let from_json = py.get_type::<PyProblem>().getattr("from_json")?;
        Ok((from_json, (slf.get().to_json(),)))
    }

    /// The problem as its JSON object (a dict).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.inner.to_json().to_string())
    }

    /// Its name, if any.
    #[getter]
    fn name(&self) -> Option<String> {
        self.inner.name.clone()
    }

    /// The grasp.
    #[getter]
    fn grasp(&self) -> PyGrasp {
        PyGrasp {
            inner: self.inner.grasp.clone(),
        }
    }

    /// The external wrench, six numbers (N; N·m about the origin).
    #[getter]
    fn wrench<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        self.inner
            .external
            .to_vector6()
            .as_slice()
            .to_vec()
            .into_pyarray(py)
    }

    /// The objective's name.
    #[getter]
    fn objective(&self) -> &'static str {
        self.inner.task.objective.name()
    }

    /// The friction margin.
    #[getter]
    fn friction_margin(&self) -> Real {
        self.inner.task.friction_margin
    }
}

/// The solution object of the format (a dict, as `screwgrasp solve --json`
/// prints it) for `problem`, allocated with `path` and `engine`: with a
/// `disturbance`, the worst case over its loads (`worst_case`).
/// `objective` and `friction_margin` override the problem's (as `solve
/// --objective` and `--friction-margin` do); `max_iterations` bounds each
/// solver run.
#[pyfunction]
#[pyo3(signature = (problem, path = "auto", engine = "auto", objective = None, friction_margin = None, max_iterations = None))]
fn solve<'py>(
    py: Python<'py>,
    problem: &PyProblem,
    path: &str,
    engine: &str,
    objective: Option<&str>,
    #[pyo3(from_py_with = super::convert::optional_friction_margin_arg)] friction_margin: Option<
        Real,
    >,
    #[pyo3(from_py_with = max_iterations_arg)] max_iterations: Option<u32>,
) -> PyResult<Bound<'py, PyAny>> {
    let s = settings(path, engine, max_iterations)?;
    let p = &problem.inner;
    let t = task(
        objective.unwrap_or(p.task.objective.name()),
        friction_margin.unwrap_or(p.task.friction_margin),
    )?;
    let answer = py
        .detach(|| p.answer(&t, &s))
        .map_err(|e| allocate_error(&e, ""))?;
    // The problem as solved: the analytic section takes its margin.
    let solved = Problem {
        task: t,
        ..p.clone()
    };
    to_py(py, &SolutionOut::of(&solved, &answer))
}

// The signatures show `linf_points = 1000`, the metrics' default, as a
// literal (an expression showed as `...`).
const _: () = assert!(crate::metrics::MAX_HULL_POINTS == 1000);

/// The analysis of `screwgrasp analyze --json` (a dict), its `metrics`
/// with `cone_edges` generators per cone and torques over `torque_scale`
/// (m; default the contacts' spread).
#[pyfunction]
#[pyo3(signature = (problem, cone_edges = 8, torque_scale = None, linf_points = 1000))]
fn analyze<'py>(
    py: Python<'py>,
    problem: &PyProblem,
    #[pyo3(from_py_with = cone_edges_arg)] cone_edges: usize,
    #[pyo3(from_py_with = super::convert::torque_scale_arg)] torque_scale: Option<Real>,
    #[pyo3(from_py_with = linf_points_arg)] linf_points: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let p = &problem.inner;
    let metrics = crate::metrics::MetricsSettings {
        cone_edges,
        torque_scale,
        linf_points,
        ..Default::default()
    };
    let out = py
        .detach(|| AnalysisOut::new(p, &metrics))
        .map_err(|e| super::convert::metrics_error(&e))?;
    to_py(py, &out)
}

/// The third-contact location of `screwgrasp locate --json` (a dict);
/// raises `InputError` without an `object` or with fewer than two contacts.
/// Candidates are allocated (given a load) with `path` and `engine`.
#[pyfunction]
#[pyo3(signature = (problem, path = "auto", engine = "auto"))]
fn locate<'py>(
    py: Python<'py>,
    problem: &PyProblem,
    path: &str,
    engine: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let s = settings(path, engine, None)?;
    let out = LocateOut::new(&problem.inner, &s).map_err(|e| allocate_error(&e, ""))?;
    to_py(py, &out)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyContact>()?;
    m.add_class::<PyAgent>()?;
    m.add_class::<PyGrasp>()?;
    m.add_class::<PyAllocation>()?;
    m.add_class::<PyReusable>()?;
    m.add_class::<PyProblem>()?;
    m.add_function(wrap_pyfunction!(py_allocate, m)?)?;
    m.add_function(wrap_pyfunction!(py_check_forces, m)?)?;
    m.add_function(wrap_pyfunction!(py_force_closure, m)?)?;
    m.add_function(wrap_pyfunction!(py_min_friction, m)?)?;
    m.add_function(wrap_pyfunction!(py_grasp_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(locate, m)?)?;
    Ok(())
}
