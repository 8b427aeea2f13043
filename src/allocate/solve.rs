//! Calling clarabel: the settings, and the ladder from fast to robust.
//!
//! # Settings, by measurement
//!
//! Measured with `cargo bench --bench clarabel_settings` (which also
//! prints the accuracy of each candidate) on seeded random grasps:
//! 3 to 64 contacts on spheres, boxes, cylinders and ellipsoids, every
//! model and objective, millimetre to kilometre scales, near-singular
//! ones included. The numbers are in that bench's header and in the
//! README; the choice:
//!
//! - `verbose = false`: printing costs time and allocations.
//! - `presolve_enable = false`: it never triggers on these cones, and data
//!   updates (the reusable allocator) need it off.
//! - `iterative_refinement_enable = false` and
//!   `static_regularization_enable = false` for the first attempt: together
//!   a third faster at the same iteration counts, and on the scaled problem
//!   every answer still passed the independent check. Where one does not
//!   (or clarabel stops early), the second attempt uses clarabel's own
//!   defaults with refinement and regularisation on.
//! - Tolerances: `tol_feas = tol_gap_abs = tol_gap_rel = 1e-9` on the
//!   scaled problem, one decade tighter than the defaults: it costs about
//!   one iteration and gives the headroom the independent check needs
//!   (equilibrium and cones to 1e-9 of the load).
//! - `equilibrate_enable` stays on: after our own scaling it changes
//!   little, but it is what rescues the rare badly scaled friction
//!   coefficient (μ = 5 beside μ = 0.01).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::types::{ContactForce, SolverTrouble, Twist};
use crate::math::Real;

/// A cone program in clarabel's standard form:
/// minimise `½ xᵀ P x + qᵀ x` subject to `A x + s = b`, `s ∈ cones`.
#[derive(Clone, Debug)]
pub(crate) struct ConeProgram {
    pub p: CscMatrix<Real>,
    pub q: Vec<Real>,
    /// `Σ n` as a linear objective: what certificates are re-derived with.
    pub q_linear: Vec<Real>,
    pub a: CscMatrix<Real>,
    pub b: Vec<Real>,
    pub cones: Vec<SupportedConeT<Real>>,
}

/// Builds a CSC matrix column by column, rows increasing within a column.
/// Every pushed entry is kept, zero or not, so that the pattern depends on
/// the structure alone (clarabel's data updates need that).
pub(crate) struct CscBuilder {
    rows: usize,
    colptr: Vec<usize>,
    rowval: Vec<usize>,
    nzval: Vec<Real>,
}

impl CscBuilder {
    pub(crate) fn new(rows: usize, cols: usize, nnz: usize) -> CscBuilder {
        CscBuilder {
            rows,
            colptr: Vec::with_capacity(cols + 1),
            rowval: Vec::with_capacity(nnz),
            nzval: Vec::with_capacity(nnz),
        }
    }

    /// Starts the next column.
    pub(crate) fn column(&mut self) {
        self.colptr.push(self.rowval.len());
    }

    /// Adds an entry to the current column.
    pub(crate) fn push(&mut self, row: usize, value: Real) {
        self.rowval.push(row);
        self.nzval.push(value);
    }

    pub(crate) fn finish(mut self) -> CscMatrix<Real> {
        let cols = self.colptr.len();
        self.colptr.push(self.rowval.len());
        CscMatrix::new(self.rows, cols, self.colptr, self.rowval, self.nzval)
    }
}

impl ConeProgram {
    /// Whether the objective has a quadratic term.
    pub(crate) fn is_quadratic(&self) -> bool {
        self.p.nzval.iter().any(|v| *v != 0.0)
    }

    /// The same constraints with the linear objective `q_linear`, for a
    /// clean infeasibility certificate.
    fn linear(&self) -> ConeProgram {
        let n = self.q.len();
        ConeProgram {
            p: CscMatrix::zeros((n, n)),
            q: self.q_linear.clone(),
            q_linear: self.q_linear.clone(),
            a: self.a.clone(),
            b: self.b.clone(),
            cones: self.cones.clone(),
        }
    }
}

/// What clarabel said, before any check of ours.
#[derive(Clone, Debug)]
pub(crate) enum Outcome {
    /// Solved: the primal point `x`; `almost` when only to clarabel's
    /// reduced tolerances.
    Solved { x: Vec<Real>, almost: bool },
    /// Primal infeasible: the certificate `z`; `almost` as above.
    Infeasible { z: Vec<Real>, almost: bool },
    /// Anything else.
    Trouble(SolverTrouble),
}

/// Our judgement of an outcome.
#[derive(Clone, Debug)]
pub(crate) enum Verdict {
    /// Verified contact forces and their equilibrium residual (SI).
    Optimal {
        contacts: Vec<ContactForce>,
        residual: Real,
    },
    /// A verified escape twist.
    Infeasible(Twist),
    /// No conclusion.
    Trouble(SolverTrouble),
}

impl Verdict {
    pub(crate) fn is_conclusive(&self) -> bool {
        !matches!(self, Verdict::Trouble(_))
    }
}

/// A finished run: the verdict and what it cost.
#[derive(Clone, Debug)]
pub(crate) struct Run {
    pub verdict: Verdict,
    pub iterations: u32,
    pub attempts: u32,
}

/// The duality-gap tolerance: 1e-9 for linear objectives; 1e-12 for the
/// quadratic one, whose optimum is unique but pinned only to about the
/// square root of the gap (1e-9 left forces off by 3e-5 relative; 1e-12
/// brings them to 1e-9 for about two more iterations).
fn gap_tolerance(quadratic: bool) -> Real {
    if quadratic { 1e-12 } else { 1e-9 }
}

/// Settings for the first, fast attempt (see the module documentation).
pub(crate) fn fast_settings(max_iter: u32, quadratic: bool) -> DefaultSettings<Real> {
    DefaultSettings {
        verbose: false,
        presolve_enable: false,
        iterative_refinement_enable: false,
        static_regularization_enable: false,
        tol_feas: 1e-9,
        tol_gap_abs: gap_tolerance(quadratic),
        tol_gap_rel: gap_tolerance(quadratic),
        max_iter,
        ..DefaultSettings::default()
    }
}

/// Settings for the second, robust attempt: clarabel's defaults (refinement
/// and regularisation on) with the same tolerances.
pub(crate) fn robust_settings(max_iter: u32, quadratic: bool) -> DefaultSettings<Real> {
    DefaultSettings {
        verbose: false,
        presolve_enable: false,
        tol_feas: 1e-9,
        tol_gap_abs: gap_tolerance(quadratic),
        tol_gap_rel: gap_tolerance(quadratic),
        max_iter: max_iter.saturating_mul(2),
        ..DefaultSettings::default()
    }
}

/// Reads a finished solver's status and solution.
pub(crate) fn outcome_of(solver: &DefaultSolver<Real>) -> Outcome {
    let s = &solver.solution;
    match s.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Outcome::Solved {
            x: s.x.clone(),
            almost: s.status == SolverStatus::AlmostSolved,
        },
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Outcome::Infeasible {
                z: s.z.clone(),
                almost: s.status == SolverStatus::AlmostPrimalInfeasible,
            }
        }
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
            Outcome::Trouble(SolverTrouble::UnboundedObjective)
        }
        SolverStatus::MaxIterations => Outcome::Trouble(SolverTrouble::MaxIterations),
        SolverStatus::MaxTime => Outcome::Trouble(SolverTrouble::MaxTime),
        SolverStatus::InsufficientProgress => Outcome::Trouble(SolverTrouble::InsufficientProgress),
        SolverStatus::NumericalError
        | SolverStatus::Unsolved
        | SolverStatus::CallbackTerminated => Outcome::Trouble(SolverTrouble::NumericalError),
    }
}

/// Builds a solver for `program` and solves it once.
pub(crate) fn run_once(program: &ConeProgram, settings: DefaultSettings<Real>) -> (Outcome, u32) {
    match DefaultSolver::new(
        &program.p,
        &program.q,
        &program.a,
        &program.b,
        &program.cones,
        settings,
    ) {
        Ok(mut solver) => {
            solver.solve();
            (outcome_of(&solver), solver.solution.iterations)
        }
        Err(_) => (Outcome::Trouble(SolverTrouble::NumericalError), 0),
    }
}

impl Outcome {
    pub(crate) fn is_almost(&self) -> bool {
        matches!(
            self,
            Outcome::Solved { almost: true, .. } | Outcome::Infeasible { almost: true, .. }
        )
    }
}

/// Solves with the fast settings, and as needed once more with the robust
/// ones. `judge` turns an outcome into a verdict.
///
/// A rung is conclusive when clarabel met its full tolerances and the
/// judge verified the answer (or, on the robust rung, its reduced ones).
/// Where a rung claims infeasibility with a certificate that does not
/// verify (a quadratic objective blurs certificates to about 1e-7), the
/// constraints are solved once more with the linear objective `Σ n`, whose
/// certificates are clean, and only a verified infeasibility is taken
/// from that.
pub(crate) fn run_ladder(
    program: &ConeProgram,
    max_iter: u32,
    judge: impl Fn(&Outcome) -> Verdict,
) -> Run {
    let (outcome, iterations) = run_once(program, fast_settings(max_iter, program.is_quadratic()));
    let mut run = Run {
        verdict: judge(&outcome),
        iterations,
        attempts: 1,
    };
    if !outcome.is_almost() && run.verdict.is_conclusive() {
        return run;
    }
    let verdict = run.verdict.clone();
    if certify(
        program, &outcome, &verdict, max_iter, false, &judge, &mut run,
    ) {
        return run;
    }
    retry(program, max_iter, judge, run.iterations)
}

/// Re-solves the constraints with the linear objective after an unverified
/// infeasibility claim; true (and `run` updated) when that proves it.
fn certify(
    program: &ConeProgram,
    outcome: &Outcome,
    verdict: &Verdict,
    max_iter: u32,
    robust: bool,
    judge: &impl Fn(&Outcome) -> Verdict,
    run: &mut Run,
) -> bool {
    let claimed =
        matches!(outcome, Outcome::Infeasible { .. }) && !matches!(verdict, Verdict::Infeasible(_));
    if !claimed {
        return false;
    }
    let settings = if robust {
        robust_settings(max_iter, false)
    } else {
        fast_settings(max_iter, false)
    };
    let (second, iterations) = run_once(&program.linear(), settings);
    run.iterations += iterations;
    run.attempts += 1;
    if let Outcome::Infeasible { .. } = second {
        let verdict = judge(&second);
        if matches!(verdict, Verdict::Infeasible(_)) {
            run.verdict = verdict;
            return true;
        }
    }
    false
}

/// The robust attempt after earlier ones that cost `spent` iterations.
pub(crate) fn retry(
    program: &ConeProgram,
    max_iter: u32,
    judge: impl Fn(&Outcome) -> Verdict,
    spent: u32,
) -> Run {
    let (outcome, iterations) =
        run_once(program, robust_settings(max_iter, program.is_quadratic()));
    let mut run = Run {
        verdict: judge(&outcome),
        iterations: spent + iterations,
        attempts: 2,
    };
    let verdict = run.verdict.clone();
    certify(
        program, &outcome, &verdict, max_iter, true, &judge, &mut run,
    );
    run
}
