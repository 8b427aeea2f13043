//! Calling clarabel: the program in its sparse form, the settings, and the
//! ladder from fast to robust settings.
//!
//! # The sparse form
//!
//! [`Sparse::of`] is the one place a sparse matrix is assembled: columns are
//! the program's variables in order, rows its equalities (a zero cone),
//! then every block's second-order-cone rows, then all nonnegative rows as
//! one cone (clarabel handles one orthant faster than many). Entries are
//! the program's structural ones, so two programs of the same structure
//! have the same pattern and a kept solver can take the new values
//! (clarabel's data updates need that).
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
//! - Tolerances per form (see [`tolerances`]).
//!
//! When the first attempt does not conclude, the robust attempt uses
//! clarabel's defaults (refinement, regularisation, equilibration on) with
//! the same tolerances and twice the iterations.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::program::{Cone, Point, Program};
use super::solution::{SolverTrouble, Status};
use crate::math::Real;

/// The formulations, whose clarabel settings differ.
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

/// A program in clarabel's form: minimise `½ xᵀ P x + qᵀ x` subject to
/// `A x + s = b`, `s ∈ cones`, with the map from program rows to its rows.
#[derive(Clone, Debug)]
pub(crate) struct Sparse {
    pub p: CscMatrix<Real>,
    pub q: Vec<Real>,
    pub a: CscMatrix<Real>,
    pub b: Vec<Real>,
    pub cones: Vec<SupportedConeT<Real>>,
    /// For each program row (equalities, then block rows), its row here.
    pub row_of: Vec<usize>,
}

impl Sparse {
    /// The sparse form of `program` (see the module documentation).
    pub(crate) fn of(program: &Program) -> Sparse {
        let g = program.globals;
        let m_eq = program.equalities;
        let n = program.variables();
        let m = m_eq + program.block_rows();
        // Row order: equalities, then SOC rows block by block, then nonneg rows.
        let mut row_of: Vec<usize> = (0..m).collect();
        let mut next = m_eq;
        let mut socs = Vec::new();
        let mut place = |soc: bool, row_of: &mut Vec<usize>, socs: &mut Vec<usize>| {
            for (k, blk) in program.blocks.iter().enumerate() {
                let mut r = m_eq + blk.row;
                for cone in program.cones_of(k) {
                    let d = cone.dim();
                    if matches!(cone, Cone::Soc(_)) == soc {
                        for (j, slot) in row_of[r..r + d].iter_mut().enumerate() {
                            *slot = next + j;
                        }
                        next += d;
                        if soc {
                            socs.push(d);
                        }
                    }
                    r += d;
                }
            }
            next
        };
        let nonneg_start = place(true, &mut row_of, &mut socs);
        let next = place(false, &mut row_of, &mut socs);
        let mut cones = Vec::with_capacity(socs.len() + 2);
        if m_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(m_eq));
        }
        cones.extend(socs.into_iter().map(SupportedConeT::SecondOrderConeT));
        if next > nonneg_start {
            cones.push(SupportedConeT::NonnegativeConeT(next - nonneg_start));
        }

        // A, counted then filled: entries in three passes (equality rows,
        // second-order-cone rows, nonnegative rows), each in block order, so
        // that every column's rows come out increasing.
        let mut colptr = vec![0usize; n + 1];
        for class in [Rows::Equalities, Rows::Soc, Rows::Nonneg] {
            entries(program, &row_of, class, &mut |c, _, _| colptr[c + 1] += 1);
        }
        for c in 0..n {
            colptr[c + 1] += colptr[c];
        }
        let nnz = colptr[n];
        let (mut rowval, mut nzval) = (vec![0; nnz], vec![0.0; nnz]);
        let mut fill = colptr.clone();
        for class in [Rows::Equalities, Rows::Soc, Rows::Nonneg] {
            entries(program, &row_of, class, &mut |c, r, v| {
                rowval[fill[c]] = r;
                nzval[fill[c]] = v;
                fill[c] += 1;
            });
        }
        let a = CscMatrix::new(m, n, colptr, rowval, nzval);
        let mut b = vec![0.0; m];
        b[..m_eq].copy_from_slice(&program.e_rhs);
        for (r, v) in program.b.iter().enumerate() {
            b[row_of[m_eq + r]] = *v;
        }

        // P, upper triangle, column by column: the global block, then each
        // block's own.
        let (mut colptr, mut rowval, mut nzval) =
            (Vec::with_capacity(n + 1), Vec::new(), Vec::new());
        for c in 0..g {
            colptr.push(rowval.len());
            for r in 0..=c {
                let i = r * g + c;
                if program.p_global.set[i] {
                    rowval.push(r);
                    nzval.push(program.p_global.values[i]);
                }
            }
        }
        for blk in &program.blocks {
            for c in 0..blk.locals {
                colptr.push(rowval.len());
                for r in 0..=c {
                    let i = blk.p_local + r * blk.locals + c;
                    if program.p_local.set[i] {
                        rowval.push(g + blk.x + r);
                        nzval.push(program.p_local.values[i]);
                    }
                }
            }
        }
        colptr.push(rowval.len());
        let p = CscMatrix::new(n, n, colptr, rowval, nzval);
        let mut q = program.q_global.clone();
        q.extend_from_slice(&program.q_local);
        Sparse {
            p,
            q,
            a,
            b,
            cones,
            row_of,
        }
    }

    /// A clarabel solution `(x, s, z)` in program order.
    pub(crate) fn point(&self, x: &[Real], s: &[Real], z: &[Real]) -> Point {
        let back = |v: &[Real]| {
            self.row_of
                .iter()
                .map(|&r| v.get(r).copied().unwrap_or(Real::NAN))
                .collect()
        };
        Point {
            x: x.to_vec(),
            s: back(s),
            z: back(z),
        }
    }
}

/// Which rows [`entries`] visits.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Rows {
    Equalities,
    Soc,
    Nonneg,
}

/// Calls `f(column, row, value)` for every structural entry of `A` in rows
/// of `class` (rows numbered as clarabel's, through `row_of`), in block
/// order and, within a column, in increasing row.
fn entries(
    program: &Program,
    row_of: &[usize],
    class: Rows,
    f: &mut impl FnMut(usize, usize, Real),
) {
    let (g, m_eq) = (program.globals, program.equalities);
    if class == Rows::Equalities {
        for eq in 0..m_eq {
            for j in 0..g {
                let i = eq * g + j;
                if program.e_global.set[i] {
                    f(j, eq, program.e_global.values[i]);
                }
            }
        }
        for blk in &program.blocks {
            for l in 0..blk.locals {
                for eq in 0..m_eq {
                    let i = blk.x * m_eq + eq * blk.locals + l;
                    if program.e_local.set[i] {
                        f(g + blk.x + l, eq, program.e_local.values[i]);
                    }
                }
            }
        }
        return;
    }
    for (k, blk) in program.blocks.iter().enumerate() {
        let mut r0 = 0;
        for cone in program.cones_of(k) {
            let d = cone.dim();
            if matches!(cone, Cone::Soc(_)) == (class == Rows::Soc) {
                for r in r0..r0 + d {
                    let row = row_of[m_eq + blk.row + r];
                    for j in 0..g {
                        let i = (blk.row + r) * g + j;
                        if program.a_global.set[i] {
                            f(j, row, program.a_global.values[i]);
                        }
                    }
                    for l in 0..blk.locals {
                        let i = blk.a_local + r * blk.locals + l;
                        if program.a_local.set[i] {
                            f(g + blk.x + l, row, program.a_local.values[i]);
                        }
                    }
                }
            }
            r0 += d;
        }
    }
}

/// What clarabel said, in program order, before any check of ours.
#[derive(Clone, Debug)]
pub(crate) enum Outcome {
    /// Solved: the point; `almost` when only to clarabel's reduced
    /// tolerances with a gap above [`ACCEPTED_GAP`].
    Solved { point: Point, almost: bool },
    /// Primal infeasible: the certificate is the point's `z`.
    Infeasible { point: Point },
    /// Dual infeasible (the objective is unbounded below): the direction is
    /// the point's `x`.
    Unbounded { point: Point },
    /// Anything else.
    Trouble(SolverTrouble),
}

impl Outcome {
    /// Whether the answer met only clarabel's reduced tolerances.
    pub(crate) fn is_almost(&self) -> bool {
        matches!(self, Outcome::Solved { almost: true, .. })
    }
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
pub(crate) fn fast_settings(form: Form, quadratic: bool, max_iter: u32) -> DefaultSettings<Real> {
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
pub(crate) fn robust_settings(form: Form, quadratic: bool, max_iter: u32) -> DefaultSettings<Real> {
    let (feas, gap) = tolerances(form, quadratic);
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

/// clarabel's defaults with verbose and presolve off: the last resort.
pub(crate) fn relaxed_settings(max_iter: u32) -> DefaultSettings<Real> {
    DefaultSettings {
        verbose: false,
        presolve_enable: false,
        max_iter: max_iter.saturating_mul(2),
        ..DefaultSettings::default()
    }
}

/// The relative duality gap at which an "almost solved" answer counts as
/// solved: then only feasibility fell short, which the polish repairs and
/// the check verifies.
pub(crate) const ACCEPTED_GAP: Real = 1e-9;

/// A built solver and the sparse form it was built from.
pub(crate) struct Solver {
    pub inner: DefaultSolver<Real>,
    pub sparse: Sparse,
}

impl Solver {
    /// A solver for `sparse` with `settings`; `None` if clarabel refuses it.
    pub(crate) fn new(sparse: Sparse, settings: DefaultSettings<Real>) -> Option<Solver> {
        DefaultSolver::new(
            &sparse.p,
            &sparse.q,
            &sparse.a,
            &sparse.b,
            &sparse.cones,
            settings,
        )
        .ok()
        .map(|inner| Solver { inner, sparse })
    }

    /// Whether `sparse` has the pattern (and cones) this solver was built with.
    pub(crate) fn same_pattern(&self, sparse: &Sparse) -> bool {
        let same =
            |a: &CscMatrix<Real>, b: &CscMatrix<Real>| a.colptr == b.colptr && a.rowval == b.rowval;
        same(&sparse.a, &self.sparse.a)
            && same(&sparse.p, &self.sparse.p)
            && sparse.cones == self.sparse.cones
    }

    /// Takes the values of `program` if it has the pattern this solver was
    /// built with (clarabel's data updates); false otherwise.
    pub(crate) fn update(&mut self, program: &Program) -> bool {
        let fresh = Sparse::of(program);
        // Only what changed is handed over: a new load changes b or q, and
        // an update of A or P costs clarabel a new numeric factorisation.
        let ok = self.same_pattern(&fresh)
            && (fresh.a.nzval == self.sparse.a.nzval
                || self.inner.update_A(&fresh.a.nzval).is_ok())
            && (fresh.p.nzval == self.sparse.p.nzval
                || self.inner.update_P(&fresh.p.nzval).is_ok())
            && (fresh.q == self.sparse.q || self.inner.update_q(&fresh.q).is_ok())
            && (fresh.b == self.sparse.b || self.inner.update_b(&fresh.b).is_ok());
        if ok {
            self.sparse = fresh;
        }
        ok
    }

    /// Solves, and reads the outcome and the iterations.
    pub(crate) fn solve(&mut self) -> (Outcome, u32) {
        self.inner.solve();
        (self.outcome(), self.inner.solution.iterations)
    }

    fn outcome(&self) -> Outcome {
        let s = &self.inner.solution;
        let point = || self.sparse.point(&s.x, &s.s, &s.z);
        match s.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Outcome::Solved {
                point: point(),
                almost: s.status == SolverStatus::AlmostSolved
                    && !(self.inner.info.gap_rel <= ACCEPTED_GAP),
            },
            // An almost-certificate is as good as a full one: we verify it.
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Outcome::Infeasible { point: point() }
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                Outcome::Unbounded { point: point() }
            }
            SolverStatus::MaxIterations => Outcome::Trouble(SolverTrouble::MaxIterations),
            SolverStatus::MaxTime => Outcome::Trouble(SolverTrouble::MaxTime),
            SolverStatus::InsufficientProgress => {
                Outcome::Trouble(SolverTrouble::InsufficientProgress)
            }
            SolverStatus::NumericalError
            | SolverStatus::Unsolved
            | SolverStatus::CallbackTerminated => Outcome::Trouble(SolverTrouble::NumericalError),
        }
    }
}

/// Builds a solver for `program` and solves it once.
pub(crate) fn run_once(program: &Program, settings: DefaultSettings<Real>) -> (Outcome, u32) {
    match Solver::new(Sparse::of(program), settings) {
        Some(mut solver) => solver.solve(),
        None => (Outcome::Trouble(SolverTrouble::NumericalError), 0),
    }
}

/// A finished run: the status and what it cost.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Run {
    pub status: Status,
    pub iterations: u32,
    pub attempts: u32,
}

impl Run {
    fn is_conclusive(&self) -> bool {
        !matches!(self.status, Status::SolverFailure(_))
    }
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

/// Solves with the fast settings, and as needed once more with the robust
/// ones; `judge` turns an outcome into a status.
///
/// A rung is conclusive when clarabel met its full tolerances and the
/// judge verified the answer (or, on the last rung, its reduced ones).
/// Where a rung claims infeasibility with a certificate that does not
/// verify (a quadratic objective blurs certificates to about 1e-7), the
/// constraints are solved once more with the linear objective
/// [`Program::certify`], whose certificates are clean, and only a verified
/// infeasibility is taken from that.
pub(crate) fn run_ladder(
    program: &Program,
    form: Form,
    max_iter: u32,
    ladder: Ladder,
    judge: impl Fn(&Outcome) -> Status,
) -> Run {
    let quadratic = program.is_quadratic();
    let (outcome, iterations) = run_once(program, fast_settings(form, quadratic, max_iter));
    let mut run = Run {
        status: judge(&outcome),
        iterations,
        attempts: 1,
    };
    if !outcome.is_almost() && run.is_conclusive() {
        return run;
    }
    if certify(program, form, &outcome, max_iter, false, &judge, &mut run) {
        return run;
    }
    let (outcome, iterations) = run_once(program, robust_settings(form, quadratic, max_iter));
    run.status = judge(&outcome);
    run.iterations = run.iterations.saturating_add(iterations);
    run.attempts = run.attempts.saturating_add(1);
    if run.is_conclusive() && !outcome.is_almost() {
        return run;
    }
    if certify(program, form, &outcome, max_iter, true, &judge, &mut run) {
        return run;
    }
    if ladder == Ladder::Strict {
        if outcome.is_almost() {
            run.status = Status::SolverFailure(SolverTrouble::InsufficientProgress);
        }
        return run;
    }
    // Last: clarabel's defaults as they are (tolerances 1e-8). The tighter
    // gap of the quadratic objective now and then stalls ("insufficient
    // progress") at the very end. An answer only almost solved (gap above
    // ACCEPTED_GAP, up to clarabel's reduced 5e-5) is kept only if nothing
    // better comes: it is verified feasible, its objective a little high.
    let (last, iterations) = run_once(program, relaxed_settings(max_iter));
    let status = judge(&last);
    run.iterations = run.iterations.saturating_add(iterations);
    run.attempts = run.attempts.saturating_add(1);
    let conclusive = !matches!(status, Status::SolverFailure(_));
    if conclusive && (!last.is_almost() || !run.is_conclusive()) {
        run.status = status;
    }
    run
}

/// Re-solves the constraints with the linear objective after an unverified
/// infeasibility claim (or, on the robust rung, any inconclusive answer);
/// true (and `run` updated) when that proves infeasibility.
fn certify(
    program: &Program,
    form: Form,
    outcome: &Outcome,
    max_iter: u32,
    robust: bool,
    judge: &impl Fn(&Outcome) -> Status,
    run: &mut Run,
) -> bool {
    // The fast rung asks only after a claimed infeasibility; the robust rung
    // after any inconclusive answer (a quadratic objective can also stall on
    // an infeasible problem instead of proving it so).
    let claimed = !matches!(run.status, Status::Infeasible(_))
        && (matches!(outcome, Outcome::Infeasible { .. }) || (robust && !run.is_conclusive()));
    let Some(linear) = program.linear().filter(|_| claimed) else {
        return false;
    };
    let settings = if robust {
        robust_settings(form, false, max_iter)
    } else {
        fast_settings(form, false, max_iter)
    };
    let (second, iterations) = run_once(&linear, settings);
    run.iterations = run.iterations.saturating_add(iterations);
    run.attempts = run.attempts.saturating_add(1);
    if let Outcome::Infeasible { .. } = second {
        let status = judge(&second);
        if matches!(status, Status::Infeasible(_)) {
            run.status = status;
            return true;
        }
    }
    false
}
