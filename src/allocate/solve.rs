//! Calling clarabel: the settings, and the ladder from fast to robust.
//!
//! # Settings, by measurement
//!
//! `cargo bench --bench clarabel_settings` solves 75 problems (3 to 64
//! contacts, every shape, model and objective, with and without bounds, in
//! millimetres and millinewtons, metres and newtons, kilometres and
//! meganewtons, plus nearly planar tripods with μ from 0.01 to 5) with each
//! candidate on the general path, and prints how many clarabel solved to
//! full accuracy, the mean iterations, the worst violation of its raw and of
//! the polished answer, and the worst objective error against a 1e-12
//! solve. Measured on this 2-core machine (batch times are medians; the
//! machine is noisy, ±10 %):
//!
//! | settings (all: verbose, presolve off) | solved | iterations | raw worst | objective error | batch |
//! |---|---|---|---|---|---|
//! | clarabel defaults | 65/75 | 10.37 | 2.6e-7 | 6.3e-7 | 35.2 ms |
//! | iterative refinement off | 65/75 | 10.37 | 2.6e-7 | 6.3e-7 | 24.2 ms |
//! | static regularisation off | 65/75 | 10.37 | 2.6e-7 | 6.3e-7 | 27.7 ms |
//! | both off | 64/75 | 10.27 | 2.6e-7 | 6.3e-7 | 23.2 ms |
//! | both off, tolerances 1e-9 | 64/75 | 10.95 | 1.0e-8 | 7.2e-9 | 24.3 ms |
//! | both off, tolerances 1e-10 | 62/75 | 11.68 | 2.6e-9 | 6.2e-9 | 25.4 ms |
//! | both off, no equilibration | 65/75 | 9.43 | 7.3e-8 | 2.4e-7 | 20.9 ms |
//! | both off, tolerances 1e-9, no equilibration (chosen) | 65/75 | 10.21 | 3.5e-9 | 7.6e-9 | |
//!
//! (The ten unsolved are infeasible problems; every polished answer was
//! within 1.1e-15 of feasibility.) The choice:
//!
//! - `verbose = false`, `presolve_enable = false` (presolve never triggers
//!   on these cones, and the reusable allocator's data updates need it off).
//! - `iterative_refinement_enable = false`, `static_regularization_enable =
//!   false`: together a third faster at the same iteration counts.
//! - `equilibrate_enable = false` for the wrench-space program: fewer
//!   iterations, and it avoided the stalls (reduced accuracy) equilibration
//!   caused on some three-contact grasps; our own scaling already brings the
//!   data to order one. The other forms keep it on: on the screw path it
//!   saved an iteration in nine (7.81 against 8.81 on the bench's 16
//!   three-contact grasps, with its 1e-8 tolerances).
//! - Tolerances per form (see [`tolerances`]): 1e-9 in wrench space, whose
//!   forces are its dual variables (at clarabel's default 1e-8 their
//!   objective was off by up to 6e-7).
//!
//! When the first attempt does not conclude, the robust attempt uses
//! clarabel's defaults (refinement, regularisation, equilibration on) with
//! the same tolerances and twice the iterations.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::types::{ContactForce, SolverTrouble, Twist};
use crate::math::Real;

/// A cone program in clarabel's standard form:
/// minimise `½ xᵀ P x + qᵀ x` subject to `A x + s = b`, `s ∈ cones`.
#[derive(Clone, Debug)]
pub(crate) struct ConeProgram {
    /// Which formulation this is (the settings depend on it).
    pub form: Form,
    pub p: CscMatrix<Real>,
    pub q: Vec<Real>,
    /// `Σ n` as a linear objective, what blurred certificates are re-derived
    /// with; `None` where the objective is linear already.
    pub q_linear: Option<Vec<Real>>,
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
    fn linear(&self) -> Option<ConeProgram> {
        let q = self.q_linear.clone()?;
        let n = q.len();
        Some(ConeProgram {
            form: self.form,
            p: CscMatrix::zeros((n, n)),
            q,
            q_linear: None,
            a: self.a.clone(),
            b: self.b.clone(),
            cones: self.cones.clone(),
        })
    }
}

/// The formulations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Form {
    /// The general path in wrench space (linear objectives).
    Wrench,
    /// The general path in contact-force space (the quadratic objective,
    /// and the fallback), and the force-closure margin program.
    Contact,
    /// The three-contact screw path.
    Screw,
}

/// What clarabel said, before any check of ours.
#[derive(Clone, Debug)]
pub(crate) enum Outcome {
    /// Solved: the primal point `x` and the dual `z`; `almost` when only
    /// to clarabel's reduced tolerances.
    Solved {
        x: Vec<Real>,
        z: Vec<Real>,
        almost: bool,
    },
    /// Primal infeasible: the certificate `z`; `almost` as above.
    Infeasible { z: Vec<Real>, almost: bool },
    /// Dual infeasible (the objective is unbounded below): the direction
    /// `x`; `almost` as above.
    Unbounded { x: Vec<Real>, almost: bool },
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

/// The tolerances `(feasibility, duality gap)` for a program.
///
/// - Wrench space (linear objectives): 1e-9 and 1e-9. Its dual variables
///   are the forces; at clarabel's default 1e-8 their objective was off by
///   up to 6e-7, at 1e-9 by 7e-9.
/// - The quadratic objective (either primal form): 1e-10 and 1e-12. Its
///   optimum is unique but pinned only to about the square root of the gap
///   near a cone's apex (1e-9 left forces off by 3e-5; 1e-12 brings them to
///   about 1e-7), and the polish moves forces by the feasibility residual,
///   which the squared objective feels twice over.
/// - Otherwise (the screw path, the contact-force fallback): clarabel's
///   1e-8; the polish removes the residual, and the objective is then
///   accurate to about 1e-8.
fn tolerances(form: Form, quadratic: bool) -> (Real, Real) {
    match (form, quadratic) {
        (_, true) => (1e-10, 1e-12),
        (Form::Wrench, false) => (1e-9, 1e-9),
        _ => (1e-8, 1e-8),
    }
}

/// Settings for the first, fast attempt (see the module documentation).
pub(crate) fn fast_settings(program: &ConeProgram, max_iter: u32) -> DefaultSettings<Real> {
    fast_settings_for(program.form, program.is_quadratic(), max_iter)
}

/// [`fast_settings`] for a form and objective kind.
pub(crate) fn fast_settings_for(
    form: Form,
    quadratic: bool,
    max_iter: u32,
) -> DefaultSettings<Real> {
    let (feas, gap) = tolerances(form, quadratic);
    DefaultSettings {
        verbose: false,
        presolve_enable: false,
        iterative_refinement_enable: false,
        static_regularization_enable: false,
        equilibrate_enable: form != Form::Wrench,
        tol_feas: feas,
        tol_gap_abs: gap,
        tol_gap_rel: gap,
        max_iter,
        ..DefaultSettings::default()
    }
}

/// Settings for the robust attempt: clarabel's defaults (refinement,
/// regularisation and equilibration on) with the same tolerances and twice
/// the iterations.
pub(crate) fn robust_settings(program: &ConeProgram, max_iter: u32) -> DefaultSettings<Real> {
    let (feas, gap) = tolerances(program.form, program.is_quadratic());
    DefaultSettings {
        verbose: false,
        presolve_enable: false,
        tol_feas: feas,
        tol_gap_abs: gap,
        tol_gap_rel: gap,
        max_iter: max_iter.saturating_mul(2),
        ..DefaultSettings::default()
    }
}

/// Reads a finished solver's status and solution.
///
/// "Almost solved" (clarabel's reduced tolerances) counts as solved when the
/// duality gap reached [`ACCEPTED_GAP`] (then only feasibility fell short,
/// which the polish repairs and the check verifies); an almost-certificate
/// of infeasibility is as good as a full one, since we verify it ourselves.
pub(crate) fn outcome_of(solver: &DefaultSolver<Real>) -> Outcome {
    let s = &solver.solution;
    match s.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Outcome::Solved {
            x: s.x.clone(),
            z: s.z.clone(),
            almost: s.status == SolverStatus::AlmostSolved
                && !(solver.info.gap_rel <= ACCEPTED_GAP),
        },
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Outcome::Infeasible {
                z: s.z.clone(),
                almost: false,
            }
        }
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Outcome::Unbounded {
            x: s.x.clone(),
            almost: false,
        },
        SolverStatus::MaxIterations => Outcome::Trouble(SolverTrouble::MaxIterations),
        SolverStatus::MaxTime => Outcome::Trouble(SolverTrouble::MaxTime),
        SolverStatus::InsufficientProgress => Outcome::Trouble(SolverTrouble::InsufficientProgress),
        SolverStatus::NumericalError
        | SolverStatus::Unsolved
        | SolverStatus::CallbackTerminated => Outcome::Trouble(SolverTrouble::NumericalError),
    }
}

/// The relative duality gap at which a solution counts as optimal.
pub(crate) const ACCEPTED_GAP: Real = 1e-9;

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
            Outcome::Solved { almost: true, .. }
                | Outcome::Infeasible { almost: true, .. }
                | Outcome::Unbounded { almost: true, .. }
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
    run_ladder_with(program, max_iter, Ladder::Full, judge)
}

/// How far down the ladder to go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Ladder {
    /// Every rung, the last one (clarabel's defaults) taking an answer
    /// that is only almost solved when nothing better comes.
    Full,
    /// Fast and robust rungs only, clean answers only.
    Strict,
}

/// [`run_ladder`] with a choice of how far to go.
pub(crate) fn run_ladder_with(
    program: &ConeProgram,
    max_iter: u32,
    ladder: Ladder,
    judge: impl Fn(&Outcome) -> Verdict,
) -> Run {
    let (outcome, iterations) = run_once(program, fast_settings(program, max_iter));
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
    retry_with(program, max_iter, ladder, judge, run.iterations)
}

/// Re-solves the constraints with the linear objective after an unverified
/// infeasibility claim (or, on the robust rung, any inconclusive answer);
/// true (and `run` updated) when that proves infeasibility.
fn certify(
    program: &ConeProgram,
    outcome: &Outcome,
    verdict: &Verdict,
    max_iter: u32,
    robust: bool,
    judge: &impl Fn(&Outcome) -> Verdict,
    run: &mut Run,
) -> bool {
    // The fast rung asks only after a claimed infeasibility; the robust rung
    // after any inconclusive answer (a quadratic objective can also stall on
    // an infeasible problem instead of proving it so).
    let claimed = !matches!(verdict, Verdict::Infeasible(_))
        && (matches!(outcome, Outcome::Infeasible { .. }) || (robust && !verdict.is_conclusive()));
    let Some(linear) = program.linear().filter(|_| claimed) else {
        return false;
    };
    let settings = if robust {
        robust_settings(&linear, max_iter)
    } else {
        fast_settings(&linear, max_iter)
    };
    let (second, iterations) = run_once(&linear, settings);
    run.iterations = run.iterations.saturating_add(iterations);
    run.attempts = run.attempts.saturating_add(1);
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
fn retry_with(
    program: &ConeProgram,
    max_iter: u32,
    ladder: Ladder,
    judge: impl Fn(&Outcome) -> Verdict,
    spent: u32,
) -> Run {
    let (outcome, iterations) = run_once(program, robust_settings(program, max_iter));
    let mut run = Run {
        verdict: judge(&outcome),
        iterations: spent.saturating_add(iterations),
        attempts: 2,
    };
    if run.verdict.is_conclusive() && !outcome.is_almost() {
        return run;
    }
    let verdict = run.verdict.clone();
    if certify(
        program, &outcome, &verdict, max_iter, true, &judge, &mut run,
    ) {
        return run;
    }
    if ladder == Ladder::Strict {
        if outcome.is_almost() {
            run.verdict = Verdict::Trouble(SolverTrouble::InsufficientProgress);
        }
        return run;
    }
    // Last: clarabel's defaults as they are (tolerances 1e-8). The tighter
    // gap of the quadratic objective now and then stalls ("insufficient
    // progress") at the very end. An answer only almost solved (gap above
    // ACCEPTED_GAP, up to clarabel's reduced 5e-5) is kept only if nothing
    // better comes: it is verified feasible, its objective a little high.
    let (last, iterations) = run_once(program, relaxed_settings(max_iter));
    let last_verdict = judge(&last);
    run.iterations = run.iterations.saturating_add(iterations);
    run.attempts = run.attempts.saturating_add(1);
    if last_verdict.is_conclusive() && (!last.is_almost() || !run.verdict.is_conclusive()) {
        run.verdict = last_verdict;
    }
    run
}

/// clarabel's defaults with verbose and presolve off: the last resort.
pub(crate) fn relaxed_settings(max_iter: u32) -> DefaultSettings<Real> {
    DefaultSettings {
        verbose: false,
        presolve_enable: false,
        max_iter: max_iter.saturating_mul(2),
        ..DefaultSettings::default()
    }
}
