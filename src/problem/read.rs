//! Reading problem files: JSON text → a validated [`Problem`].
//!
//! The text is parsed into a JSON value first (serde_json, with the path of
//! a syntax error or an overflowing number), then walked field by field:
//! every fault is an [`InputError`] with its JSON path and a typed kind,
//! and the walk goes on past a fault, so that one reading reports every
//! error of a file. Decisions where the format is silent:
//!
//! - `friction` on a frictionless contact, and `torsional_friction` on a
//!   point or frictionless one, are errors (a coefficient that would be
//!   ignored is most likely a model name mistyped or forgotten).
//! - An object's `rotation` is a 3×3 matrix, given as three rows
//!   (`[[..],[..],[..]]`) or as nine numbers in row-major order; it must be
//!   a proper rotation to within 1e-6 and is re-orthonormalised.
//! - `format` must be the integer 1 (or absent); a later version is refused
//!   with a message that says so, and nothing else is checked.
//! - A file larger than [`MAX_FILE_BYTES`] is refused before it is read, and
//!   JSON nested deeper than 128 levels is a syntax error (serde_json's
//!   recursion limit), so no input exhausts memory or the stack.

use std::io::Read;
use std::path::Path as FsPath;

use serde_json::{Map, Value};

use super::types::{FORMAT_VERSION, FileError, MAX_FILE_BYTES, Problem, ProblemError};
use crate::agent::{Agent, JointModel, agent_problems};
use crate::allocate::{Disturbance, Objective, Task};
use crate::contact::{Contact, ContactModel, unit_normal};
use crate::error::{InputError, InputErrorKind, RotationFault, join_path};
use crate::grasp::Grasp;
use crate::math::{Matrix3, Real, Rotation3, UnitVector3, Vector3};
use crate::shape::{Shape, proper_rotation};
use crate::spatial::Wrench;

/// The fields of a problem.
const PROBLEM_FIELDS: &[&str] = &[
    "format",
    "name",
    "contacts",
    "external_wrench",
    "objective",
    "friction_margin",
    "object",
    "agents",
    "disturbance",
];
const DISTURBANCE_FIELDS: &[&str] = &["force_half_widths", "torque_half_widths", "wrenches"];
const AGENT_FIELDS: &[&str] = &[
    "name",
    "contacts",
    "max_total_normal_force",
    "contact_jacobian",
    "max_joint_torque",
    "joint_torque_bias",
];
const CONTACT_FIELDS: &[&str] = &[
    "position",
    "normal",
    "model",
    "friction",
    "torsional_friction",
    "min_normal_force",
    "max_normal_force",
];
const WRENCH_FIELDS: &[&str] = &["force", "torque"];
const MODELS: &[&str] = &["frictionless", "point", "soft"];
const SHAPES: &[&str] = &["sphere", "ellipsoid", "box", "cylinder"];

/// The JSON type of a value, in words.
pub(crate) fn json_type(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// A walk over a JSON document that collects every error it meets.
#[derive(Default)]
pub(crate) struct Walk {
    pub errors: Vec<InputError>,
}

impl Walk {
    /// Records that `v` at `path` is not `expected`; `None`.
    pub(crate) fn wrong_type<T>(
        &mut self,
        v: &Value,
        path: &str,
        expected: &'static str,
    ) -> Option<T> {
        self.fail(
            path,
            InputErrorKind::WrongType {
                expected,
                found: json_type(v),
            },
        )
    }

    /// Records an error; `None`, so that a reader can end with `?`.
    pub(crate) fn fail<T>(&mut self, path: &str, kind: InputErrorKind) -> Option<T> {
        self.errors.push(InputError::new(path, kind));
        None
    }

    /// Records an [`InputError`] from a constructor, under `prefix`.
    pub(crate) fn take<T>(&mut self, prefix: &str, r: Result<T, InputError>) -> Option<T> {
        match r {
            Ok(v) => Some(v),
            Err(e) => {
                self.errors.push(e.within(prefix));
                None
            }
        }
    }

    /// `v` as an object with only `allowed` fields (unknown ones are errors).
    pub(crate) fn object<'a>(
        &mut self,
        v: &'a Value,
        path: &str,
        expected: &'static str,
        allowed: &'static [&'static str],
    ) -> Option<&'a Map<String, Value>> {
        let Value::Object(map) = v else {
            return self.wrong_type(v, path, expected);
        };
        for key in map.keys() {
            if !allowed.contains(&key.as_str()) {
                self.errors.push(InputError::new(
                    join_path(path, key),
                    InputErrorKind::UnknownField { allowed },
                ));
            }
        }
        Some(map)
    }

    /// A required field's value, or an error that it is missing.
    pub(crate) fn required<'a>(
        &mut self,
        value: Option<&'a Value>,
        path: &str,
    ) -> Option<&'a Value> {
        match value {
            Some(v) => Some(v),
            None => self.fail(path, InputErrorKind::Missing),
        }
    }

    /// A required three-vector.
    pub(crate) fn required_vec3(&mut self, value: Option<&Value>, path: &str) -> Option<Vector3> {
        self.required(value, path).and_then(|v| self.vec3(v, path))
    }

    /// A number.
    pub(crate) fn number(&mut self, v: &Value, path: &str) -> Option<Real> {
        match v.as_f64() {
            Some(x) => Some(x),
            None => self.wrong_type(v, path, "a number"),
        }
    }

    /// An optional number: `Some(None)` when absent, `None` on an error.
    pub(crate) fn opt_number(&mut self, value: Option<&Value>, path: &str) -> Option<Option<Real>> {
        match value {
            None => Some(None),
            Some(v) => self.number(v, path).map(Some),
        }
    }

    /// An array of exactly `n` numbers.
    pub(crate) fn numbers(&mut self, v: &Value, path: &str, n: usize) -> Option<Vec<Real>> {
        let Value::Array(items) = v else {
            return self.wrong_type(v, path, "an array of numbers");
        };
        if items.len() != n {
            return self.fail(
                path,
                InputErrorKind::WrongLength {
                    expected: n,
                    found: items.len(),
                },
            );
        }
        let mut out = Vec::with_capacity(n);
        let mut ok = true;
        for (i, item) in items.iter().enumerate() {
            match self.number(item, &format!("{path}[{i}]")) {
                Some(x) => out.push(x),
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    /// Three numbers as a vector.
    pub(crate) fn vec3(&mut self, v: &Value, path: &str) -> Option<Vector3> {
        self.numbers(v, path, 3)
            .map(|x| Vector3::new(x[0], x[1], x[2]))
    }

    /// A string naming one of `allowed`.
    pub(crate) fn name<'a>(
        &mut self,
        v: &'a Value,
        path: &str,
        allowed: &'static [&'static str],
    ) -> Option<&'a str> {
        let Value::String(s) = v else {
            return self.wrong_type(v, path, "a string");
        };
        if allowed.contains(&s.as_str()) {
            Some(s)
        } else {
            self.fail(
                path,
                InputErrorKind::UnknownName {
                    found: s.clone(),
                    allowed,
                },
            )
        }
    }
}

fn contact(walk: &mut Walk, v: &Value, path: &str) -> Option<Contact> {
    let map = walk.object(v, path, "a contact object", CONTACT_FIELDS)?;
    let at = |name: &str| join_path(path, name);
    let (mu_path, g_path) = (at("friction"), at("torsional_friction"));
    let position = walk.required_vec3(map.get("position"), &at("position"));
    let normal = walk.required_vec3(map.get("normal"), &at("normal"));
    let model = match map.get("model") {
        None => Some("point"),
        Some(v) => walk.name(v, &at("model"), MODELS),
    };
    let friction = walk.opt_number(map.get("friction"), &mu_path);
    let gamma = walk.opt_number(map.get("torsional_friction"), &g_path);
    let lo = walk.opt_number(map.get("min_normal_force"), &at("min_normal_force"));
    let hi = walk.opt_number(map.get("max_normal_force"), &at("max_normal_force"));
    // Every field is judged on its own, so that `validate` lists each error
    // of a contact, not only its first: a field that could not be read
    // (its error recorded) stands in as absent, and the contact as invalid.
    let mut ok = [&position, &normal].iter().all(|v| v.is_some())
        && [&friction, &gamma, &lo, &hi].iter().all(|v| v.is_some());
    // `Some(None)`: absent; `None`: present but unreadable (its error
    // recorded, so neither "is required" nor "does not apply" is added).
    let refuse = |walk: &mut Walk, given: Option<Option<Real>>, path: &str, model| {
        if let Some(Some(_)) = given {
            walk.errors
                .push(InputError::new(path, InputErrorKind::NotForModel { model }));
        }
        given == Some(None)
    };
    let need = |walk: &mut Walk, given: Option<Option<Real>>, path: &str, model| {
        if given == Some(None) {
            walk.errors.push(InputError::new(
                path,
                InputErrorKind::RequiredForModel { model },
            ));
        }
        matches!(given, Some(Some(_)))
    };
    let (friction_given, gamma_given) = (friction, gamma);
    let (friction, gamma, lo, hi) = (
        friction.flatten(),
        gamma.flatten(),
        lo.flatten(),
        hi.flatten(),
    );
    // The model, its missing coefficients standing in as 0 (then refused).
    let mu = friction.unwrap_or(0.0);
    let model = match model {
        None => {
            ok = false;
            ContactModel::Point { friction: mu }
        }
        Some("frictionless") => {
            ok &= refuse(walk, friction_given, &mu_path, "frictionless");
            ok &= refuse(walk, gamma_given, &g_path, "frictionless");
            ContactModel::Frictionless
        }
        Some("soft") => {
            ok &= need(walk, friction_given, &mu_path, "soft");
            ok &= need(walk, gamma_given, &g_path, "soft");
            ContactModel::Soft {
                friction: mu,
                torsional_friction: gamma.unwrap_or(0.0),
            }
        }
        Some(_) => {
            ok &= refuse(walk, gamma_given, &g_path, "point");
            ok &= need(walk, friction_given, &mu_path, "point");
            ContactModel::Point { friction: mu }
        }
    };
    let normal = match normal.map(unit_normal) {
        Some(Ok(n)) => n,
        Some(Err(e)) => {
            walk.errors.push(e.within(path));
            ok = false;
            UnitVector3::new_unchecked(Vector3::z())
        }
        None => UnitVector3::new_unchecked(Vector3::z()),
    };
    let c = Contact {
        position: position.unwrap_or_default(),
        normal,
        model,
        min_normal_force: lo.unwrap_or(0.0),
        max_normal_force: hi,
    };
    for e in c.problems() {
        walk.errors.push(e.within(path));
        ok = false;
    }
    ok.then_some(c)
}

/// An array of numbers of any length.
fn number_list(walk: &mut Walk, v: &Value, path: &str) -> Option<Vec<Real>> {
    match v.as_array() {
        Some(items) => walk.numbers(v, path, items.len()),
        None => walk.wrong_type(v, path, "an array of numbers"),
    }
}

/// One agent; its indices, shape and limits are checked against the grasp
/// by [`Grasp::with_agents`].
fn agent(walk: &mut Walk, v: &Value, path: &str) -> Option<Agent> {
    let map = walk.object(v, path, "an agent object", AGENT_FIELDS)?;
    let at = |name: &str| join_path(path, name);
    let name = match walk.required(map.get("name"), &at("name"))? {
        Value::String(s) => Some(s.clone()),
        other => walk.wrong_type(other, &at("name"), "a string"),
    };
    let contacts = match walk.required(map.get("contacts"), &at("contacts")) {
        Some(Value::Array(items)) => {
            let read: Vec<Option<usize>> = items
                .iter()
                .enumerate()
                .map(|(j, item)| match item.as_u64() {
                    Some(i) => Some(usize::try_from(i).unwrap_or(usize::MAX)),
                    None => walk.wrong_type(
                        item,
                        &format!("{}[{j}]", at("contacts")),
                        "a contact index (an integer >= 0)",
                    ),
                })
                .collect();
            read.into_iter().collect::<Option<Vec<_>>>()
        }
        Some(other) => walk.wrong_type(other, &at("contacts"), "an array of contact indices"),
        None => None,
    };
    let total = walk.opt_number(
        map.get("max_total_normal_force"),
        &at("max_total_normal_force"),
    );
    let jac_path = at("contact_jacobian");
    let jacobian = match map.get("contact_jacobian") {
        None => Some(None),
        Some(Value::Array(rows)) => {
            let read: Vec<Option<Vec<Real>>> = rows
                .iter()
                .enumerate()
                .map(|(r, row)| number_list(walk, row, &format!("{jac_path}[{r}]")))
                .collect();
            read.into_iter()
                .collect::<Option<Vec<_>>>()
                .and_then(|rows| walk.take(path, JointModel::new(&rows)))
                .map(Some)
        }
        Some(other) => walk.wrong_type(other, &jac_path, "an array of rows of numbers"),
    };
    let list = |walk: &mut Walk, name: &str| match map.get(name) {
        None => Some(None),
        Some(v) => number_list(walk, v, &at(name)).map(Some),
    };
    let max = list(walk, "max_joint_torque");
    let bias = list(walk, "joint_torque_bias");
    let (name, contacts, total, jacobian, max, bias) =
        (name?, contacts?, total?, jacobian?, max?, bias?);
    let joints = match jacobian {
        Some(mut j) => {
            if let Some(b) = bias {
                j = j.with_bias(b);
            }
            if let Some(m) = max {
                j = j.with_max_torque(m);
            }
            Some(j)
        }
        None => {
            for (field, given) in [
                ("max_joint_torque", max.is_some()),
                ("joint_torque_bias", bias.is_some()),
            ] {
                if given {
                    walk.fail::<()>(
                        &at(field),
                        InputErrorKind::Needs {
                            other: "contact_jacobian",
                        },
                    );
                }
            }
            None
        }
    };
    let mut a = Agent::new(name, contacts);
    a.max_total_normal_force = total;
    a.joints = joints;
    Some(a)
}

fn wrench(walk: &mut Walk, v: &Value, path: &str) -> Option<Wrench> {
    let map = walk.object(v, path, "a wrench object", WRENCH_FIELDS)?;
    let force = walk.required_vec3(map.get("force"), &join_path(path, "force"));
    let torque = match map.get("torque") {
        None => Some(Vector3::zeros()),
        Some(v) => walk.vec3(v, &join_path(path, "torque")),
    };
    let w = Wrench::new(force?, torque?);
    walk.take(path, w.validate()).map(|_| w)
}

/// A problem file's `disturbance` object on its own (for callers that
/// build one, like the Python package): the disturbance, or every error
/// in it, fields named from `disturbance`.
pub fn read_disturbance(v: &Value) -> Result<Disturbance, Vec<InputError>> {
    let mut walk = Walk::default();
    match disturbance(&mut walk, v) {
        Some(d) if walk.errors.is_empty() => Ok(d),
        _ => Err(walk.errors),
    }
}

/// A disturbance: a box of half widths, or a list of offset wrenches.
fn disturbance(walk: &mut Walk, v: &Value) -> Option<Disturbance> {
    const PATH: &str = "disturbance";
    let map = walk.object(v, PATH, "a disturbance object", DISTURBANCE_FIELDS)?;
    let fh = map.get("force_half_widths");
    let th = map.get("torque_half_widths");
    let d = match map.get("wrenches") {
        Some(list) => {
            if fh.is_some() || th.is_some() {
                let other = "force_half_widths or torque_half_widths (a box or a list, not both)";
                return walk.fail("disturbance.wrenches", InputErrorKind::Excludes { other });
            }
            let Value::Array(items) = list else {
                return walk.wrong_type(list, "disturbance.wrenches", "an array of wrenches");
            };
            let ws: Vec<Option<Wrench>> = items
                .iter()
                .enumerate()
                .map(|(k, w)| wrench(walk, w, &format!("disturbance.wrenches[{k}]")))
                .collect();
            Disturbance::List(ws.into_iter().collect::<Option<Vec<_>>>()?)
        }
        None => {
            let mut half = |v: Option<&Value>, name: &str| match v {
                None => Some(Vector3::zeros()),
                Some(v) => walk.vec3(v, &format!("disturbance.{name}")),
            };
            let f = half(fh, "force_half_widths");
            let t = half(th, "torque_half_widths");
            Disturbance::Box {
                force_half_widths: f?,
                torque_half_widths: t?,
            }
        }
    };
    let problems = d.problems();
    if problems.is_empty() {
        return Some(d);
    }
    walk.errors
        .extend(problems.into_iter().map(|e| e.within(PATH)));
    None
}

/// A rotation given as three rows or nine row-major numbers.
fn rotation(walk: &mut Walk, v: Option<&Value>, path: &str) -> Option<Rotation3> {
    let Some(v) = v else {
        return Some(Rotation3::identity());
    };
    let numbers: Option<Vec<Real>> = match v.as_array() {
        Some(rows) if rows.len() == 3 && rows.iter().all(Value::is_array) => {
            let mut out = Vec::with_capacity(9);
            for row in rows {
                match row.as_array() {
                    Some(r) if r.len() == 3 => out.extend(r.iter().map(Value::as_f64)),
                    _ => out.push(None),
                }
            }
            out.into_iter().collect()
        }
        Some(flat) if flat.len() == 9 => flat.iter().map(Value::as_f64).collect(),
        _ => None,
    };
    match numbers {
        Some(n) if n.len() == 9 => {
            walk.take("", proper_rotation(path, &Matrix3::from_row_slice(&n)))
        }
        _ => walk.fail(path, InputErrorKind::Rotation(RotationFault::Shape)),
    }
}

fn object(walk: &mut Walk, v: &Value) -> Option<Shape> {
    const PATH: &str = "object";
    let Value::Object(map) = v else {
        return walk.wrong_type(v, PATH, "an object with a shape");
    };
    let kind = match map.get("shape") {
        None => return walk.fail("object.shape", InputErrorKind::Missing),
        Some(s) => walk.name(s, "object.shape", SHAPES)?,
    };
    let allowed: &'static [&'static str] = match kind {
        "sphere" => &["shape", "center", "radius"],
        "ellipsoid" => &["shape", "center", "radii", "rotation"],
        "box" => &["shape", "center", "half_extents", "rotation"],
        _ => &["shape", "center", "axis", "radius", "half_height"],
    };
    let map = walk.object(v, PATH, "an object with a shape", allowed)?;
    let vector =
        |walk: &mut Walk, name: &str| walk.required_vec3(map.get(name), &join_path(PATH, name));
    let scalar = |walk: &mut Walk, name: &str| {
        let path = join_path(PATH, name);
        walk.required(map.get(name), &path)
            .and_then(|v| walk.number(v, &path))
    };
    let center = vector(walk, "center");
    let shape = match kind {
        "sphere" => {
            let radius = scalar(walk, "radius");
            Shape::sphere(center?, radius?)
        }
        "ellipsoid" => {
            let radii = vector(walk, "radii");
            let r = rotation(walk, map.get("rotation"), "object.rotation");
            Shape::ellipsoid(center?, radii?, r?)
        }
        "box" => {
            let half = vector(walk, "half_extents");
            let r = rotation(walk, map.get("rotation"), "object.rotation");
            Shape::cuboid(center?, half?, r?)
        }
        _ => {
            let axis = vector(walk, "axis");
            let radius = scalar(walk, "radius");
            let half_height = scalar(walk, "half_height");
            Shape::cylinder(center?, axis?, radius?, half_height?)
        }
    };
    walk.take("", shape)
}

/// `format`: absent or the integer 1. `Err` ends the reading (a later
/// format's fields are not this one's to judge).
fn format_version(v: Option<&Value>) -> Result<(), InputError> {
    let Some(v) = v else {
        return Ok(());
    };
    // A whole number, however written (`1`, `1.0`, `2e19`): 1 is this
    // format, a larger one a later version.
    let version = v.as_f64().filter(|x| x.fract() == 0.0);
    match version {
        Some(x) if x == FORMAT_VERSION as Real => Ok(()),
        Some(x) if x > FORMAT_VERSION as Real => Err(InputError::new(
            "format",
            InputErrorKind::NewerFormat {
                found: v.to_string(),
            },
        )),
        _ => Err(InputError::new(
            "format",
            InputErrorKind::BadFormat {
                found: v.to_string(),
            },
        )),
    }
}

/// The problem of a parsed document, or every error in it.
fn problem(doc: &Value) -> Result<Problem, ProblemError> {
    let mut walk = Walk::default();
    let Some(map) = walk.object(doc, "", "a JSON object (problem format 1)", PROBLEM_FIELDS) else {
        return Err(ProblemError::Fields(walk.errors));
    };
    // A later format's fields are not this one's to judge; a bad value of
    // `format` (`"1"`, 1.5) hides no other error.
    match format_version(map.get("format")) {
        Err(e) if matches!(e.kind, InputErrorKind::NewerFormat { .. }) => return Err(e.into()),
        Err(e) => walk.errors.push(e),
        Ok(()) => {}
    }
    let name = match map.get("name") {
        None => Some(None),
        Some(Value::String(s)) => Some(Some(s.clone())),
        Some(v) => walk.wrong_type(v, "name", "a string"),
    };
    let contacts = match map.get("contacts") {
        None => walk.fail("contacts", InputErrorKind::Missing),
        Some(Value::Array(items)) if items.is_empty() => {
            walk.fail("contacts", InputErrorKind::Empty)
        }
        Some(Value::Array(items)) => {
            let read: Vec<Option<Contact>> = items
                .iter()
                .enumerate()
                .map(|(i, c)| contact(&mut walk, c, &format!("contacts[{i}]")))
                .collect();
            read.into_iter().collect::<Option<Vec<_>>>()
        }
        Some(v) => walk.wrong_type(v, "contacts", "an array of contacts"),
    };
    let grasp = contacts.and_then(|cs| walk.take("", Grasp::new(cs)));
    let agents = match map.get("agents") {
        None => Some(Vec::new()),
        Some(Value::Array(items)) => {
            let read: Vec<Option<Agent>> = items
                .iter()
                .enumerate()
                .map(|(a, v)| agent(&mut walk, v, &format!("agents[{a}]")))
                .collect();
            read.into_iter().collect::<Option<Vec<_>>>()
        }
        Some(v) => walk.wrong_type(v, "agents", "an array of agents"),
    };
    let grasp = match (grasp, agents) {
        (Some(g), Some(agents)) if agents.is_empty() => Some(g),
        // Every agent's error, not the first agent's alone.
        (Some(g), Some(agents)) => match agent_problems(&agents, g.len()) {
            problems if problems.is_empty() => walk.take("", g.with_agents(agents)),
            problems => {
                walk.errors.extend(problems);
                None
            }
        },
        (None, Some(agents)) => {
            // A bad contact hides no agent error: the agents are checked
            // against the number of contacts the file lists.
            if let (Some(Value::Array(items)), false) = (map.get("contacts"), agents.is_empty()) {
                walk.errors.extend(agent_problems(&agents, items.len()));
            }
            None
        }
        _ => None,
    };
    let external = match map.get("external_wrench") {
        None => walk.fail("external_wrench", InputErrorKind::Missing),
        Some(v) => wrench(&mut walk, v, "external_wrench"),
    };
    let objective = match map.get("objective") {
        None => Some(Objective::default()),
        Some(v) => walk
            .name(v, "objective", &Objective::NAMES)
            .and_then(Objective::from_name),
    };
    let margin = match map.get("friction_margin") {
        None => Some(0.0),
        Some(v) => walk.number(v, "friction_margin"),
    };
    // The margin is judged whether or not the objective could be read.
    let task = margin.and_then(|margin| {
        let task = Task::new(objective.unwrap_or_default()).with_friction_margin(margin);
        let valid = walk.take("", task.validate());
        objective.and(valid).map(|_| task)
    });
    let object = match map.get("object") {
        None => Some(None),
        Some(v) => object(&mut walk, v).map(Some),
    };
    let disturbance = match map.get("disturbance") {
        None => Some(None),
        Some(v) => disturbance(&mut walk, v).map(Some),
    };
    // The loads the disturbance makes must be wrenches too.
    if let (Some(w), Some(Some(d))) = (&external, &disturbance) {
        if let Err(e) = d.validate_loads(w) {
            walk.errors.push(e.within("disturbance"));
        }
    }
    match (name, grasp, external, task, object, disturbance) {
        (Some(name), Some(grasp), Some(external), Some(task), Some(object), Some(disturbance))
            if walk.errors.is_empty() =>
        {
            Ok(Problem {
                name,
                grasp,
                external,
                task,
                object,
                disturbance,
            })
        }
        _ => Err(ProblemError::Fields(walk.errors)),
    }
}

/// Strips serde_json's " at line L column C" suffix (reported separately).
fn bare_message(e: &serde_json::Error) -> String {
    let s = e.to_string();
    match s.rfind(" at line ") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

/// A JSON path cut to its first 60 characters and a `…`: a file nested past
/// the parser's depth limit would otherwise name a path of a hundred
/// `[0]`s in its one-line error.
fn short_path(path: String) -> String {
    match path.char_indices().nth(60) {
        Some((cut, _)) => format!("{}…", &path[..cut]),
        None => path,
    }
}

/// A JSON document read as a [`Value`], except that an object with the same
/// key twice is an error (`contacts[0]: duplicate field `friction``): a
/// plain `Value` keeps the last, so a file that says two things would get
/// an answer to one of them without a word.
///
/// Every value read spends one of [`MAX_VALUES`]: a 64 MiB file of tiny
/// objects once took 3.4 GB as a `Value` before any count was checked.
struct Strict(Value);

/// The most JSON values (numbers, strings, arrays, objects, ...) a problem
/// file may hold: twice the largest problem the limits allow (100 000 fully
/// specified contacts and 100 000 disturbance wrenches are about 2.4
/// million), so reading one stays within about half a gigabyte.
pub const MAX_VALUES: usize = 5_000_000;

thread_local! {
    /// The values the document being read may still hold.
    static BUDGET: std::cell::Cell<usize> = const { std::cell::Cell::new(MAX_VALUES) };
}

impl<'de> serde::Deserialize<'de> for Strict {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Strict, D::Error> {
        let left = BUDGET.with(|b| b.get());
        if left == 0 {
            return Err(serde::de::Error::custom(format_args!(
                "more than {MAX_VALUES} JSON values, beyond any problem the limits allow"
            )));
        }
        BUDGET.with(|b| b.set(left - 1));
        d.deserialize_any(StrictVisitor).map(Strict)
    }
}

struct StrictVisitor;

impl<'de> serde::de::Visitor<'de> for StrictVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }

    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_string()))
    }

    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }

    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut out = Vec::new();
        while let Some(Strict(v)) = seq.next_element()? {
            out.push(v);
        }
        Ok(Value::Array(out))
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut out = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if out.contains_key(&key) {
                return Err(serde::de::Error::custom(format_args!(
                    "duplicate field `{key}`"
                )));
            }
            let Strict(v) = map.next_value()?;
            out.insert(key, v);
        }
        Ok(Value::Object(out))
    }
}

impl Problem {
    /// Reads a problem from JSON text: the problem, or every error in it.
    /// A leading byte-order mark (which some Windows editors write) is
    /// skipped, as RFC 8259 allows; lines and columns in errors are then
    /// those an editor shows.
    pub fn from_json(text: &str) -> Result<Problem, ProblemError> {
        problem(&document(text)?)
    }

    /// Reads a problem file, refusing directories and files larger than
    /// [`MAX_FILE_BYTES`] before reading them.
    pub fn from_file(path: &FsPath) -> Result<Problem, FileError> {
        let wrap = |error: ProblemError| FileError {
            file: path.display().to_string(),
            error,
        };
        let text = read_limited(path).map_err(|e| wrap(ProblemError::Io(e)))?;
        Problem::from_json(&text).map_err(wrap)
    }
}

/// The JSON document of a problem or solution file: at most
/// [`MAX_VALUES`] values, strict about numbers, a leading byte-order mark
/// dropped, nothing after it; a syntax error says where.
fn document(text: &str) -> Result<Value, ProblemError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut de = serde_json::Deserializer::from_str(text);
    BUDGET.with(|b| b.set(MAX_VALUES));
    let doc: Value = match serde_path_to_error::deserialize(&mut de) {
        Ok(Strict(doc)) => doc,
        Err(err) => {
            // `?` is serde's name for a key not yet read (`{not json`
            // once said "?: key must be a string"): the object's path.
            let full = err.path().to_string();
            let known = full.strip_suffix(".?").unwrap_or(&full);
            let path = short_path(known.to_string());
            let inner = err.into_inner();
            return Err(ProblemError::Syntax {
                line: inner.line(),
                column: inner.column(),
                path: (path != "." && path != "?").then_some(path),
                message: bare_message(&inner),
            });
        }
    };
    if let Err(e) = de.end() {
        return Err(ProblemError::Syntax {
            line: e.line(),
            column: e.column(),
            path: None,
            message: bare_message(&e),
        });
    }
    Ok(doc)
}

/// What a solution file says of its forces: per contact the force (N,
/// object frame, applied by the finger) and torsion (N·m, about the
/// inward normal), and the load they answer where the solution says
/// (`worst_case.load` of a problem with a disturbance).
#[derive(Clone, Debug, PartialEq)]
pub struct SolutionForces {
    /// `contacts[i].force` and `contacts[i].torsion` (default 0).
    pub contacts: Vec<(Vector3, Real)>,
    /// `worst_case.load`, if the solution has it.
    pub load: Option<Wrench>,
}

/// The contact forces of a solution (the format's `contacts[i].force` and
/// `contacts[i].torsion`, and `worst_case.load`), as `solve --json` writes
/// them or another solver or a simulator might, for `contacts` contacts;
/// other fields are not read. The numbers need only be finite and at most
/// 1e100 in magnitude (a simulator's 1e-120 is a force like any other). Every missing or
/// malformed field is an error naming it.
pub fn contact_forces_from_json(
    text: &str,
    contacts: usize,
) -> Result<SolutionForces, ProblemError> {
    let doc = document(text)?;
    let mut walk = Walk::default();
    // Any finite force up to the format's largest magnitude (a simulator's
    // 1e-120 is a force; past 1e154 a norm overflows).
    let finite = |walk: &mut Walk, path: &str, x: Real| -> Option<Real> {
        walk.take("", crate::error::check_measured(path, x).map(|_| x))
    };
    let forces = (|| {
        let Value::Object(map) = &doc else {
            return walk.wrong_type(&doc, "", "a JSON object (a solution)");
        };
        let load = match map.get("worst_case").and_then(|w| w.get("load")) {
            None => None,
            Some(v) => Some(wrench(&mut walk, v, "worst_case.load")?),
        };
        let list = walk.required(map.get("contacts"), "contacts")?;
        let Value::Array(items) = list else {
            return walk.wrong_type(list, "contacts", "an array of contact forces");
        };
        if items.len() != contacts {
            return walk.fail(
                "contacts",
                InputErrorKind::WrongLength {
                    expected: contacts,
                    found: items.len(),
                },
            );
        }
        let mut out = Vec::with_capacity(contacts);
        for (i, item) in items.iter().enumerate() {
            let path = format!("contacts[{i}]");
            let Value::Object(c) = item else {
                walk.wrong_type::<()>(item, &path, "an object");
                continue;
            };
            let force_path = format!("{path}.force");
            let force = walk
                .required_vec3(c.get("force"), &force_path)
                .and_then(|f| {
                    let ok = (0..3)
                        .all(|k| finite(&mut walk, &format!("{force_path}[{k}]"), f[k]).is_some());
                    ok.then_some(f)
                });
            let torsion_path = format!("{path}.torsion");
            let torsion = walk
                .opt_number(c.get("torsion"), &torsion_path)
                .and_then(|t| finite(&mut walk, &torsion_path, t.unwrap_or(0.0)));
            if let (Some(f), Some(t)) = (force, torsion) {
                out.push((f, t));
            }
        }
        Some(SolutionForces {
            contacts: out,
            load,
        })
    })();
    match forces {
        Some(f) if walk.errors.is_empty() => Ok(f),
        _ => Err(ProblemError::Fields(walk.errors)),
    }
}

/// Reads a text file of at most [`MAX_FILE_BYTES`].
pub fn read_limited(path: &FsPath) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_string(),
        _ => e.to_string(),
    })?;
    if meta.is_dir() {
        return Err("is a directory, not a problem file".to_string());
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(format!(
            "is {} bytes, more than the {} MiB a problem file may have",
            meta.len(),
            MAX_FILE_BYTES >> 20
        ));
    }
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_FILE_BYTES + 1).read_to_string(&mut text))
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::InvalidData => "is not UTF-8 text".to_string(),
            _ => e.to_string(),
        })?;
    // A pipe or a device has no length to check up front; what it gave past
    // the limit is refused, not cut off and parsed.
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(format!(
            "has more than the {} MiB a problem file may have",
            MAX_FILE_BYTES >> 20
        ));
    }
    Ok(text)
}
