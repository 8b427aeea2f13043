//! For measuring clarabel settings on this problem class: one general-path
//! solve with caller-chosen clarabel settings, and the raw accuracy of its
//! answer before and after polishing. Not needed for allocating; used by
//! `cargo bench --bench clarabel_settings` to justify the settings chosen
//! in the allocator (documented in its source next to them).

use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus};

use super::model::{General, Scaling};
use super::polish::{Frame, polish, to_si};
use super::types::Settings;
use super::verify::check_forces;
use crate::grasp::Grasp;
use crate::math::Real;
use crate::screw::Wrench;

/// The outcome of [`raw_general_solve`].
#[derive(Clone, Debug, PartialEq)]
pub struct RawSolve {
    /// clarabel's status.
    pub status: SolverStatus,
    /// Its iteration count.
    pub iterations: u32,
    /// The worst relative violation (equilibrium or cone, as in
    /// [`super::ForceCheck::worst`]) of clarabel's own answer.
    pub raw_violation: Real,
    /// The same after polishing.
    pub polished_violation: Real,
    /// The objective of the polished answer (SI), if solved.
    pub objective: Option<Real>,
}

/// The dense interior-point method's feasibility tolerance (relative to
/// the scaled data), for reports.
pub const DENSE_FEAS_TOL: Real = super::dense_ipm::FEAS_TOL;
/// The dense method's duality-gap tolerance (relative to the objective).
pub const DENSE_GAP_TOL: Real = super::dense_ipm::GAP_TOL;
/// The dense method's iteration limit.
pub const DENSE_MAX_ITER: u32 = super::dense_ipm::MAX_ITER;

/// The settings of each formulation's first clarabel attempt, named, for
/// reports (on the screw path clarabel runs after the dense method):
/// wrench space (linear objectives), contact-force space with the quadratic
/// objective, and the screw path (linear, then quadratic objectives).
pub fn first_attempt_settings(max_iter: u32) -> Vec<(&'static str, DefaultSettings<Real>)> {
    use super::solve::{Form, fast_settings_for};
    vec![
        (
            "general path, wrench space (linear objectives)",
            fast_settings_for(Form::Wrench, false, max_iter),
        ),
        (
            "general path, contact forces (min_force_norm)",
            fast_settings_for(Form::Contact, true, max_iter),
        ),
        (
            "screw path, after the dense method (linear objectives)",
            fast_settings_for(Form::Screw, false, max_iter),
        ),
        (
            "screw path, after the dense method (min_force_norm)",
            fast_settings_for(Form::Screw, true, max_iter),
        ),
    ]
}

/// The settings the allocator's first attempt uses on the general path for
/// this problem, for comparison.
pub fn chosen_settings(
    grasp: &Grasp,
    external: &Wrench,
    settings: &Settings,
) -> DefaultSettings<Real> {
    let scaling = Scaling::of(grasp, external);
    let program = General::new(grasp, settings).program(grasp, external, settings, &scaling);
    super::solve::fast_settings(&program, settings.max_iterations)
}

/// Builds the general path's scaled program (wrench space for the linear
/// objectives, contact-force space for the quadratic one) and solves it
/// once with `clarabel` settings.
pub fn raw_general_solve(
    grasp: &Grasp,
    external: &Wrench,
    settings: &Settings,
    clarabel: DefaultSettings<Real>,
) -> RawSolve {
    let scaling = Scaling::of(grasp, external);
    let general = General::new(grasp, settings);
    let program = general.program(grasp, external, settings, &scaling);
    let Ok(mut solver) = DefaultSolver::new(
        &program.p,
        &program.q,
        &program.a,
        &program.b,
        &program.cones,
        clarabel,
    ) else {
        return RawSolve {
            status: SolverStatus::NumericalError,
            iterations: 0,
            raw_violation: Real::INFINITY,
            polished_violation: Real::INFINITY,
            objective: None,
        };
    };
    solver.solve();
    let mut locals = general.locals(&solver.solution.x, &solver.solution.z);
    let frames = Frame::all(grasp, settings, &scaling);
    let worst = |locals: &[super::polish::Local]| {
        check_forces(
            grasp,
            external,
            settings.friction_margin,
            &to_si(&frames, &scaling, locals),
        )
        .worst()
    };
    let raw_violation = worst(&locals);
    polish(&frames, scaling.scaled_wrench(external), &mut locals);
    let forces = to_si(&frames, &scaling, &locals);
    let contacts = super::model::contact_forces(grasp, &forces, settings, &scaling);
    RawSolve {
        status: solver.solution.status,
        iterations: solver.solution.iterations,
        raw_violation,
        polished_violation: worst(&locals),
        objective: (solver.solution.status == SolverStatus::Solved)
            .then(|| super::model::objective_value(settings.objective, &contacts)),
    }
}
