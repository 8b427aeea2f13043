//! Repeated solves for one grasp: a control loop's allocator.
//!
//! The external wrench enters the scaled cone program only through its
//! right-hand side `b` (and, for `min_force_norm` on the screw path, the
//! linear term `q`), so between control cycles the clarabel solver is kept
//! and only those vectors are replaced with its data-update API; the
//! sparsity pattern, the equilibration and the symbolic factorisation are
//! reused. Contact data (positions, normals, friction) that keeps the
//! structure (the same models, the same bounds present, the same
//! objective) is updated the same way in `A` and `P`; a change of
//! structure rebuilds the solver, transparently.
//!
//! clarabel has no warm start: every solve begins from its default point,
//! so the saving is the setup, not the iterations.

use std::time::Instant;

use clarabel::solver::{DefaultSolver, IPSolver};

use super::model::{Layout, Scaling, judge};
use super::screw_path::ScrewPath;
use super::solve::{self, ConeProgram, Outcome, Run, Verdict};
use super::types::{Allocation, Path, PathChoice, Settings};
use super::verify;
use crate::error::InputError;
use crate::grasp::Grasp;
use crate::math::Real;
use crate::screw::Wrench;

enum Engine {
    General(Layout),
    Screw,
}

/// An allocator for one grasp whose external wrench (and contact data)
/// changes every cycle. Gives the same answers as [`super::allocate`].
///
/// ```
/// use screwgrasp::{Contact, Grasp, Screw, Vector3};
/// use screwgrasp::allocate::{ReusableAllocator, Settings, Status};
/// let feet = [(0.3, 0.2), (0.3, -0.2), (-0.3, 0.2), (-0.3, -0.2)]
///     .map(|(x, y)| Contact::point(Vector3::new(x, y, 0.0), Vector3::z(), 0.6).unwrap());
/// let mut alloc = ReusableAllocator::new(Grasp::new(feet.to_vec()).unwrap(), Settings::default()).unwrap();
/// for k in 0..5 {
///     let sway = 0.02 * k as f64;
///     let load = Screw::wrench(Vector3::new(sway, 0.0, -120.0), Vector3::new(0.0, 1.0, 0.0));
///     assert_eq!(alloc.solve(&load).unwrap().status, Status::Optimal);
/// }
/// ```
pub struct ReusableAllocator {
    grasp: Grasp,
    settings: Settings,
    engine: Engine,
    path: Path,
    solver: Option<DefaultSolver<Real>>,
    builds: u32,
}

impl ReusableAllocator {
    /// An allocator for `grasp` with `settings` (the path choice is made
    /// once, here, as [`super::allocate`] would make it).
    pub fn new(grasp: Grasp, settings: Settings) -> Result<ReusableAllocator, InputError> {
        settings.validate()?;
        let (engine, path) = choose_engine(&grasp, &settings)?;
        Ok(ReusableAllocator {
            grasp,
            settings,
            engine,
            path,
            solver: None,
            builds: 0,
        })
    }

    /// The grasp being solved.
    pub fn grasp(&self) -> &Grasp {
        &self.grasp
    }

    /// How many times a clarabel solver was built (setup) so far.
    pub fn builds(&self) -> u32 {
        self.builds
    }

    /// Allocates against `external` (N, N·m about the origin), reusing the
    /// solver of the previous call.
    pub fn solve(&mut self, external: &Wrench) -> Result<Allocation, InputError> {
        verify::validate_wrench(external)?;
        let start = Instant::now();
        if let Some(mut a) = super::zero_load(&self.grasp, external, &self.settings) {
            a.solve_time = start.elapsed();
            return Ok(a);
        }
        let scaling = Scaling::of(&self.grasp, external);
        let mut run = match &self.engine {
            Engine::General(layout) => {
                let grasp = &self.grasp;
                let settings = &self.settings;
                let judge_fn = |o: &Outcome| judge(layout, grasp, external, settings, &scaling, o);
                let updated = self
                    .solver
                    .as_mut()
                    .is_some_and(|s| s.update_b(&layout.rhs(grasp, external, &scaling)).is_ok());
                let program =
                    (!updated).then(|| layout.program(grasp, external, settings, &scaling));
                first_attempt(
                    &mut self.solver,
                    &mut self.builds,
                    program.as_ref(),
                    settings,
                    judge_fn,
                )
                .unwrap_or_else(|spent| {
                    let program = layout.program(grasp, external, settings, &scaling);
                    solve::retry(&program, settings.max_iterations, judge_fn, spent)
                })
            }
            Engine::Screw => match ScrewPath::new(&self.grasp, external, &self.settings) {
                Ok(path) => {
                    let grasp = &self.grasp;
                    let settings = &self.settings;
                    let program = path.program(grasp, settings);
                    let judge_fn = |o: &Outcome| path.judge(grasp, external, settings, o);
                    let updated = self.solver.as_mut().is_some_and(|s| {
                        s.update_b(&program.b).is_ok() && s.update_q(&program.q).is_ok()
                    });
                    let fresh = (!updated).then_some(&program);
                    first_attempt(
                        &mut self.solver,
                        &mut self.builds,
                        fresh,
                        settings,
                        judge_fn,
                    )
                    .unwrap_or_else(|spent| {
                        solve::retry(&program, settings.max_iterations, judge_fn, spent)
                    })
                }
                // Unreachable for a grasp the screw path accepted at
                // construction (only the load changed); solved the general way.
                Err(_) => {
                    let mut a = super::model::solve_general(&self.grasp, external, &self.settings);
                    a.solve_time = start.elapsed();
                    return Ok(a);
                }
            },
        };
        if matches!(run.verdict, Verdict::Trouble(_)) && matches!(self.engine, Engine::Screw) {
            // As allocate does: the general path takes over from a failed screw path.
            let mut a = super::model::solve_general(&self.grasp, external, &self.settings);
            a.iterations += run.iterations;
            a.path = Path::GeneralFallback(super::types::Fallback::ScrewPathFailed);
            a.solve_time = start.elapsed();
            return Ok(a);
        }
        run.attempts = run.attempts.max(1);
        let mut a = run.into_allocation(self.settings.objective, self.path);
        a.solve_time = start.elapsed();
        Ok(a)
    }

    /// Replaces the contact data. Returns `true` when the solver was kept
    /// (same structure: models, which bounds exist, objective; only values
    /// changed) and `false` when it will be rebuilt at the next solve.
    pub fn update_grasp(&mut self, grasp: Grasp) -> Result<bool, InputError> {
        let (engine, path) = choose_engine(&grasp, &self.settings)?;
        let kept = match (&engine, &self.engine, self.solver.as_mut()) {
            (Engine::General(new), Engine::General(old), Some(solver)) if new == old => {
                // A and P do not depend on the load: any wrench will do here.
                let probe = Wrench::ZERO;
                let scaling = Scaling::of(&grasp, &probe);
                let program = new.program(&grasp, &probe, &self.settings, &scaling);
                update_matrices(solver, &program)
            }
            (Engine::Screw, Engine::Screw, Some(solver)) => {
                let probe = Wrench::ZERO;
                match ScrewPath::new(&grasp, &probe, &self.settings) {
                    Ok(p) => update_matrices(solver, &p.program(&grasp, &self.settings)),
                    Err(_) => false,
                }
            }
            _ => false,
        };
        if !kept {
            self.solver = None;
        }
        self.grasp = grasp;
        self.engine = engine;
        self.path = path;
        Ok(kept)
    }
}

fn choose_engine(grasp: &Grasp, settings: &Settings) -> Result<(Engine, Path), InputError> {
    let probe = Wrench::ZERO;
    let general = || (Engine::General(Layout::new(grasp, settings)), Path::General);
    Ok(match settings.path {
        PathChoice::General => general(),
        PathChoice::Screw => match ScrewPath::new(grasp, &probe, settings) {
            Ok(_) => (Engine::Screw, Path::Screw),
            Err(reason) => {
                return Err(InputError::new(
                    "path",
                    format!("the screw path does not apply to this grasp: {reason}"),
                ));
            }
        },
        PathChoice::Auto => match ScrewPath::new(grasp, &probe, settings) {
            Ok(_) => (Engine::Screw, Path::Screw),
            Err(reason) => {
                let (e, p) = general();
                (
                    e,
                    if grasp.len() == 3 {
                        Path::GeneralFallback(reason)
                    } else {
                        p
                    },
                )
            }
        },
    })
}

/// Overwrites A and P in `solver` if `program` has their sparsity patterns.
fn update_matrices(solver: &mut DefaultSolver<Real>, program: &ConeProgram) -> bool {
    let same = |a: &clarabel::algebra::CscMatrix<Real>, b: &clarabel::algebra::CscMatrix<Real>| {
        a.colptr == b.colptr && a.rowval == b.rowval
    };
    same(&solver.data.A, &program.a)
        && same(&solver.data.P, &program.p)
        && solver.update_A(&program.a.nzval).is_ok()
        && solver.update_P(&program.p.nzval).is_ok()
        && solver.update_q(&program.q).is_ok()
}

/// The first attempt with the kept solver (or a new one from `fresh`):
/// `Ok(run)` when conclusive, `Err(iterations spent)` when a robust retry
/// is needed.
fn first_attempt(
    slot: &mut Option<DefaultSolver<Real>>,
    builds: &mut u32,
    fresh: Option<&ConeProgram>,
    settings: &Settings,
    judge: impl Fn(&Outcome) -> Verdict,
) -> Result<Run, u32> {
    if let Some(program) = fresh {
        *slot = DefaultSolver::new(
            &program.p,
            &program.q,
            &program.a,
            &program.b,
            &program.cones,
            solve::fast_settings(settings.max_iterations, program.is_quadratic()),
        )
        .ok();
        *builds += 1;
    }
    let Some(solver) = slot.as_mut() else {
        return Err(0);
    };
    solver.solve();
    let iterations = solver.solution.iterations;
    let outcome = solve::outcome_of(solver);
    if outcome.is_almost() {
        return Err(iterations);
    }
    let verdict = judge(&outcome);
    if verdict.is_conclusive() {
        Ok(Run {
            verdict,
            iterations,
            attempts: 1,
        })
    } else {
        Err(iterations)
    }
}
