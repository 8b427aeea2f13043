//! What comes out of an allocation: how it ended ([`Status`], which carries
//! its own payload), the forces, and what the solve cost.

use std::fmt;
use std::time::Duration;

use super::settings::Objective;
use crate::agent::AgentLimit;
use crate::closed_form::FrictionBasisError;
use crate::contact::Contact;
use crate::error::InputError;
use crate::math::{Real, Vector3};
use crate::spatial::Twist;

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

impl ContactForce {
    /// No force at all.
    pub const ZERO: ContactForce = ContactForce {
        force: Vector3::new(0.0, 0.0, 0.0),
        normal_force: 0.0,
        tangential_force: Vector3::new(0.0, 0.0, 0.0),
        torsion: 0.0,
        friction_usage: 0.0,
    };

    /// The force `force` (N, object frame, applied by the finger to the
    /// object) and torsion `torsion` (N·m about the inward normal) at
    /// `contact`, split into its normal and tangential parts, with the
    /// friction usage under `friction_margin`: above 1 outside the cone,
    /// infinite where the ratio is unbounded (a tangential force with no
    /// positive normal one, or without friction), 0 with no tangential
    /// force or torsion (a pulling normal force is a bound's matter). For
    /// forces that come from elsewhere (a simulator, another solver) to go
    /// to [`crate::allocate::check_forces`].
    pub fn at(
        contact: &Contact,
        force: Vector3,
        torsion: Real,
        friction_margin: Real,
    ) -> ContactForce {
        let nu = contact.normal.into_inner();
        let normal_force = force.dot(&nu);
        let tangential_force = force - nu * normal_force;
        ContactForce {
            force,
            normal_force,
            tangential_force,
            torsion,
            friction_usage: contact
                .model
                .friction_usage(
                    normal_force,
                    tangential_force.norm(),
                    torsion,
                    friction_margin,
                )
                .unwrap_or(Real::INFINITY),
        }
    }
}

/// One agent at an optimum, recomputed from the returned SI forces.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentForces {
    /// `Σ n_i` over its contacts (N).
    pub total_normal_force: Real,
    /// `τ = Jᵀ f_a + bias` (N·m, or N for a prismatic joint); `None`
    /// without a joint model.
    pub joint_torques: Option<Vec<Real>>,
    /// `max_j |τ_j| / max_joint_torque_j`, at most 1; `None` without limits.
    pub joint_torque_usage: Option<Real>,
    /// The limits that hold with equality, within the check's tolerance
    /// ([`crate::allocate::CONE_TOL`] of the force scale, times the joint's
    /// Jacobian column norm for a joint; a limit's scale is at most 1000
    /// times the limit itself, so a tiny limit is held to 1e-6 of itself).
    pub active_limits: Vec<AgentLimit>,
}

/// A verified optimum.
#[derive(Clone, Debug, PartialEq)]
pub struct Optimum {
    /// Per contact, in the grasp's order.
    pub contacts: Vec<ContactForce>,
    /// The objective at the optimum (N, or N² for `min_force_norm`).
    pub objective_value: Real,
    /// The largest absolute component of `Σ w_i + w_ext` (N or N·m, torques
    /// about the origin), recomputed from the returned forces.
    pub residual: Real,
    /// Per agent of the grasp, in its order (empty without agents).
    pub agents: Vec<AgentForces>,
}

/// What a certificate of infeasibility does with one agent: the velocities
/// of its joints, and the multiplier of its total normal force.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AgentMotion {
    /// `q̇_a` (rad/s or m/s, one per joint), in the twist's normalisation;
    /// `None` (zero) when its joints play no part.
    pub joint_velocities: Option<Vec<Real>>,
    /// `ρ_a ≥ 0` (W per N: a speed), weighing its total normal force;
    /// `None` (zero) when that limit plays no part.
    pub total_normal_multiplier: Option<Real>,
}

/// A verified certificate that no admissible contact forces hold the object.
///
/// It is a proof, not a prediction of motion: moving the object with
/// [`Certificate::twist`] (and the agents' joints with their
/// [`AgentMotion::joint_velocities`]), the world's wrench would put in
/// more power than every admissible contact force and every agent's
/// limits can take out (Farkas' lemma, checked by
/// [`crate::allocate::check_certificate`]). The direction the object would
/// actually slip is not determined by statics; and where an agent's limit
/// takes part, the object need not move at all: the agent cannot make the
/// forces.
#[derive(Clone, Debug, PartialEq)]
pub struct Certificate {
    /// The twist (ω ; v(o)), normalised so that `|v(c)|² + |ω L|² = 1` at
    /// the contacts' centroid `c` with the problem's length scale `L`
    /// (without agent terms; with them, the same scale as those terms).
    pub twist: Twist,
    /// Per agent of the grasp, in its order (empty: none take part).
    pub agents: Vec<AgentMotion>,
    /// The agents' limits the certificate leans on, as `(agent index,
    /// limit)`: those whose term is at least 1e-6 of the load's power.
    /// Empty when the contacts alone cannot hold the load.
    pub blocking: Vec<(usize, AgentLimit)>,
}

impl Certificate {
    /// A certificate of a twist alone (no agent terms).
    pub fn of_twist(twist: Twist) -> Certificate {
        Certificate {
            twist,
            agents: Vec::new(),
            blocking: Vec::new(),
        }
    }
}

/// How a solve ended. Each case carries what it found, so the status
/// cannot disagree with the answer.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// Optimal contact forces were found and verified.
    Optimal(Optimum),
    /// No admissible contact forces can hold the object: proven by a
    /// verified certificate.
    Infeasible(Certificate),
    /// The solver could not conclude, and why.
    SolverFailure(SolverTrouble),
}

impl Status {
    /// `optimal`, `infeasible` or `solver_failure`, as in the solution format.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Optimal(_) => "optimal",
            Status::Infeasible(_) => "infeasible",
            Status::SolverFailure(_) => "solver_failure",
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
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
    /// The structured method did not conclude and the settings allow no
    /// other engine.
    NotConcluded,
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
            SolverTrouble::NotConcluded => {
                f.write_str("our interior-point method did not conclude (clarabel not allowed)")
            }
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
    /// A soft finger's torsional coefficient `γ'` reaches past the

    /// the map's torsion columns grow like `γ' / spread`, too large for an
    /// accurate answer.
    TorsionBeyondSpread {
        /// Which contact (0-based).
        contact: usize,
        /// Its `γ'` over the spread.
        reach: Real,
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
            Fallback::TorsionBeyondSpread { contact, reach } => write!(
                f,
                "contact {contact}'s torsional coefficient is {reach:.1e} times the contacts' spread"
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
            Fallback::TorsionBeyondSpread { .. } => "torsion_beyond_spread",
            Fallback::ScrewPathFailed => "screw_path_failed",
        }
    }
}

/// Which formulation produced the answer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Path {
    /// The general path (any number of contacts).
    General,
    /// The three-contact screw path.
    Screw,
    /// The general path, for a three-contact grasp the screw path could not
    /// take, and why.
    GeneralFallback(Fallback),
    /// No program was solved: the external wrench is zero and no contact
    /// has a lower bound, so zero contact forces are the exact optimum of
    /// every objective.
    ZeroLoad,
    /// No program was solved: every contact is at one point and the load's
    /// torque there has a part no torsion can make; that part is the exact
    /// certificate.
    CoincidentContacts,
}

impl Path {
    /// `general`, `screw`, `zero_load` or `coincident_contacts`: the
    /// formulation that ran.
    pub fn name(&self) -> &'static str {
        match self {
            Path::Screw => "screw",
            Path::General | Path::GeneralFallback(_) => "general",
            Path::ZeroLoad => "zero_load",
            Path::CoincidentContacts => "coincident_contacts",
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

/// Which solver produced the answer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Engine {
    /// None: the answer is exact without a solver (zero load, coincident
    /// contacts), or no solver concluded.
    #[default]
    None,
    /// Our own interior-point method.
    Structured,
    /// clarabel.
    Clarabel,
}

impl Engine {
    /// `none`, `structured` or `clarabel`.
    pub fn name(&self) -> &'static str {
        match self {
            Engine::None => "none",
            Engine::Structured => "structured",
            Engine::Clarabel => "clarabel",
        }
    }
}

/// What a solve cost, and which formulation and solver answered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverInfo {
    /// Which formulation produced the answer.
    pub path: Path,
    /// Which solver produced it.
    pub engine: Engine,
    /// Interior-point iterations, summed over every solver run.
    pub iterations: u32,
    /// Solver runs, of every engine: 1 normally; more when our method
    /// handed over to clarabel, when clarabel needed its robust settings or
    /// a cleaner certificate, or when the other formulation took over; 0
    /// when nothing was solved.
    pub attempts: u32,
    /// Wall time of the whole allocation: setup, solve, polish and checks.
    pub solve_time: Duration,
}

/// The result of an allocation.
#[derive(Clone, Debug, PartialEq)]
pub struct Allocation {
    /// How the solve ended, with its forces, certificate or trouble.
    pub status: Status,
    /// The objective that was minimised.
    pub objective: Objective,
    /// What the solve cost.
    pub solver: SolverInfo,
}

impl Allocation {
    /// The optimum, if the status is optimal.
    pub fn optimum(&self) -> Option<&Optimum> {
        match &self.status {
            Status::Optimal(o) => Some(o),
            _ => None,
        }
    }

    /// Whether the status is optimal.
    pub fn is_optimal(&self) -> bool {
        self.optimum().is_some()
    }

    /// The certificate, if infeasible.
    pub fn certificate(&self) -> Option<&Certificate> {
        match &self.status {
            Status::Infeasible(c) => Some(c),
            _ => None,
        }
    }

    /// The trouble, if the solver failed.
    pub fn trouble(&self) -> Option<SolverTrouble> {
        match &self.status {
            Status::SolverFailure(t) => Some(*t),
            _ => None,
        }
    }

    /// The per-contact forces (empty unless optimal).
    pub fn contacts(&self) -> &[ContactForce] {
        self.optimum().map_or(&[], |o| &o.contacts)
    }

    /// The normal forces (N), one per contact (empty unless optimal).
    pub fn normal_forces(&self) -> Vec<Real> {
        self.contacts().iter().map(|c| c.normal_force).collect()
    }

    /// The sum of the normal forces (N), when optimal.
    pub fn normal_sum(&self) -> Option<Real> {
        self.optimum()
            .map(|o| o.contacts.iter().map(|c| c.normal_force).sum())
    }

    /// The objective's value, when optimal.
    pub fn objective_value(&self) -> Option<Real> {
        self.optimum().map(|o| o.objective_value)
    }
}

/// Why an allocation could not even start.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AllocateError {
    /// Invalid input (a wrench out of range, a margin outside `[0, 1)`).
    #[error("{0}")]
    Input(#[from] InputError),
    /// [`super::PathChoice::Screw`] on a grasp the screw path cannot take.
    #[error("the screw path does not apply to this grasp: {0}")]
    ScrewPathUnavailable(Fallback),
}
