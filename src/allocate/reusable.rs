//! Repeated solves for one grasp: a control loop's allocator.
//!
//! Three savings over fresh solves, in order of size:
//!
//! 1. **Contact screening** (the linear objectives, general path). At an
//!    optimum most contacts of a large grasp carry no force. After each full
//!    solve the allocator keeps the support: the contacts that carried load
//!    or were close to it (dual slack under 5 % of its scale). The next cycle
//!    solves only those; the answer is accepted when every contact left out
//!    satisfies its KKT condition under the returned twist (dual slack ≥ 0
//!    to 1e-9), which makes the padded solution optimal for the whole grasp.
//!    Otherwise the full program is solved and the support updated.
//! 2. **Data updates**: the external wrench enters each program only through
//!    one vector (`b`, or `q` in wrench space), so the clarabel solvers are
//!    kept and only that vector is replaced with clarabel's data-update API;
//!    the sparsity pattern, equilibration and symbolic factorisation are
//!    reused. Contact data that keeps the structure (same models, same
//!    bounds present, same objective) is updated the same way in `A`, `P`.
//! 3. **Cached geometry**: the screw path's §5 basis, map and the dense
//!    form of its program are computed once per grasp, only the load term
//!    per cycle; the dense interior-point method solves it, warm-started
//!    from the last cycle's optimum, and the kept clarabel solver only
//!    when that does not converge.
//!
//! clarabel has no warm start: every solve still begins from its default
//! point. Every answer goes through the same polish and independent check
//! as a fresh one, and anything inconclusive is handed to a fresh
//! allocation, so the answers are those of [`super::allocate`].

use std::time::Instant;

use clarabel::solver::{DefaultSolver, IPSolver};

use super::dense_ipm::DenseSolution;
use super::model::{Layout, Scaling};
use super::polish::Local;
use super::screw_path::ScrewPath;
use super::solve::{self, ConeProgram, Outcome, Run, Verdict};
use super::types::{Allocation, Objective, Path, PathChoice, Settings};
use super::verify;
use super::wrench_space::{WrenchLayout, dual_slacks};
use crate::error::InputError;
use crate::grasp::Grasp;
use crate::math::Real;
use crate::screw::Wrench;

/// A contact with dual slack under this fraction of the slacks' scale stays
/// in the support: it may start carrying load soon.
const SUPPORT_SLACK: Real = 0.05;

/// A left-out contact's dual slack may fall this far (relative) below zero
/// and still count as satisfying its KKT condition: the solver's accuracy.
const KKT_TOL: Real = 1e-9;

/// A kept clarabel solver.
type Kept = Option<DefaultSolver<Real>>;

/// The program being reused for the whole grasp.
enum Engine {
    /// The screw path (geometry cached; `reload` per cycle), and the dense
    /// method's last optimum, the next cycle's warm start.
    Screw(Box<ScrewPath>, Option<DenseSolution>),
    /// The contact-force program (quadratic objective).
    Primal(Layout),
    /// The wrench-space program (linear objectives), with screening.
    Wrench(WrenchLayout, Option<Box<Screen>>),
}

/// The reduced program over a support.
struct Screen {
    /// Indices (into the grasp) of the contacts kept.
    support: Vec<usize>,
    /// Those contacts, as a grasp.
    grasp: Grasp,
    layout: WrenchLayout,
    solver: Kept,
}

/// An allocator for one grasp whose external wrench (and contact data)
/// changes every cycle. Gives the answers [`super::allocate`] gives.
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
    solver: Kept,
    builds: u32,
    screened: u32,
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
            screened: 0,
        })
    }

    /// The grasp being solved.
    pub fn grasp(&self) -> &Grasp {
        &self.grasp
    }

    /// How many times a clarabel solver was built (setup) so far, for the
    /// whole grasp or a screened support.
    pub fn builds(&self) -> u32 {
        self.builds
    }

    /// How many solves so far were answered by a screened support.
    pub fn screened(&self) -> u32 {
        self.screened
    }

    /// Allocates against `external` (N, N·m about the origin), reusing the
    /// solvers and the support of the previous calls.
    pub fn solve(&mut self, external: &Wrench) -> Result<Allocation, InputError> {
        verify::validate_wrench(external)?;
        let start = Instant::now();
        if let Some(mut a) = super::zero_load(&self.grasp, external, &self.settings)
            .or_else(|| super::coincident_infeasible(&self.grasp, external, &self.settings))
        {
            a.solve_time = start.elapsed();
            return Ok(a);
        }
        let grasp = &self.grasp;
        let settings = &self.settings;
        let scaling = Scaling::of(grasp, external);
        let first = match &mut self.engine {
            Engine::Screw(path, warm) => {
                path.reload(grasp, external);
                let path = &**path;
                // The dense method first, from the last cycle's optimum (no
                // setup to keep); the kept clarabel solver where it does not
                // converge.
                match path.solve_dense(grasp, external, settings, warm.as_ref()) {
                    Ok((run, found)) => {
                        *warm = Some(found);
                        Ok(run)
                    }
                    Err(spent) => {
                        *warm = None;
                        let (b, q) = path.load_vectors(grasp, settings);
                        let judge = |o: &Outcome| path.judge(grasp, external, settings, o);
                        attempt(
                            &mut self.solver,
                            &mut self.builds,
                            settings,
                            judge,
                            |s| s.update_b(&b).is_ok() && s.update_q(&q).is_ok(),
                            || path.program(grasp, settings),
                        )
                        .map(|mut run| {
                            run.iterations = run.iterations.saturating_add(spent);
                            run.attempts = run.attempts.saturating_add(u32::from(path.has_dense()));
                            run
                        })
                        .map_err(|more| more.saturating_add(spent))
                    }
                }
            }
            Engine::Primal(layout) => {
                let layout = &*layout;
                let judge = |o: &Outcome| {
                    super::model::judge(layout, grasp, external, settings, &scaling, o)
                };
                let b = layout.rhs(grasp, external, &scaling);
                attempt(
                    &mut self.solver,
                    &mut self.builds,
                    settings,
                    judge,
                    |s| s.update_b(&b).is_ok(),
                    || layout.program(grasp, external, settings, &scaling),
                )
            }
            Engine::Wrench(layout, screen) => {
                let screened = screen.as_mut().and_then(|sc| {
                    try_screen(sc, grasp, external, settings, &scaling, &mut self.builds)
                });
                match screened {
                    Some(run) => {
                        self.screened = self.screened.saturating_add(1);
                        Ok(run)
                    }
                    None => {
                        let layout = &*layout;
                        let judge =
                            |o: &Outcome| layout.judge(grasp, external, settings, &scaling, o);
                        let q = layout.q(grasp, external, &scaling);
                        let full = attempt(
                            &mut self.solver,
                            &mut self.builds,
                            settings,
                            judge,
                            |s| s.update_q(&q).is_ok(),
                            || layout.program(grasp, external, settings, &scaling),
                        );
                        // A new support from the full answer.
                        *screen = match (&full, self.solver.as_ref()) {
                            (Ok(run), Some(solver)) => {
                                support_of(run, grasp, settings, &scaling, &solver.solution.x)
                                    .and_then(|s| Screen::new(grasp, settings, s))
                                    .map(Box::new)
                            }
                            _ => None,
                        };
                        full
                    }
                }
            }
        };
        let mut a = match first {
            Ok(run) => run.into_allocation(settings.objective, self.path),
            // Not conclusive with the kept solver: everything a fresh
            // allocation would try (robust settings, the other formulation).
            Err(spent) => {
                let mut a = super::allocate(grasp, external, settings)?;
                a.iterations = a.iterations.saturating_add(spent);
                a.attempts = a.attempts.saturating_add(1);
                a
            }
        };
        a.solve_time = start.elapsed();
        Ok(a)
    }

    /// Replaces the contact data. Returns `true` when the solver was kept
    /// (same structure: models, which bounds exist, objective; only values
    /// changed) and `false` when it will be rebuilt at the next solve. The
    /// screened support is dropped either way.
    pub fn update_grasp(&mut self, grasp: Grasp) -> Result<bool, InputError> {
        let (engine, path) = choose_engine(&grasp, &self.settings)?;
        let probe = Wrench::ZERO; // A and P do not depend on the load.
        let scaling = Scaling::of(&grasp, &probe);
        let kept = match (&engine, &self.engine, self.solver.as_mut()) {
            (Engine::Wrench(new, _), Engine::Wrench(old, _), Some(solver)) if new == old => {
                update_matrices(
                    solver,
                    &new.program(&grasp, &probe, &self.settings, &scaling),
                )
            }
            (Engine::Primal(new), Engine::Primal(old), Some(solver)) if new == old => {
                update_matrices(
                    solver,
                    &new.program(&grasp, &probe, &self.settings, &scaling),
                )
            }
            (Engine::Screw(new, _), Engine::Screw(..), Some(solver)) => {
                update_matrices(solver, &new.program(&grasp, &self.settings))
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

impl Screen {
    fn new(grasp: &Grasp, settings: &Settings, support: Vec<usize>) -> Option<Screen> {
        let sub = Grasp::new(support.iter().map(|&i| grasp.contacts()[i]).collect()).ok()?;
        Some(Screen {
            layout: WrenchLayout::new(&sub, settings),
            grasp: sub,
            support,
            solver: None,
        })
    }
}

/// The support of a full wrench-space answer: contacts that carry load,
/// have a lower bound, or whose dual slack is small. `None` when that is
/// every contact (nothing to gain).
fn support_of(
    run: &Run,
    grasp: &Grasp,
    settings: &Settings,
    scaling: &Scaling,
    x: &[Real],
) -> Option<Vec<usize>> {
    let Verdict::Optimal { contacts, .. } = &run.verdict else {
        return None;
    };
    let top = contacts.iter().map(|c| c.normal_force).fold(0.0, Real::max);
    let (slacks, scale) = dual_slacks(grasp, settings, scaling, x.get(..6)?);
    let support: Vec<usize> = (0..grasp.len())
        .filter(|&i| {
            contacts[i].normal_force > 1e-6 * top
                || grasp.contacts()[i].min_normal_force > 0.0
                || !(slacks[i] > SUPPORT_SLACK * scale)
        })
        .collect();
    (!support.is_empty() && support.len() < grasp.len()).then_some(support)
}

/// Solves the screened support; the run when its answer extends to an
/// optimum of the whole grasp, `None` when the full program is needed.
fn try_screen(
    screen: &mut Screen,
    grasp: &Grasp,
    external: &Wrench,
    settings: &Settings,
    scaling: &Scaling,
    builds: &mut u32,
) -> Option<Run> {
    let sub_scaling = Scaling::of(&screen.grasp, external);
    let q = screen.layout.q(&screen.grasp, external, &sub_scaling);
    let updated = screen
        .solver
        .as_mut()
        .is_some_and(|s| s.update_q(&q).is_ok());
    if !updated {
        let p = screen
            .layout
            .program(&screen.grasp, external, settings, &sub_scaling);
        *builds = builds.saturating_add(1);
        screen.solver = new_solver(&p, settings);
    }
    let solver = screen.solver.as_mut()?;
    solver.solve();
    let iterations = solver.solution.iterations;
    let Outcome::Solved {
        x,
        z,
        almost: false,
    } = solve::outcome_of(solver)
    else {
        return None;
    };
    // KKT for the contacts left out: dual slack ≥ 0 under the twist, all in
    // the support's scaled units.
    let (slacks, scale) = dual_slacks(grasp, settings, &sub_scaling, x.get(..6)?);
    let kept: Vec<bool> = (0..grasp.len())
        .map(|i| screen.support.contains(&i))
        .collect();
    let ok = (0..grasp.len()).all(|i| kept[i] || slacks[i] >= -KKT_TOL * scale.max(1e-300));
    if !ok {
        return None;
    }
    // The support's forces, in the whole grasp's units; zeros elsewhere.
    let unit = sub_scaling.force / scaling.force;
    let mut locals = vec![Local::zeros(); grasp.len()];
    for (k, v) in screen.layout.locals(&z).into_iter().enumerate() {
        locals[screen.support[k]] = v * unit;
    }
    let verdict = verify::finish(grasp, external, settings, scaling, locals);
    matches!(verdict, Verdict::Optimal { .. }).then_some(Run {
        verdict,
        iterations,
        attempts: 1,
    })
}

fn choose_engine(grasp: &Grasp, settings: &Settings) -> Result<(Engine, Path), InputError> {
    let probe = Wrench::ZERO;
    let general = || {
        let engine = match settings.objective {
            Objective::MinForceNorm => Engine::Primal(Layout::new(grasp, settings)),
            _ => Engine::Wrench(WrenchLayout::new(grasp, settings), None),
        };
        (engine, Path::General)
    };
    Ok(match settings.path {
        PathChoice::General => general(),
        PathChoice::Screw => match ScrewPath::new(grasp, &probe, settings) {
            Ok(p) => (Engine::Screw(Box::new(p), None), Path::Screw),
            Err(reason) => {
                return Err(InputError::new(
                    "path",
                    format!("the screw path does not apply to this grasp: {reason}"),
                ));
            }
        },
        PathChoice::Auto => match ScrewPath::new(grasp, &probe, settings) {
            Ok(p) => (Engine::Screw(Box::new(p), None), Path::Screw),
            Err(reason) => {
                let (e, p) = general();
                let path = if grasp.len() == 3 {
                    Path::GeneralFallback(reason)
                } else {
                    p
                };
                (e, path)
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
        && solver.update_b(&program.b).is_ok()
}

fn new_solver(program: &ConeProgram, settings: &Settings) -> Kept {
    DefaultSolver::new(
        &program.p,
        &program.q,
        &program.a,
        &program.b,
        &program.cones,
        solve::fast_settings(program, settings.max_iterations),
    )
    .ok()
}

/// One attempt with the kept solver, updated by `update` (or a new one
/// built from `build()` when there is none or the update is refused):
/// `Ok(run)` when conclusive, `Err(iterations spent)` otherwise.
fn attempt(
    slot: &mut Kept,
    builds: &mut u32,
    settings: &Settings,
    judge: impl Fn(&Outcome) -> Verdict,
    update: impl FnOnce(&mut DefaultSolver<Real>) -> bool,
    build: impl FnOnce() -> ConeProgram,
) -> Result<Run, u32> {
    let updated = slot.as_mut().is_some_and(update);
    if !updated {
        *slot = new_solver(&build(), settings);
        *builds = builds.saturating_add(1);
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
