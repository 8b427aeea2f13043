//! Problem files (format 1, `shared/problem-format.md`) and solutions.
//!
//! Reading is strict: unknown fields are errors, every value is validated,
//! and an error names the JSON path of the field (`contacts[2].normal`) and
//! what is wrong; a syntax error gives line and column. Decisions where the
//! format is silent:
//!
//! - `friction` on a frictionless contact, and `torsional_friction` on a
//!   point or frictionless one, are errors (a coefficient that would be
//!   ignored is most likely a model name mistyped or forgotten).
//! - An object's `rotation` is a 3×3 matrix, given as three rows
//!   (`[[..],[..],[..]]`) or as nine numbers in row-major order; it must be
//!   a proper rotation to within 1e-6 and is re-orthonormalised.
//! - `format` must be the integer 1 (or absent); a later version is refused
//!   with a message that says so.
//! - A file larger than [`MAX_FILE_BYTES`] is refused before it is read, and
//!   JSON nested deeper than 128 levels is a syntax error (serde_json's
//!   recursion limit), so no input exhausts memory or the stack.

use std::fmt;
use std::io::Read;
use std::path::Path as FsPath;

use serde::{Deserialize, Serialize};

use crate::allocate::{
    Allocation, AnalyticComparison, Objective, Settings, Status, compare_with_analytic,
};
use crate::closed_form::FrictionBasisError;
use crate::contact::{Contact, ContactModel};
use crate::error::InputError;
use crate::grasp::Grasp;
use crate::math::{Matrix3, Real, Rotation3, Vector3};
use crate::screw::{Screw, Wrench};
use crate::shape::{Shape, proper_rotation};

/// The format version this build reads and writes.
pub const FORMAT_VERSION: u64 = 1;

/// The largest problem file read (64 MiB: about 300 000 contacts written
/// out in full, three times [`crate::MAX_CONTACTS`]).
pub const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;

/// A problem read from a file: the grasp, the load, what to optimise.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// `name`, echoed in the solution.
    pub name: Option<String>,
    /// The contacts.
    pub grasp: Grasp,
    /// `external_wrench`: what the world applies (N, N·m about the origin).
    pub external: Wrench,
    /// `objective` and `friction_margin` (path choice: auto).
    pub settings: Settings,
    /// `object`, for locating a third contact.
    pub object: Option<Shape>,
}

/// Why a problem could not be read.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ProblemError {
    /// The file could not be read (missing, a directory, too large, not UTF-8).
    #[error("{0}")]
    Io(String),
    /// The text is not JSON: where and why.
    #[error("{line}:{column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser expected.
        message: String,
    },
    /// A field is missing, of the wrong type, or has an invalid value.
    #[error("{0}")]
    Field(InputError),
}

impl From<InputError> for ProblemError {
    fn from(e: InputError) -> ProblemError {
        ProblemError::Field(e)
    }
}

/// A [`ProblemError`] with the file it came from: `FILE: what`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{file}{sep}{error}", sep = if matches!(self.error, ProblemError::Syntax { .. }) { ":" } else { ": " })]
pub struct FileError {
    /// The file as given.
    pub file: String,
    /// What is wrong with it.
    pub error: ProblemError,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProblem {
    format: Option<serde_json::Value>,
    name: Option<String>,
    contacts: Vec<RawContact>,
    external_wrench: RawWrench,
    objective: Option<Objective>,
    friction_margin: Option<Real>,
    object: Option<RawObject>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawContact {
    position: [Real; 3],
    normal: [Real; 3],
    model: Option<RawModel>,
    friction: Option<Real>,
    torsional_friction: Option<Real>,
    min_normal_force: Option<Real>,
    max_normal_force: Option<Real>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
enum RawModel {
    Frictionless,
    Point,
    Soft,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWrench {
    force: [Real; 3],
    torque: Option<[Real; 3]>,
}

#[derive(Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
enum RawObject {
    Sphere {
        center: [Real; 3],
        radius: Real,
    },
    Ellipsoid {
        center: [Real; 3],
        radii: [Real; 3],
        rotation: Option<serde_json::Value>,
    },
    Box {
        center: [Real; 3],
        half_extents: [Real; 3],
        rotation: Option<serde_json::Value>,
    },
    Cylinder {
        center: [Real; 3],
        axis: [Real; 3],
        radius: Real,
        half_height: Real,
    },
}

fn v3(a: [Real; 3]) -> Vector3 {
    Vector3::new(a[0], a[1], a[2])
}

/// A rotation given as three rows or nine row-major numbers.
fn rotation(value: &Option<serde_json::Value>) -> Result<Rotation3, InputError> {
    const FIELD: &str = "object.rotation";
    let Some(value) = value else {
        return Ok(Rotation3::identity());
    };
    let bad = || {
        InputError::new(
            FIELD,
            "must be a 3x3 matrix: three rows of three numbers, or nine numbers row by row",
        )
    };
    let numbers: Vec<Real> = match value.as_array() {
        Some(rows) if rows.len() == 3 && rows.iter().all(|r| r.is_array()) => {
            let mut out = Vec::with_capacity(9);
            for row in rows {
                let row = row.as_array().ok_or_else(bad)?;
                if row.len() != 3 {
                    return Err(bad());
                }
                for x in row {
                    out.push(x.as_f64().ok_or_else(bad)?);
                }
            }
            out
        }
        Some(flat) if flat.len() == 9 => flat
            .iter()
            .map(|x| x.as_f64().ok_or_else(bad))
            .collect::<Result<_, _>>()?,
        _ => return Err(bad()),
    };
    proper_rotation(FIELD, &Matrix3::from_row_slice(&numbers))
}

impl RawObject {
    fn shape(&self) -> Result<Shape, InputError> {
        match self {
            RawObject::Sphere { center, radius } => Shape::sphere(v3(*center), *radius),
            RawObject::Ellipsoid {
                center,
                radii,
                rotation: r,
            } => Shape::ellipsoid(v3(*center), v3(*radii), rotation(r)?),
            RawObject::Box {
                center,
                half_extents,
                rotation: r,
            } => Shape::cuboid(v3(*center), v3(*half_extents), rotation(r)?),
            RawObject::Cylinder {
                center,
                axis,
                radius,
                half_height,
            } => Shape::cylinder(v3(*center), v3(*axis), *radius, *half_height),
        }
    }
}

impl RawContact {
    fn contact(&self) -> Result<Contact, InputError> {
        let need = |field: &str, v: Option<Real>, model: &str| {
            v.ok_or_else(|| InputError::new(field, format!("is required for a {model} contact")))
        };
        let refuse = |field: &str, v: Option<Real>, model: &str| match v {
            Some(_) => Err(InputError::new(
                field,
                format!("does not apply to a {model} contact (is the model right?)"),
            )),
            None => Ok(()),
        };
        let model = match self.model.unwrap_or(RawModel::Point) {
            RawModel::Frictionless => {
                refuse("friction", self.friction, "frictionless")?;
                refuse(
                    "torsional_friction",
                    self.torsional_friction,
                    "frictionless",
                )?;
                ContactModel::Frictionless
            }
            RawModel::Point => {
                refuse("torsional_friction", self.torsional_friction, "point")?;
                ContactModel::Point {
                    friction: need("friction", self.friction, "point")?,
                }
            }
            RawModel::Soft => ContactModel::Soft {
                friction: need("friction", self.friction, "soft")?,
                torsional_friction: need("torsional_friction", self.torsional_friction, "soft")?,
            },
        };
        Contact::new(v3(self.position), v3(self.normal), model)?
            .with_normal_force_bounds(self.min_normal_force.unwrap_or(0.0), self.max_normal_force)
    }
}

/// The field a serde message is about: a missing or unknown field is named
/// in the message, below the path of the object that lacks or has it.
fn field_of(path: &str, message: &str) -> (String, String) {
    let named = |prefix: &str| {
        message.strip_prefix(prefix).and_then(|rest| {
            let end = rest.find('`')?;
            Some((rest[..end].to_string(), rest[end + 1..].to_string()))
        })
    };
    let join = |name: &str| {
        if path == "." {
            name.to_string()
        } else {
            format!("{path}.{name}")
        }
    };
    if let Some((name, _)) = named("missing field `") {
        return (join(&name), "is required but missing".to_string());
    }
    if let Some((name, rest)) = named("unknown field `") {
        // The path usually ends in the unknown key already (not inside an
        // internally tagged object such as `object`).
        let expected = rest.trim_start_matches(',').trim();
        let field = if path.ends_with(&name) {
            path.to_string()
        } else {
            join(&name)
        };
        return (field, format!("is not a field of format 1 ({expected})"));
    }
    if let Some((name, rest)) = named("unknown variant `") {
        let expected = rest.trim_start_matches(',').trim();
        return (
            path.to_string(),
            format!("`{name}` is not known ({expected})"),
        );
    }
    (path.to_string(), message.to_string())
}

/// Strips serde_json's " at line L column C" suffix (reported separately).
fn bare_message(e: &serde_json::Error) -> String {
    let s = e.to_string();
    match s.rfind(" at line ") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

impl Problem {
    /// Reads a problem from JSON text.
    pub fn from_json(text: &str) -> Result<Problem, ProblemError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let raw: RawProblem = match serde_path_to_error::deserialize(&mut de) {
            Ok(raw) => raw,
            Err(err) => {
                let path = err.path().to_string();
                let inner = err.into_inner();
                let (line, column) = (inner.line(), inner.column());
                let message = bare_message(&inner);
                let syntax = matches!(
                    inner.classify(),
                    serde_json::error::Category::Syntax | serde_json::error::Category::Eof
                );
                return Err(if syntax && path == "." {
                    ProblemError::Syntax {
                        line,
                        column,
                        message,
                    }
                } else {
                    let (field, what) = field_of(&path, &message);
                    ProblemError::Field(InputError::new(
                        field,
                        format!("{what} (line {line}, column {column})"),
                    ))
                });
            }
        };
        if let Err(e) = de.end() {
            return Err(ProblemError::Syntax {
                line: e.line(),
                column: e.column(),
                message: bare_message(&e),
            });
        }
        Problem::from_raw(raw)
    }

    fn from_raw(raw: RawProblem) -> Result<Problem, ProblemError> {
        match &raw.format {
            None => {}
            Some(v) if v.as_u64() == Some(FORMAT_VERSION) => {}
            Some(v) => {
                let message = match v.as_u64() {
                    Some(n) if n > FORMAT_VERSION => format!(
                        "format {n} is newer than this screwgrasp reads (format {FORMAT_VERSION}); upgrade screwgrasp"
                    ),
                    _ => format!("must be {FORMAT_VERSION}, got {v}"),
                };
                return Err(InputError::new("format", message).into());
            }
        }
        if raw.contacts.is_empty() {
            return Err(InputError::new("contacts", "at least one contact is needed").into());
        }
        let contacts = raw
            .contacts
            .iter()
            .enumerate()
            .map(|(i, c)| c.contact().map_err(|e| e.within(&format!("contacts[{i}]"))))
            .collect::<Result<Vec<_>, _>>()?;
        let grasp = Grasp::new(contacts)?;
        let external = Screw::wrench(
            v3(raw.external_wrench.force),
            v3(raw.external_wrench.torque.unwrap_or([0.0; 3])),
        );
        crate::allocate::validate_wrench(&external)?;
        let objective = raw.objective.unwrap_or_default();
        let settings = Settings::default()
            .with_objective(objective)
            .with_friction_margin(raw.friction_margin.unwrap_or(0.0));
        settings.validate()?;
        let object = raw.object.as_ref().map(RawObject::shape).transpose()?;
        Ok(Problem {
            name: raw.name,
            grasp,
            external,
            settings,
            object,
        })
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
    Ok(text)
}

/// One contact of a solution.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContactOut {
    /// `f_i` (N).
    pub force: [Real; 3],
    /// `τ_i` (N·m).
    pub torsion: Real,
    /// `n_i` (N).
    pub normal_force: Real,
    /// `t_i` (N).
    pub tangential_force: [Real; 3],
    /// 0 to 1.
    pub friction_usage: Real,
}

/// The `solver` object of a solution.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SolverOut {
    /// Interior-point iterations.
    pub iterations: u32,
    /// Wall time of the allocation (s).
    pub solve_time_s: Real,
    /// `screw`, `general` or `zero_load`.
    pub path: &'static str,
    /// Why a three-contact grasp did not take the screw path (a code such
    /// as `coplanar_normals`), else null.
    pub fallback: Option<&'static str>,
    /// clarabel runs.
    pub attempts: u32,
    /// For `solver_failure`: what went wrong.
    pub trouble: Option<String>,
}

/// A twist in the solution: angular velocity (rad/s) and the velocity of
/// the body point at the frame origin (m/s), unit as `Allocation::escape`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TwistOut {
    /// ω.
    pub angular: [Real; 3],
    /// v(o).
    pub linear: [Real; 3],
}

/// The `analytic` object (three contacts).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnalyticOut {
    /// `ok`, or why the closed forms do not apply.
    pub status: &'static str,
    /// `[[x_i, y_i], ...]`.
    pub dual_multipliers: Option<Vec<[Real; 2]>>,
    /// `x_i` (N).
    pub normal_forces: Option<[Real; 3]>,
    /// §5 friction forces (N).
    pub tangential_forces: Option<[[Real; 3]; 3]>,
    /// Per contact; null where the normal force is not positive.
    pub friction_usage: Option<[Option<Real>; 3]>,
    /// `Σ x_i` (N).
    pub normal_sum: Option<Real>,
    /// Largest §5-vs-optimiser tangential difference (N); null without optimum.
    pub optimum_check: Option<Real>,
}

/// A solution, exactly as the format's solution table lists it, plus
/// `escape_twist` (the verified certificate of an infeasible problem, null
/// otherwise) and the `solver` object's `path`, `fallback`, `attempts` and
/// `trouble`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SolutionOut {
    /// Echoed from the problem.
    pub name: Option<String>,
    /// `optimal`, `infeasible` or `solver_failure`.
    pub status: &'static str,
    /// The objective used.
    pub objective: &'static str,
    /// Null unless optimal.
    pub objective_value: Option<Real>,
    /// Per contact; empty unless optimal.
    pub contacts: Vec<ContactOut>,
    /// Largest absolute component of `Σ w_i + w_ext`; null unless optimal.
    pub residual: Option<Real>,
    /// Iterations, time, path.
    pub solver: SolverOut,
    /// How the object escapes, when infeasible.
    pub escape_twist: Option<TwistOut>,
    /// For exactly three contacts.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub analytic: Option<AnalyticOut>,
}

fn arr(v: &Vector3) -> [Real; 3] {
    [v.x, v.y, v.z]
}

impl AnalyticOut {
    fn from(result: Result<AnalyticComparison, FrictionBasisError>) -> AnalyticOut {
        match result {
            Ok(c) => AnalyticOut {
                status: "ok",
                dual_multipliers: Some(
                    c.analytic
                        .dual_multipliers
                        .iter()
                        .map(|d| [d.re, d.du])
                        .collect(),
                ),
                normal_forces: Some(c.analytic.normal_forces),
                tangential_forces: Some(c.analytic.tangential_forces.map(|t| arr(&t))),
                friction_usage: Some(c.analytic.friction_usage),
                normal_sum: Some(c.analytic.normal_sum),
                optimum_check: c.optimum_check,
            },
            Err(e) => AnalyticOut {
                status: e.code(),
                dual_multipliers: None,
                normal_forces: None,
                tangential_forces: None,
                friction_usage: None,
                normal_sum: None,
                optimum_check: None,
            },
        }
    }
}

impl SolutionOut {
    /// The solution of `problem` given its allocation.
    pub fn new(problem: &Problem, a: &Allocation) -> SolutionOut {
        let optimal = a.status == Status::Optimal;
        SolutionOut {
            name: problem.name.clone(),
            status: a.status.name(),
            objective: a.objective.name(),
            objective_value: a.objective_value.filter(|_| optimal),
            contacts: a
                .contacts
                .iter()
                .map(|c| ContactOut {
                    force: arr(&c.force),
                    torsion: c.torsion,
                    normal_force: c.normal_force,
                    tangential_force: arr(&c.tangential_force),
                    friction_usage: c.friction_usage,
                })
                .collect(),
            residual: a.residual,
            solver: SolverOut {
                iterations: a.iterations,
                solve_time_s: a.solve_time.as_secs_f64(),
                path: a.path.name(),
                fallback: a.path.fallback().map(|f| f.code()),
                attempts: a.attempts,
                trouble: a.trouble.map(|t| t.to_string()),
            },
            escape_twist: a.escape.map(|t| TwistOut {
                angular: arr(&t.resultant),
                linear: arr(&t.moment),
            }),
            analytic: compare_with_analytic(
                &problem.grasp,
                &problem.external,
                problem.settings.friction_margin,
                a,
            )
            .map(AnalyticOut::from),
        }
    }
}

impl fmt::Display for SolutionOut {
    /// One line of JSON.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match serde_json::to_string(self) {
            Ok(s) => f.write_str(&s),
            Err(_) => Err(fmt::Error),
        }
    }
}

/// A contact as written to a problem file.
#[derive(Serialize)]
struct ContactFileOut {
    position: [Real; 3],
    normal: [Real; 3],
    model: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    friction: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    torsional_friction: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    min_normal_force: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_normal_force: Option<Real>,
}

#[derive(Serialize)]
struct WrenchFileOut {
    force: [Real; 3],
    torque: [Real; 3],
}

#[derive(Serialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
enum ObjectFileOut {
    Sphere {
        center: [Real; 3],
        radius: Real,
    },
    Ellipsoid {
        center: [Real; 3],
        radii: [Real; 3],
        rotation: [[Real; 3]; 3],
    },
    Box {
        center: [Real; 3],
        half_extents: [Real; 3],
        rotation: [[Real; 3]; 3],
    },
    Cylinder {
        center: [Real; 3],
        axis: [Real; 3],
        radius: Real,
        half_height: Real,
    },
}

#[derive(Serialize)]
struct ProblemFileOut {
    format: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    contacts: Vec<ContactFileOut>,
    external_wrench: WrenchFileOut,
    objective: &'static str,
    friction_margin: Real,
    #[serde(skip_serializing_if = "Option::is_none")]
    object: Option<ObjectFileOut>,
}

fn rows(r: &Rotation3) -> [[Real; 3]; 3] {
    let m = r.matrix();
    [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]])
}

impl Problem {
    /// The problem as a format-1 JSON value (numbers in shortest round-trip
    /// form, so reading it back gives the same problem).
    pub fn to_json(&self) -> serde_json::Value {
        let contacts = self
            .grasp
            .contacts()
            .iter()
            .map(|c| {
                let (mu, gamma) = match c.model {
                    ContactModel::Frictionless => (None, None),
                    ContactModel::Point { friction } => (Some(friction), None),
                    ContactModel::Soft {
                        friction,
                        torsional_friction,
                    } => (Some(friction), Some(torsional_friction)),
                };
                ContactFileOut {
                    position: arr(&c.position),
                    normal: arr(&c.normal),
                    model: c.model.name(),
                    friction: mu,
                    torsional_friction: gamma,
                    min_normal_force: (c.min_normal_force > 0.0).then_some(c.min_normal_force),
                    max_normal_force: c.max_normal_force,
                }
            })
            .collect();
        let object = self.object.as_ref().map(|s| match s {
            Shape::Sphere { center, radius } => ObjectFileOut::Sphere {
                center: arr(center),
                radius: *radius,
            },
            Shape::Ellipsoid {
                center,
                radii,
                rotation,
            } => ObjectFileOut::Ellipsoid {
                center: arr(center),
                radii: arr(radii),
                rotation: rows(rotation),
            },
            Shape::Box {
                center,
                half_extents,
                rotation,
            } => ObjectFileOut::Box {
                center: arr(center),
                half_extents: arr(half_extents),
                rotation: rows(rotation),
            },
            Shape::Cylinder {
                center,
                axis,
                radius,
                half_height,
            } => ObjectFileOut::Cylinder {
                center: arr(center),
                axis: arr(axis),
                radius: *radius,
                half_height: *half_height,
            },
        });
        let out = ProblemFileOut {
            format: FORMAT_VERSION,
            name: self.name.clone(),
            contacts,
            external_wrench: WrenchFileOut {
                force: arr(&self.external.resultant),
                torque: arr(&self.external.moment),
            },
            objective: self.settings.objective.name(),
            friction_margin: self.settings.friction_margin,
            object,
        };
        serde_json::to_value(out).unwrap_or(serde_json::Value::Null)
    }
}
