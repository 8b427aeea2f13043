//! Hooks for the benches and the report, not part of the API: the plain
//! clarabel baseline, the engines' tolerances, and one general-path solve
//! with caller-chosen clarabel settings (to justify the chosen ones).

use clarabel::solver::{DefaultSettings, IPSolver, SolverStatus};

use super::clarabel::{Form, Solver, Sparse, fast_settings};
use super::conclude::{Context, contact_forces, objective_value};
use super::formulation::Formulation;
use super::general::wrench_space::contact_cone;
use super::polish::polish;
use super::program::Program;
use super::settings::{Objective, Task};
use super::verify::check_forces;
use crate::grasp::Grasp;
use crate::math::Real;
use crate::scaled::{Kind, ScaledContact, Scaling};
use crate::spatial::Wrench;

/// What [`solve_baseline`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaselineSolve {
    /// Whether clarabel reported the program solved.
    pub solved: bool,
    /// Its objective, `Σ n` (N).
    pub objective: Real,
    /// Its iterations.
    pub iterations: u32,
}

/// The benchmark baseline: `min Σ n` for `grasp` against `external` the
/// plain way, as anyone would first write it. Per contact the variables
/// `(n, t1, t2)` in SI units, one second-order cone `(μ n, t1, t2)`
/// (frictionless: `n ≥ 0`), six equilibrium rows with torques about the
/// frame origin; no scaling; clarabel's `DefaultSettings` except
/// `verbose = false` (printing would time the terminal, not the solver).
/// Torsion, bounds and the other objectives are not modelled.
pub fn solve_baseline(grasp: &Grasp, external: &Wrench) -> BaselineSolve {
    let si = Scaling::identity();
    let mut p = Program::new(0, 6);
    for (k, v) in external.to_vector6().iter().enumerate() {
        p.e_rhs[k] = -v;
    }
    for c in grasp.contacts() {
        let unit = ScaledContact::unit(c, &si);
        let frictional = unit.kind.has_friction();
        let kind = if frictional {
            Kind::Friction
        } else {
            Kind::NormalOnly
        };
        let d = kind.vars();
        let g = unit.columns();
        let mut blk = p.push_block(d, &[contact_cone(kind)]);
        for r in 0..d {
            let coefficient = if r == 0 && frictional {
                -c.model.friction()
            } else {
                -1.0
            };
            blk.a_local(r, r, coefficient);
            for eq in 0..6 {
                blk.e_local(eq, r, g[(eq, r)]);
            }
        }
        blk.q_local(0, 1.0);
    }
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    match Solver::new(Sparse::of(&p), settings) {
        Some(mut s) => {
            s.inner.solve();
            let sol = &s.inner.solution;
            BaselineSolve {
                solved: sol.status == SolverStatus::Solved,
                objective: sol.obj_val,
                iterations: sol.iterations,
            }
        }
        None => BaselineSolve {
            solved: false,
            objective: Real::NAN,
            iterations: 0,
        },
    }
}

/// The structured interior-point method's tolerances and iteration
/// limit: `(feasibility, relative gap, iterations)`, for reports.
pub fn structured_tolerances() -> (Real, Real, u32) {
    use super::structured::method::{FEAS_TOL, GAP_TOL, MAX_ITER};
    (FEAS_TOL, GAP_TOL, MAX_ITER)
}

/// The settings of each formulation's first clarabel attempt, named, for
/// reports (clarabel runs after the structured method, or alone).
pub fn first_attempt_settings(max_iter: u32) -> Vec<(&'static str, DefaultSettings<Real>)> {
    vec![
        (
            "general path, wrench space (linear objectives)",
            fast_settings(Form::Wrench, false, max_iter),
        ),
        (
            "general path, contact forces (min_force_norm)",
            fast_settings(Form::Contact, true, max_iter),
        ),
        (
            "screw path (linear objectives)",
            fast_settings(Form::Screw, false, max_iter),
        ),
        (
            "screw path (min_force_norm)",
            fast_settings(Form::Screw, true, max_iter),
        ),
    ]
}

/// The clarabel settings the allocator's first attempt uses on the general
/// path for `objective`.
pub fn chosen_settings(objective: Objective, max_iter: u32) -> DefaultSettings<Real> {
    match objective {
        Objective::MinForceNorm => fast_settings(Form::Contact, true, max_iter),
        _ => fast_settings(Form::Wrench, false, max_iter),
    }
}

/// The outcome of [`raw_general_solve`].
#[derive(Clone, Debug, PartialEq)]
pub struct RawSolve {
    /// Whether clarabel reported the program solved (to full accuracy).
    pub solved: bool,
    /// Its iteration count.
    pub iterations: u32,
    /// The worst relative violation (equilibrium or cone, as in
    /// [`super::ForceCheck::worst`]) of clarabel's own answer.
    pub raw_violation: Real,
    /// The same after polishing.
    pub polished_violation: Real,
    /// The objective of the polished answer (SI), if solved (or almost:
    /// to clarabel's reduced tolerances).
    pub objective: Option<Real>,
}

/// Builds the general path's scaled program (wrench space for the linear
/// objectives, contact-force space for the quadratic one) and solves it
/// once with `clarabel` settings.
pub fn raw_general_solve(
    grasp: &Grasp,
    external: &Wrench,
    task: &Task,
    clarabel: DefaultSettings<Real>,
) -> RawSolve {
    let ctx = Context::new(grasp, external, *task);
    let f = Formulation::general(&ctx);
    let Some(mut solver) = Solver::new(Sparse::of(f.program()), clarabel) else {
        return RawSolve {
            solved: false,
            iterations: 0,
            raw_violation: Real::INFINITY,
            polished_violation: Real::INFINITY,
            objective: None,
        };
    };
    solver.inner.solve();
    let sol = &solver.inner.solution;
    let point = solver.sparse.point(&sol.x, &sol.s, &sol.z);
    let mut locals = f.locals(&ctx, &point);
    let worst = |locals: &[crate::scaled::Local]| {
        let forces = contact_forces(&ctx, locals);
        (
            check_forces(grasp, external, task.friction_margin, &forces).worst(),
            forces,
        )
    };
    let (raw_violation, _) = worst(&locals);
    polish(&ctx.contacts, &ctx.rows, &ctx.wrench(), &mut locals, 0.0);
    let (polished_violation, forces) = worst(&locals);
    let solved = sol.status == SolverStatus::Solved;
    let almost = solved || sol.status == SolverStatus::AlmostSolved;
    RawSolve {
        solved,
        iterations: sol.iterations,
        raw_violation,
        polished_violation,
        objective: almost.then(|| objective_value(task.objective, &forces)),
    }
}
