//! Writing: a problem back to format-1 JSON, and the solution object of
//! an allocation (the format's solution table, plus `escape_twist` and the
//! `solver` object's `path`, `engine`, `fallback`, `attempts` and `trouble`).

use std::fmt;

use serde::Serialize;

use super::types::{Answer, FORMAT_VERSION, Problem};
use crate::agent::AgentLimit;
use crate::allocate::{
    AllocateError, Allocation, AnalyticComparison, Disturbance, ForceCheck, Settings, Status,
    compare_with_analytic,
};
use crate::closed_form::AnalyticError;
use crate::contact::ContactModel;
use crate::grasp::Grasp;
use crate::math::{Real, Rotation3, Vector3};
use crate::shape::Shape;
use crate::spatial::Wrench;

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
    /// `screw`, `general`, `zero_load` or `coincident_contacts`.
    pub path: &'static str,
    /// Why a three-contact grasp did not take the screw path (a code such
    /// as `coplanar_normals`), else null.
    pub fallback: Option<&'static str>,
    /// Solver runs, of every engine (0 when nothing was solved).
    pub attempts: u32,
    /// Which solver answered: `structured` (our own interior-point method),
    /// `clarabel`, or `none` (an exact answer, or no conclusion).
    pub engine: &'static str,
    /// For `solver_failure`: what went wrong.
    pub trouble: Option<String>,
}

/// A twist in the solution: angular velocity (rad/s) and the velocity of
/// the body point at the frame origin (m/s), normalised as
/// [`crate::allocate::Certificate::twist`]. A certificate, not a motion.
/// With agents in the problem it also has, per agent, the certificate's
/// joint velocities and total-force multiplier (null: zero), and the agent
/// limits it leans on.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TwistOut {
    /// ω.
    pub angular: [Real; 3],
    /// v(o).
    pub linear: [Real; 3],
    /// Per agent: `q̇_a` (m numbers) or null.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint_velocities: Option<Vec<Option<Vec<Real>>>>,
    /// Per agent: `ρ_a ≥ 0` or null.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub total_normal_multipliers: Option<Vec<Option<Real>>>,
    /// The agent limits the certificate leans on: `{"agent": name,
    /// "limit": "joint[1]"}`; empty when the contacts alone cannot hold.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub blocking_limits: Option<Vec<LimitOut>>,
}

/// One agent limit named in a solution.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LimitOut {
    /// The agent's name.
    pub agent: String,
    /// `max_total_normal_force` or `joint[j]`.
    pub limit: String,
}

/// One agent of an optimal solution.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AgentOut {
    /// The agent's name.
    pub name: String,
    /// `Σ n_i` over its contacts (N).
    pub total_normal_force: Real,
    /// `τ = Jᵀ f_a + bias` (N·m or N); null without a Jacobian.
    pub joint_torques: Option<Vec<Real>>,
    /// `max_j |τ_j| / max_j`; null without limits.
    pub joint_torque_usage: Option<Real>,
    /// The limits that hold with equality: `max_total_normal_force`, `joint[j]`.
    pub active_limits: Vec<String>,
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
    /// Per agent: the analytic allocation's joint torques (N·m, or N for a
    /// prismatic joint), null
    /// without a Jacobian; absent without agents (outer `None`), null
    /// where `status` is not `ok` (`Some(None)`), as the other fields.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint_torques: Option<Option<Vec<Option<Vec<Real>>>>>,
    /// The agent limits the analytic allocation breaks (`{"agent",
    /// "limit"}`); absent without agents, null where `status` is not `ok`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub broken_limits: Option<Option<Vec<LimitOut>>>,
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
    /// The verified certificate of infeasibility, when infeasible.
    pub escape_twist: Option<TwistOut>,
    /// Per agent (optimal only; else empty); absent without agents.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub agents: Option<Vec<AgentOut>>,
    /// For exactly three contacts.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub analytic: Option<AnalyticOut>,
    /// For a problem with a disturbance: the worst case over its loads
    /// (the fields above then describe that load's allocation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub worst_case: Option<WorstCaseOut>,
}

/// A wrench in the solution (N, N·m about the origin).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WrenchOut {
    /// Force (N).
    pub force: [Real; 3],
    /// Torque about the origin (N·m).
    pub torque: [Real; 3],
}

impl From<&Wrench> for WrenchOut {
    fn from(w: &Wrench) -> WrenchOut {
        WrenchOut {
            force: arr(&w.force),
            torque: arr(&w.torque),
        }
    }
}

/// A check of contact forces (`screwgrasp check --json`, the Python
/// package's `check_forces`): the verdict, and the [`ForceCheck`]'s numbers
/// beside it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CheckOut {
    /// Every relative violation at most `tolerance`.
    pub passes: bool,
    /// The relative tolerance of every test.
    pub tolerance: Real,
    /// Whether the balance was judged only to the rounding of forces that
    /// dwarf the load ([`ForceCheck::balance_to_rounding`]).
    pub balance_to_rounding: bool,
    /// The residual, the relative violations and the scales.
    #[serde(flatten)]
    pub check: ForceCheck,
}

impl CheckOut {
    /// The output of `check` judged with `tolerance`.
    pub fn of(check: &ForceCheck, tolerance: Real) -> CheckOut {
        CheckOut {
            passes: check.passes_within(tolerance),
            tolerance,
            balance_to_rounding: check.balance_to_rounding(),
            check: *check,
        }
    }
}

/// The worst case over a disturbance (the format's `worst_case`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorstCaseOut {
    /// The whole load `external_wrench + d` that attains the worst value,
    /// or cannot be held, or where the solver failed.
    pub load: WrenchOut,
    /// The worst optimal value over the set; null unless every load holds.
    pub objective_value: Option<Real>,
    /// Loads solved.
    pub loads_solved: usize,
    /// Loads not solved (skipped by a bound, or after a load that cannot
    /// be held); with `loads_solved`, the number of loads.
    pub loads_skipped: usize,
    /// Cone programs solved besides the loads: the worst load afresh
    /// (0 or 1; the bounds' linear programs are not counted).
    pub auxiliary_programs: usize,
}

fn arr(v: &Vector3) -> [Real; 3] {
    [v.x, v.y, v.z]
}

/// Agent limits by name.
fn limits_out(grasp: &Grasp, limits: &[(usize, AgentLimit)]) -> Vec<LimitOut> {
    limits
        .iter()
        .map(|(a, l)| LimitOut {
            agent: grasp.agents()[*a].name.clone(),
            limit: l.name(),
        })
        .collect()
}

impl AnalyticOut {
    fn from(result: Result<AnalyticComparison, AnalyticError>, grasp: &Grasp) -> AnalyticOut {
        let agents = !grasp.agents().is_empty();
        match result {
            Ok(c) => AnalyticOut {
                joint_torques: agents.then(|| Some(c.joint_torques.clone())),
                broken_limits: agents.then(|| Some(limits_out(grasp, &c.broken_limits))),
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
                joint_torques: agents.then_some(None),
                broken_limits: agents.then_some(None),
            },
        }
    }
}

impl SolutionOut {
    /// The solution of `problem` given its [`Answer`]: with a disturbance,
    /// the worst-case load's allocation (its analytic section against that
    /// load) and the `worst_case` object.
    pub fn of(problem: &Problem, answer: &Answer) -> SolutionOut {
        match answer {
            Answer::Single(a) => SolutionOut::new(problem, a),
            Answer::Worst(w) => {
                let at_load = Problem {
                    external: w.load,
                    ..problem.clone()
                };
                let mut s = SolutionOut::new(&at_load, &w.allocation);
                s.worst_case = Some(WorstCaseOut {
                    load: (&w.load).into(),
                    objective_value: w.value,
                    loads_solved: w.loads_solved,
                    loads_skipped: w.loads_skipped,
                    auxiliary_programs: w.auxiliary_programs,
                });
                s
            }
        }
    }

    /// The solution of `problem` given its allocation against
    /// `external_wrench` (no `worst_case`).
    pub fn new(problem: &Problem, a: &Allocation) -> SolutionOut {
        let optimum = a.optimum();
        let agents = !problem.grasp.agents().is_empty();
        SolutionOut {
            name: problem.name.clone(),
            status: a.status.name(),
            objective: a.objective.name(),
            objective_value: optimum.map(|o| o.objective_value),
            contacts: a
                .contacts()
                .iter()
                .map(|c| ContactOut {
                    force: arr(&c.force),
                    torsion: c.torsion,
                    normal_force: c.normal_force,
                    tangential_force: arr(&c.tangential_force),
                    friction_usage: c.friction_usage,
                })
                .collect(),
            residual: optimum.map(|o| o.residual),
            solver: SolverOut {
                iterations: a.solver.iterations,
                solve_time_s: a.solver.solve_time.as_secs_f64(),
                path: a.solver.path.name(),
                fallback: a.solver.path.fallback().map(|f| f.code()),
                attempts: a.solver.attempts,
                engine: a.solver.engine.name(),
                trouble: match &a.status {
                    Status::SolverFailure(t) => Some(t.to_string()),
                    _ => None,
                },
            },
            escape_twist: a.certificate().map(|c| {
                let motions = || (0..problem.grasp.agents().len()).map(|k| c.agents.get(k));
                TwistOut {
                    angular: arr(&c.twist.angular),
                    linear: arr(&c.twist.linear),
                    joint_velocities: agents.then(|| {
                        motions()
                            .map(|m| m.and_then(|m| m.joint_velocities.clone()))
                            .collect()
                    }),
                    total_normal_multipliers: agents.then(|| {
                        motions()
                            .map(|m| m.and_then(|m| m.total_normal_multiplier))
                            .collect()
                    }),
                    blocking_limits: agents.then(|| limits_out(&problem.grasp, &c.blocking)),
                }
            }),
            agents: agents.then(|| {
                optimum.map_or_else(Vec::new, |o| {
                    o.agents
                        .iter()
                        .zip(problem.grasp.agents())
                        .map(|(f, agent)| AgentOut {
                            name: agent.name.clone(),
                            total_normal_force: f.total_normal_force,
                            joint_torques: f.joint_torques.clone(),
                            joint_torque_usage: f.joint_torque_usage,
                            active_limits: f.active_limits.iter().map(AgentLimit::name).collect(),
                        })
                        .collect()
                })
            }),
            analytic: compare_with_analytic(
                &problem.grasp,
                &problem.external,
                problem.task.friction_margin,
                a,
            )
            .map(|r| AnalyticOut::from(r, &problem.grasp)),
            worst_case: None,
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

fn wrench_out(w: &Wrench) -> WrenchFileOut {
    WrenchFileOut {
        force: arr(&w.force),
        torque: arr(&w.torque),
    }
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
struct AgentFileOut {
    name: String,
    contacts: Vec<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_total_normal_force: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    contact_jacobian: Option<Vec<Vec<Real>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_joint_torque: Option<Vec<Real>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    joint_torque_bias: Option<Vec<Real>>,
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
    #[serde(skip_serializing_if = "Vec::is_empty")]
    agents: Vec<AgentFileOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    disturbance: Option<DisturbanceFileOut>,
}

/// A disturbance as written to a problem file.
#[derive(Serialize)]
#[serde(untagged)]
enum DisturbanceFileOut {
    Box {
        force_half_widths: [Real; 3],
        torque_half_widths: [Real; 3],
    },
    List {
        wrenches: Vec<WrenchFileOut>,
    },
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
        let agents = self
            .grasp
            .agents()
            .iter()
            .map(|a| {
                let j = a.joints.as_ref();
                AgentFileOut {
                    name: a.name.clone(),
                    contacts: a.contacts.clone(),
                    max_total_normal_force: a.max_total_normal_force,
                    contact_jacobian: j.map(|j| {
                        j.jacobian
                            .row_iter()
                            .map(|r| r.iter().copied().collect())
                            .collect()
                    }),
                    max_joint_torque: j.and_then(|j| j.max_torque.clone()),
                    joint_torque_bias: j
                        .filter(|j| j.bias.iter().any(|b| *b != 0.0))
                        .map(|j| j.bias.clone()),
                }
            })
            .collect();
        let out = ProblemFileOut {
            format: FORMAT_VERSION,
            name: self.name.clone(),
            contacts,
            external_wrench: wrench_out(&self.external),
            objective: self.task.objective.name(),
            friction_margin: self.task.friction_margin,
            object,
            agents,
            disturbance: self.disturbance.as_ref().map(|d| match d {
                Disturbance::Box {
                    force_half_widths,
                    torque_half_widths,
                } => DisturbanceFileOut::Box {
                    force_half_widths: arr(force_half_widths),
                    torque_half_widths: arr(torque_half_widths),
                },
                Disturbance::List(ws) => DisturbanceFileOut::List {
                    wrenches: ws.iter().map(wrench_out).collect(),
                },
            }),
        };
        serde_json::to_value(out).unwrap_or(serde_json::Value::Null)
    }
}

/// How one line of `screwgrasp batch` output ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LineStatus {
    /// `optimal`.
    Optimal = 0,
    /// `infeasible`.
    Infeasible = 1,
    /// `solver_failure`.
    SolverFailure = 2,
    /// `invalid_input`: the problem could not be read or validated.
    Invalid = 3,
}

impl LineStatus {
    /// Every status, in the order of their numbers.
    pub const ALL: [LineStatus; 4] = [
        LineStatus::Optimal,
        LineStatus::Infeasible,
        LineStatus::SolverFailure,
        LineStatus::Invalid,
    ];

    /// Its `status` in a line: `optimal`, `infeasible`, `solver_failure`,
    /// `invalid_input`.
    pub fn name(self) -> &'static str {
        match self {
            LineStatus::Optimal => "optimal",
            LineStatus::Infeasible => "infeasible",
            LineStatus::SolverFailure => "solver_failure",
            LineStatus::Invalid => "invalid_input",
        }
    }

    /// The status a line's `status` names, if it names one.
    pub fn of_name(name: &str) -> Option<LineStatus> {
        LineStatus::ALL.into_iter().find(|s| s.name() == name)
    }
}

#[derive(Serialize)]
struct Solved<'a> {
    file: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    line: Option<usize>,
    #[serde(flatten)]
    solution: SolutionOut,
}

#[derive(Serialize)]
struct Invalid<'a> {
    file: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    line: Option<usize>,
    status: &'static str,
    error: String,
}

/// One line of `screwgrasp batch` output (JSON, no newline): the solution of
/// `problem` (allocated with `settings`) with `file` and `line`
/// (1-based, for `.jsonl` input) in front, or for a problem that could not
/// be read (`Err`, the reason) or allocated, `"status": "invalid_input"`
/// and `error`. The command line and the Python package's batch functions
/// both write their lines with it.
pub fn solution_line(
    file: &str,
    line: Option<usize>,
    problem: Result<Problem, String>,
    settings: &Settings,
) -> (String, LineStatus) {
    let invalid = |error: String| {
        let l = Invalid {
            file,
            line,
            status: LineStatus::Invalid.name(),
            error,
        };
        (
            serde_json::to_string(&l).unwrap_or_default(),
            LineStatus::Invalid,
        )
    };
    let problem = match problem {
        Ok(p) => p,
        Err(e) => return invalid(e),
    };
    match problem.answer(&problem.task, settings) {
        Ok(answer) => {
            let kind = match answer.allocation().status {
                Status::Optimal(_) => LineStatus::Optimal,
                Status::Infeasible(_) => LineStatus::Infeasible,
                Status::SolverFailure(_) => LineStatus::SolverFailure,
            };
            let s = Solved {
                file,
                line,
                solution: SolutionOut::of(&problem, &answer),
            };
            (serde_json::to_string(&s).unwrap_or_default(), kind)
        }
        // The settings' `path: screw` that does not apply is named as such
        // (the problem itself is valid).
        Err(AllocateError::ScrewPathUnavailable(reason)) => invalid(format!(
            "path: screw: the screw path does not apply to this grasp: {reason}"
        )),
        Err(e) => invalid(e.to_string()),
    }
}
