//! Repeated solves for one grasp: a control loop's allocator.
//!
//! Three savings over fresh solves, in order of size:
//!
//! 1. **Contact screening** (the linear objectives, general path). At an
//!    optimum most contacts of a large grasp carry no force. After each full
//!    solve the allocator keeps the support: the contacts that carried load
//!    or were close to it (dual slack under [`SUPPORT_SLACK`] of its scale).
//!    The next cycle solves only those; the answer is accepted when every
//!    contact left out satisfies its KKT condition under the returned twist
//!    (dual slack ≥ 0 to [`KKT_TOL`]), which makes the padded solution
//!    optimal for the whole grasp. Otherwise the full program is solved and
//!    the support updated.
//! 2. **Kept solvers**: the clarabel solvers are kept, and each cycle's
//!    program is handed to them with clarabel's data updates; the sparsity
//!    pattern, equilibration and symbolic factorisation are reused. New
//!    contact data that keeps the structure (same models, same bounds
//!    present, same objective) is taken the same way.
//! 3. **Cached geometry and warm starts**: the screw path's §5 basis, map
//!    and the dense form of its program are computed once per grasp, only
//!    the load term per cycle; the dense interior-point method solves it,
//!    warm-started from the last cycle's optimum, and the kept clarabel
//!    solver only when that does not conclude.
//!
//! clarabel has no warm start: every solve still begins from its default
//! point. Every answer goes through the same polish and independent check
//! as a fresh one, and anything inconclusive is handed to a fresh
//! allocation, so the answers are those of [`super::allocate`].

use std::time::Instant;

use super::clarabel::{Outcome, Run, Solver, Sparse, fast_settings};
use super::conclude::{self, Context};
use super::dispatch::{self, Choice, Plan};
use super::formulation::Formulation;
use super::general::contact_space::ContactSpace;
use super::general::wrench_space::{WrenchSpace, dual_slacks};
use super::screw::dense_ipm::{DenseProgram, DenseSolution};
use super::screw::program::ScrewForm;
use super::settings::{EngineChoice, Objective, Settings, Task};
use super::solution::{AllocateError, Allocation, Engine, Status};
use super::solve::{self, Solved};
use crate::grasp::Grasp;
use crate::math::Real;
use crate::scaled::Local;
use crate::spatial::Wrench;

/// A contact with dual slack under this fraction of the slacks' scale stays
/// in the support: it may start carrying load soon.
const SUPPORT_SLACK: Real = 0.05;

/// A left-out contact's dual slack may fall this far (relative) below zero
/// and still count as satisfying its KKT condition: the solver's accuracy.
const KKT_TOL: Real = 1e-9;

/// The reduced program over a support.
struct Screen {
    /// Indices (into the grasp) of the contacts kept.
    support: Vec<usize>,
    /// Those contacts, as a grasp.
    grasp: Grasp,
    solver: Option<Solver>,
}

/// An allocator for one grasp whose external wrench (and contact data)
/// changes every cycle. Gives the answers [`super::allocate`] gives.
///
/// ```
/// use screwgrasp::{Contact, Grasp, ReusableAllocator, Settings, Status, Task, Vector3, Wrench};
/// let feet = [(0.3, 0.2), (0.3, -0.2), (-0.3, 0.2), (-0.3, -0.2)]
///     .map(|(x, y)| Contact::point(Vector3::new(x, y, 0.0), Vector3::z(), 0.6).unwrap());
/// let grasp = Grasp::new(feet.to_vec()).unwrap();
/// let mut alloc = ReusableAllocator::new(grasp, Task::default(), Settings::default()).unwrap();
/// for k in 0..5 {
///     let sway = 0.02 * k as f64;
///     let load = Wrench::new(Vector3::new(sway, 0.0, -120.0), Vector3::new(0.0, 1.0, 0.0));
///     assert!(matches!(alloc.solve(&load).unwrap().status, Status::Optimal(_)));
/// }
/// ```
pub struct ReusableAllocator {
    grasp: Grasp,
    task: Task,
    settings: Settings,
    plan: Plan,
    solver: Option<Solver>,
    warm: Option<DenseSolution>,
    screen: Option<Box<Screen>>,
    builds: u32,
    screened: u32,
}

impl ReusableAllocator {
    /// An allocator for `grasp` with `task` and `settings` (the path choice
    /// is made once, here, as [`super::allocate`] would make it).
    pub fn new(
        grasp: Grasp,
        task: Task,
        settings: Settings,
    ) -> Result<ReusableAllocator, AllocateError> {
        settings.validate()?;
        task.validate()?;
        let plan = dispatch::plan(&grasp, &task, &settings)?;
        Ok(ReusableAllocator {
            grasp,
            task,
            settings,
            plan,
            solver: None,
            warm: None,
            screen: None,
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
    /// solvers, warm starts and support of the previous calls.
    pub fn solve(&mut self, external: &Wrench) -> Result<Allocation, AllocateError> {
        dispatch::validate(external, &self.task, &self.settings)?;
        let start = Instant::now();
        if let Some(mut a) = dispatch::exact(&self.grasp, external, &self.task) {
            a.solver.solve_time = start.elapsed();
            return Ok(a);
        }
        let ctx = Context::new(&self.grasp, external, self.task);
        let kept = Kept {
            solver: &mut self.solver,
            builds: &mut self.builds,
            settings: &self.settings,
        };
        let first = match &self.plan.choice {
            Choice::Screw(layout, dense) => {
                let f = Formulation::Screw(layout, ScrewForm::new(layout, &ctx));
                screw_cycle(&f, dense.as_ref(), &mut self.warm, kept, &ctx)
            }
            Choice::General => match self.task.objective {
                Objective::MinForceNorm => {
                    let f = Formulation::Contact(ContactSpace::new(&ctx));
                    kept.attempt(&f, &ctx).map(|(run, _)| clarabel_solved(run))
                }
                _ => wrench_cycle(&mut self.screen, &mut self.screened, kept, &ctx),
            },
        };
        let mut a = match first {
            Ok(solved) => dispatch::allocation(solved, self.task.objective, self.plan.path),
            // Not conclusive with the kept solver: everything a fresh
            // allocation would try (robust settings, the other formulation).
            Err(spent) => {
                let mut a = dispatch::allocate_planned(
                    &self.plan,
                    &self.grasp,
                    external,
                    &self.task,
                    &self.settings,
                );
                a.solver.iterations = a.solver.iterations.saturating_add(spent);
                a.solver.attempts = a.solver.attempts.saturating_add(1);
                a
            }
        };
        a.solver.solve_time = start.elapsed();
        Ok(a)
    }

    /// Replaces the contact data. Returns `true` when the kept solver can
    /// take the new grasp's program (same structure: models, which bounds
    /// exist, objective; only values changed) and `false` when it will be
    /// rebuilt at the next solve. The screened support is dropped either way.
    pub fn update_grasp(&mut self, grasp: Grasp) -> Result<bool, AllocateError> {
        let plan = dispatch::plan(&grasp, &self.task, &self.settings)?;
        let probe = Wrench::ZERO;
        let ctx = Context::new(&grasp, &probe, self.task);
        let program = match &plan.choice {
            Choice::Screw(layout, _) => ScrewForm::new(layout, &ctx).program,
            Choice::General => Formulation::general(&ctx).program().clone(),
        };
        let kept = self
            .solver
            .as_ref()
            .is_some_and(|s| s.same_pattern(&Sparse::of(&program)));
        if !kept {
            self.solver = None;
        }
        self.screen = None;
        self.grasp = grasp;
        self.plan = plan;
        Ok(kept)
    }
}

/// A clarabel run's result.
fn clarabel_solved(run: Run) -> Solved {
    Solved {
        run,
        engine: Engine::Clarabel,
        warm: None,
    }
}

impl Screen {
    fn new(grasp: &Grasp, support: Vec<usize>) -> Option<Screen> {
        let sub = Grasp::new(support.iter().map(|&i| grasp.contacts()[i]).collect()).ok()?;
        Some(Screen {
            grasp: sub,
            support,
            solver: None,
        })
    }
}

/// The support of a full wrench-space answer: contacts that carry load,
/// have a lower bound, or whose dual slack is small. `None` when that is
/// every contact (nothing to gain).
fn support_of(run: &Run, ctx: &Context<'_>, x: &[Real]) -> Option<Vec<usize>> {
    let Status::Optimal(optimum) = &run.status else {
        return None;
    };
    let contacts = &optimum.contacts;
    let top = contacts.iter().map(|c| c.normal_force).fold(0.0, Real::max);
    let (slacks, scale) = dual_slacks(ctx, x.get(..6)?);
    let support: Vec<usize> = (0..ctx.grasp.len())
        .filter(|&i| {
            contacts[i].normal_force > 1e-6 * top
                || ctx.grasp.contacts()[i].min_normal_force > 0.0
                || !(slacks[i] > SUPPORT_SLACK * scale)
        })
        .collect();
    (!support.is_empty() && support.len() < ctx.grasp.len()).then_some(support)
}

/// Solves the screened support; the run when its answer extends to an
/// optimum of the whole grasp, `None` when the full program is needed.
fn try_screen(
    screen: &mut Screen,
    ctx: &Context<'_>,
    settings: &Settings,
    builds: &mut u32,
) -> Option<Run> {
    let sub = Context::new(&screen.grasp, ctx.external, ctx.task);
    let f = Formulation::Wrench(WrenchSpace::new(&sub));
    let (run, outcome) = attempt(&mut screen.solver, builds, &f, &sub, settings).ok()?;
    let (Status::Optimal(_), Outcome::Solved { point, .. }) = (&run.status, &outcome) else {
        return None;
    };
    // KKT for the contacts left out: dual slack ≥ 0 under the twist, all in
    // the support's scaled units.
    let whole = Context::with_scaling(ctx.grasp, ctx.external, ctx.task, sub.scaling);
    let (slacks, scale) = dual_slacks(&whole, point.x.get(..6)?);
    let mut kept = vec![false; ctx.grasp.len()];
    for &i in &screen.support {
        kept[i] = true;
    }
    let ok = (0..ctx.grasp.len()).all(|i| kept[i] || slacks[i] >= -KKT_TOL * scale.max(1e-300));
    if !ok {
        return None;
    }
    // The support's forces, in the whole grasp's units; zeros elsewhere.
    let unit = sub.scaling.force / ctx.scaling.force;
    let mut locals = vec![Local::zeros(); ctx.grasp.len()];
    let Formulation::Wrench(w) = &f else {
        return None;
    };
    for (k, v) in w.locals(&sub, point).into_iter().enumerate() {
        locals[screen.support[k]] = v * unit;
    }
    let status = conclude::optimum(ctx, locals);
    matches!(status, Status::Optimal(_)).then_some(Run {
        status,
        iterations: run.iterations,
        attempts: 1,
    })
}

/// A kept clarabel solver, the count of solvers built, and the settings.
struct Kept<'a> {
    solver: &'a mut Option<Solver>,
    builds: &'a mut u32,
    settings: &'a Settings,
}

impl Kept<'_> {
    /// One attempt with the kept solver, given this cycle's program (or a
    /// new solver when there is none or its pattern differs): `Ok` with the
    /// run and clarabel's outcome when conclusive, `Err(iterations spent)`
    /// otherwise.
    fn attempt(self, f: &Formulation<'_>, ctx: &Context<'_>) -> Result<(Run, Outcome), u32> {
        attempt(self.solver, self.builds, f, ctx, self.settings)
    }
}

/// One screw-path cycle: the dense method from the last cycle's optimum,
/// the kept clarabel solver where it does not conclude.
fn screw_cycle(
    f: &Formulation<'_>,
    dense: Option<&DenseProgram>,
    warm: &mut Option<DenseSolution>,
    kept: Kept<'_>,
    ctx: &Context<'_>,
) -> Result<Solved, u32> {
    let tried = match (dense, kept.settings.engine) {
        (Some(d), EngineChoice::Auto) => {
            Some(solve::dense(f, d, ctx, kept.settings, warm.as_ref()))
        }
        _ => None,
    };
    let spent = match tried {
        Some(Ok(solved)) => {
            warm.clone_from(&solved.warm);
            return Ok(solved);
        }
        Some(Err(spent)) => spent,
        None => 0,
    };
    *warm = None;
    kept.attempt(f, ctx)
        .map(|(mut run, _)| {
            run.iterations = run.iterations.saturating_add(spent);
            run.attempts = run.attempts.saturating_add(u32::from(tried.is_some()));
            clarabel_solved(run)
        })
        .map_err(|more| more.saturating_add(spent))
}

/// One wrench-space cycle: the screened support where it answers, else the
/// whole program with the kept solver, whose answer gives the next support.
fn wrench_cycle(
    screen: &mut Option<Box<Screen>>,
    screened: &mut u32,
    kept: Kept<'_>,
    ctx: &Context<'_>,
) -> Result<Solved, u32> {
    let answered = screen
        .as_mut()
        .and_then(|sc| try_screen(sc, ctx, kept.settings, &mut *kept.builds));
    if let Some(run) = answered {
        *screened = screened.saturating_add(1);
        return Ok(clarabel_solved(run));
    }
    let f = Formulation::Wrench(WrenchSpace::new(ctx));
    let full = kept.attempt(&f, ctx);
    *screen = match &full {
        Ok((run, Outcome::Solved { point, .. })) => support_of(run, ctx, &point.x)
            .and_then(|s| Screen::new(ctx.grasp, s))
            .map(Box::new),
        _ => None,
    };
    full.map(|(run, _)| clarabel_solved(run))
}

/// One attempt with the kept solver, given this cycle's program (or a new
/// solver when there is none or its pattern differs): `Ok` with the run
/// and clarabel's outcome when conclusive, `Err(iterations spent)` otherwise.
fn attempt(
    slot: &mut Option<Solver>,
    builds: &mut u32,
    f: &Formulation<'_>,
    ctx: &Context<'_>,
    settings: &Settings,
) -> Result<(Run, Outcome), u32> {
    let program = f.program();
    let updated = slot.as_mut().is_some_and(|s| s.update(program));
    if !updated {
        let clarabel = fast_settings(f.form(), program.is_quadratic(), settings.max_iterations);
        *slot = Solver::new(Sparse::of(program), clarabel);
        *builds = builds.saturating_add(1);
    }
    let Some(solver) = slot.as_mut() else {
        return Err(0);
    };
    let (outcome, iterations) = solver.solve();
    if outcome.is_almost() {
        return Err(iterations);
    }
    let status = f.judge(ctx, &outcome);
    if matches!(status, Status::SolverFailure(_)) {
        Err(iterations)
    } else {
        Ok((
            Run {
                status,
                iterations,
                attempts: 1,
            },
            outcome,
        ))
    }
}
