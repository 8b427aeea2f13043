//! What goes into an allocation and what comes out.

use std::fmt;
use std::time::Duration;

use crate::closed_form::FrictionBasisError;
use crate::error::InputError;
use crate::math::{Real, Vector3};
use crate::screw::Screw;

/// A twist `(ω ; v(o))`: angular velocity (rad/s) and the velocity (m/s) of
/// the body point at the object-frame origin, as a [`Screw`]
/// (`resultant` = ω, `moment` = v(o)). Its Klein form with a wrench,
/// `[w | T] = f · v(o) + m · ω`, is the power.
pub type Twist = Screw;

/// What to minimise. (De)serialises as its name in the problem format.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// The sum of the normal forces `Σ n_i` (N): the least total squeeze.
    #[default]
    MinNormalSum,
    /// The largest normal force `max n_i` (N): the least peak finger load.
    MinMaxNormal,
    /// `Σ ‖f_i‖²` (N²), the squared contact force magnitudes (torsions are
    /// not part of it): a quadratic objective with a unique optimum.
    MinForceNorm,
}

impl Objective {
    /// Every objective, in documentation order.
    pub const ALL: [Objective; 3] = [
        Objective::MinNormalSum,
        Objective::MinMaxNormal,
        Objective::MinForceNorm,
    ];

    /// The name in the problem format.
    pub fn name(&self) -> &'static str {
        match self {
            Objective::MinNormalSum => "min_normal_sum",
            Objective::MinMaxNormal => "min_max_normal",
            Objective::MinForceNorm => "min_force_norm",
        }
    }

    /// The objective named `name` in the problem format.
    pub fn from_name(name: &str) -> Option<Objective> {
        Objective::ALL.into_iter().find(|o| o.name() == name)
    }
}

impl fmt::Display for Objective {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which formulation to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PathChoice {
    /// The screw path where it applies (three point or soft contacts with a
    /// well-conditioned §5 basis), the general path otherwise.
    #[default]
    Auto,
    /// The screw path; an error where it does not apply.
    Screw,
    /// The general path.
    General,
}

impl PathChoice {
    /// The name used on the command line (`auto`, `screw`, `general`).
    pub fn name(&self) -> &'static str {
        match self {
            PathChoice::Auto => "auto",
            PathChoice::Screw => "screw",
            PathChoice::General => "general",
        }
    }
}

/// Settings of an allocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// What to minimise.
    pub objective: Objective,
    /// The friction margin `s ∈ [0, 1)`: every friction limit (μ and γ) is
    /// used at `(1 − s)` of its value.
    pub friction_margin: Real,
    /// Which formulation to use.
    pub path: PathChoice,
    /// The interior-point iteration limit per attempt (clarabel's
    /// `max_iter`); the measured need is 7 to 12.
    pub max_iterations: u32,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            objective: Objective::MinNormalSum,
            friction_margin: 0.0,
            path: PathChoice::Auto,
            max_iterations: 100,
        }
    }
}

impl Settings {
    /// Checks the fields; errors name them as the problem format does.
    pub fn validate(&self) -> Result<(), InputError> {
        let s = self.friction_margin;
        if !(s.is_finite() && (0.0..1.0).contains(&s)) {
            return Err(InputError::new(
                "friction_margin",
                format!("must be in [0, 1), got {s}"),
            ));
        }
        if self.max_iterations == 0 {
            return Err(InputError::new("max_iterations", "must be at least 1"));
        }
        Ok(())
    }

    /// The same settings with another objective.
    pub fn with_objective(self, objective: Objective) -> Settings {
        Settings { objective, ..self }
    }

    /// The same settings with another path choice.
    pub fn with_path(self, path: PathChoice) -> Settings {
        Settings { path, ..self }
    }

    /// The same settings with another friction margin.
    pub fn with_friction_margin(self, friction_margin: Real) -> Settings {
        Settings {
            friction_margin,
            ..self
        }
    }
}

/// Why the screw path was not used for a three-contact grasp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fallback {
    /// The screw path needs exactly three contacts.
    ContactCount {
        /// How many the grasp has.
        count: usize,
    },
    /// A contact is frictionless or has μ = 0: the §5 map would need
    /// tangential forces it cannot carry.
    NoFrictionAtContact {
        /// Which contact (0-based).
        contact: usize,
    },
    /// The §5 basis does not exist (the planar tripod has coplanar normals).
    SingularBasis(FrictionBasisError),
    /// The basis exists but is too close to singular for an accurate answer.
    IllConditioned {
        /// [`crate::closed_form::FrictionBasis::conditioning`].
        conditioning: Real,
    },
    /// The screw path ran into solver trouble; the general path took over.
    ScrewPathFailed,
}

impl fmt::Display for Fallback {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fallback::ContactCount { count } => write!(
                f,
                "the screw path needs exactly three contacts, the grasp has {count}"
            ),
            Fallback::NoFrictionAtContact { contact } => {
                write!(f, "contact {contact} has no friction")
            }
            Fallback::SingularBasis(e) => write!(f, "{e}"),
            Fallback::IllConditioned { conditioning } => write!(
                f,
                "the section 5 basis is ill-conditioned (conditioning {conditioning:.1e})"
            ),
            Fallback::ScrewPathFailed => f.write_str("the screw path ran into solver trouble"),
        }
    }
}

impl Fallback {
    /// A short machine-readable code (`no_friction`, `coplanar_normals`, ...).
    pub fn code(&self) -> &'static str {
        match self {
            Fallback::ContactCount { .. } => "contact_count",
            Fallback::NoFrictionAtContact { .. } => "no_friction",
            Fallback::SingularBasis(e) => e.code(),
            Fallback::IllConditioned { .. } => "ill_conditioned",
            Fallback::ScrewPathFailed => "screw_path_failed",
        }
    }
}

/// Which formulation produced the answer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Path {
    /// The general path (any number of contacts).
    General,
    /// The three-contact screw path. Its program (3 to 7 variables) is
    /// solved first by a small dense interior-point method (module
    /// `dense_ipm`, far below clarabel's per-solve overhead) and by clarabel
    /// whenever that does not converge (infeasible problems, for one).
    Screw,
    /// The general path, for a three-contact grasp the screw path could not
    /// take, and why.
    GeneralFallback(Fallback),
    /// No program was solved: the external wrench is zero and no contact
    /// has a lower bound, so zero contact forces are the exact optimum of
    /// every objective.
    ZeroLoad,
}

impl Path {
    /// `general`, `screw` or `zero_load`: the formulation that ran.
    pub fn name(&self) -> &'static str {
        match self {
            Path::Screw => "screw",
            Path::General | Path::GeneralFallback(_) => "general",
            Path::ZeroLoad => "zero_load",
        }
    }

    /// Why the screw path was not used, if it was not for three contacts.
    pub fn fallback(&self) -> Option<Fallback> {
        match self {
            Path::GeneralFallback(f) => Some(*f),
            _ => None,
        }
    }
}

/// What kind of solver trouble ended a solve without an answer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SolverTrouble {
    /// The iteration limit was reached.
    MaxIterations,
    /// The time limit was reached.
    MaxTime,
    /// The solver's linear algebra failed.
    NumericalError,
    /// The solver stopped making progress.
    InsufficientProgress,
    /// The solver claimed a solution that failed the independent check
    /// (equilibrium or cones off by more than the tolerance).
    UnverifiedSolution {
        /// The worst relative violation found.
        violation: Real,
    },
    /// The solver claimed infeasibility, but its certificate did not verify.
    UnverifiedInfeasibility,
    /// The solver reported dual infeasibility (an unbounded objective),
    /// which this problem class cannot have.
    UnboundedObjective,
}

impl fmt::Display for SolverTrouble {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SolverTrouble::MaxIterations => f.write_str("iteration limit reached"),
            SolverTrouble::MaxTime => f.write_str("time limit reached"),
            SolverTrouble::NumericalError => f.write_str("numerical error in the solver"),
            SolverTrouble::InsufficientProgress => {
                f.write_str("the solver made insufficient progress")
            }
            SolverTrouble::UnverifiedSolution { violation } => write!(
                f,
                "the solver's answer failed the independent check (violation {violation:.1e})"
            ),
            SolverTrouble::UnverifiedInfeasibility => {
                f.write_str("the solver's infeasibility certificate did not verify")
            }
            SolverTrouble::UnboundedObjective => {
                f.write_str("the solver reported an unbounded objective")
            }
        }
    }
}

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// Optimal contact forces were found and verified.
    Optimal,
    /// No admissible contact forces can hold the object: proven by a
    /// verified certificate, [`Allocation::escape`].
    Infeasible,
    /// The solver could not conclude ([`Allocation::trouble`] says why).
    SolverFailure,
}

impl Status {
    /// `optimal`, `infeasible` or `solver_failure`, as in the solution format.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Optimal => "optimal",
            Status::Infeasible => "infeasible",
            Status::SolverFailure => "solver_failure",
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The force at one contact, object frame, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForce {
    /// `f_i = n_i ν_i + t_i` (N), applied by the finger to the object.
    pub force: Vector3,
    /// `n_i` (N), along the inward normal.
    pub normal_force: Real,
    /// `t_i` (N), perpendicular to the normal.
    pub tangential_force: Vector3,
    /// `τ_i` (N·m) about the inward normal (0 unless soft).
    pub torsion: Real,
    /// How much of the (margin-reduced) friction limit is used, 0 to 1:
    /// `‖t‖ / ((1 − s) μ n)` for a point contact, the elliptic ratio for a
    /// soft finger, 0 for a frictionless contact or one that carries no load.
    pub friction_usage: Real,
}

/// The result of an allocation.
#[derive(Clone, Debug, PartialEq)]
pub struct Allocation {
    /// How the solve ended.
    pub status: Status,
    /// The objective that was minimised.
    pub objective: Objective,
    /// Per contact, in the grasp's order; empty unless optimal.
    pub contacts: Vec<ContactForce>,
    /// The objective at the solution (N, or N² for `min_force_norm`);
    /// `None` unless optimal.
    pub objective_value: Option<Real>,
    /// The largest absolute component of `Σ w_i + w_ext` (N or N·m, torques
    /// about the origin), recomputed from the returned forces; `None`
    /// unless optimal.
    pub residual: Option<Real>,
    /// When infeasible: the twist along which the object escapes (unit in
    /// the sense of [`crate::allocate::check_certificate`]). The world's
    /// wrench does positive power along it while no admissible contact
    /// force can do enough negative power to stop it.
    pub escape: Option<Twist>,
    /// When the solver failed: why.
    pub trouble: Option<SolverTrouble>,
    /// Interior-point iterations, summed over attempts.
    pub iterations: u32,
    /// Solver runs: 1 normally (clarabel's, or on the screw path the dense
    /// method's); more when an answer needed clarabel after the dense
    /// method, clarabel's robust settings or a cleaner infeasibility
    /// certificate; 0 when nothing was solved.
    pub attempts: u32,
    /// Wall time of the whole allocation: setup, solve and checks.
    pub solve_time: Duration,
    /// Which formulation produced the answer.
    pub path: Path,
}

impl Allocation {
    /// The normal forces (N), one per contact; empty unless optimal.
    pub fn normal_forces(&self) -> Vec<Real> {
        self.contacts.iter().map(|c| c.normal_force).collect()
    }

    /// The sum of the normal forces (N); `None` unless optimal.
    pub fn normal_sum(&self) -> Option<Real> {
        (self.status == Status::Optimal).then(|| self.contacts.iter().map(|c| c.normal_force).sum())
    }
}
