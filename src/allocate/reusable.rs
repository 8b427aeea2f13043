//! Repeated solves for one grasp: a control loop's allocator.
//!
//! Three savings over fresh solves, in order of size:
//!
//! 1. **Warm starts**: the structured interior-point method starts each
//!    cycle from the last cycle's optimum (its `s` and `z` moved a little
//!    into the interior), on every path and at every size; the loads of a
//!    control loop move little between cycles, so it needs a few
//!    iterations where a cold start needs a dozen.
//! 2. **Contact screening** (the linear objectives, general path). At an
//!    optimum most contacts of a large grasp carry no force. After each full
//!    solve the allocator keeps the support: the contacts that carried load
//!    or were close to it (dual slack under [`SUPPORT_SLACK`] of its scale).
//!    The next cycle solves only those; the answer is accepted when every
//!    contact left out satisfies its KKT condition under the returned twist
//!    (dual slack ≥ 0 to [`super::general::support::KKT_TOL`]), which makes the padded solution
//!    optimal for the whole grasp. Otherwise the full program is solved and
//!    the support updated; on `auto`, a `min_normal_sum` grasp of
//!    [`super::general::support::GENERATE_MIN`] contacts or more is solved
//!    by contact generation instead, starting from the support grown by
//!    the contacts whose conditions failed, and the next support taken
//!    from its last twist (the `reusable_swinging` bench, a load swinging
//!    so far that half the screens fail, 1000 contacts: 0.46 ms a
//!    cycle against 2.07 ms with the whole program warm-started and 0.58
//!    ms for fresh allocations).
//! 3. **Kept solvers and cached geometry**: where clarabel has to answer,
//!    its solver is kept and each cycle's program handed to it with its
//!    data updates (pattern, equilibration and symbolic factorisation
//!    reused); the screw path's §5 basis and map are computed once per
//!    grasp, only the load term per cycle.
//!
//! With agents' limits a second allocator keeps the relaxation without
//! them, solved first while the limits do not bind; after a cycle where one
//! binds, the whole program goes first (screening is for the relaxation
//! only: an agent's limits couple its contacts).
//!
//! Every answer goes through the same polish and independent check as a
//! fresh one, and anything inconclusive is handed to a fresh allocation,
//! so the answers are those of [`super::allocate`].

use std::time::Instant;

use super::clarabel::{Outcome, Run, Solver, Sparse, fast_settings};
use super::conclude::Context;
use super::dispatch::{self, Choice, Plan};
use super::formulation::{Formulation, in_wrench_space};
use super::general::support::{self, violations};
use super::general::wrench_space::{Pricing, WrenchSpace, dual_slacks};
use super::program::Point;
use super::screw::program::ScrewForm;
use super::settings::{EngineChoice, Settings, Task};
use super::solution::{AllocateError, Allocation, Engine, Status};
use super::solve::{self, Solved};
use super::structured::method::Options;
use crate::grasp::Grasp;
use crate::math::Real;
use crate::spatial::Wrench;

/// A contact with dual slack under this fraction of the slacks' scale stays
/// in the support: it may start carrying load soon.
const SUPPORT_SLACK: Real = 0.05;

/// What is kept for one program between cycles: the structured method's
/// last point and, where clarabel answered, its solver.
#[derive(Default)]
struct Kept {
    warm: Option<Point>,
    solver: Option<Solver>,
}

/// The reduced program over a support.
struct Screen {
    /// Indices (into the grasp) of the contacts kept.
    support: Vec<usize>,
    /// Those contacts, as a grasp.
    grasp: Grasp,
    kept: Kept,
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
    kept: Kept,
    screen: Option<Box<Screen>>,
    builds: u32,
    screened: u32,
    /// For a grasp with agents' limits: the allocator of the relaxation
    /// without them, tried first ([`dispatch::within_limits`]) unless the
    /// last cycle's limits bound.
    relaxed: Option<Box<ReusableAllocator>>,
    /// Whether an agent's limit was active (or blocked) in the last cycle:
    /// the next one then solves the whole program first, since a limit
    /// that binds in one cycle of a control loop mostly binds in the next.
    bound: bool,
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
        let relaxed = if grasp.has_agent_limits() {
            let r = ReusableAllocator::new(grasp.without_agents(), task, settings)?;
            Some(Box::new(r))
        } else {
            None
        };
        Ok(ReusableAllocator {
            grasp,
            task,
            settings,
            plan,
            kept: Kept::default(),
            screen: None,
            builds: 0,
            screened: 0,
            relaxed,
            bound: false,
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
    /// warm starts, solvers and support of the previous calls. With agents'
    /// limits, the relaxation without them is solved first, as
    /// [`super::allocate`] does, except after a cycle where a limit bound:
    /// then the whole program is (so where no limit binds after all, the
    /// answer can differ from [`super::allocate`]'s by the solver's
    /// tolerance, not more).
    pub fn solve(&mut self, external: &Wrench) -> Result<Allocation, AllocateError> {
        dispatch::validate(external, &self.task, &self.settings)?;
        let start = Instant::now();
        let relaxed = match self.relaxed.as_mut() {
            Some(r) if !self.bound => r,
            _ => {
                let a = self.solve_whole(external, start)?;
                self.bound = binds(&a);
                return Ok(a);
            }
        };
        let first = relaxed.solve(external)?;
        let mut a = match dispatch::within_limits(&self.grasp, external, &self.task, first) {
            Ok(a) => a,
            Err(spent) => dispatch::with_cost_of(self.solve_whole(external, start)?, spent),
        };
        self.bound = binds(&a);
        a.solver.solve_time = start.elapsed();
        Ok(a)
    }

    /// [`ReusableAllocator::solve`] of the whole program, agents' limits
    /// included; its time counted from `start`.
    fn solve_whole(
        &mut self,
        external: &Wrench,
        start: Instant,
    ) -> Result<Allocation, AllocateError> {
        if let Some(mut a) = dispatch::exact(&self.grasp, external, &self.task) {
            a.solver.solve_time = start.elapsed();
            return Ok(a);
        }
        let ctx = Context::new(&self.grasp, external, self.task);
        // Screening drops idle contacts (wrench space only); an agent's
        // limits couple its contacts, so grasps with agents always solve
        // whole.
        let screening = matches!(self.plan.choice, Choice::General)
            && in_wrench_space(self.task.objective)
            && self.grasp.agents().iter().all(|a| !a.constrains());
        let answered = self
            .screen
            .as_mut()
            .filter(|_| screening)
            .map(|sc| try_screen(sc, &ctx, &self.settings, &mut self.builds));
        let first = match answered {
            Some(Ok(run)) => {
                self.screened = self.screened.saturating_add(1);
                Ok(run)
            }
            not_screened => {
                let choice = &self.plan.choice;
                let (kept, builds) = (&mut self.kept, &mut self.builds);
                let full = if screening && support::applies(&ctx, &self.settings) {
                    let seed = not_screened.and_then(Result::err).unwrap_or_default();
                    generated_or_cycle(choice, &ctx, &self.settings, &seed, kept, builds)
                } else {
                    cycle(&whole(choice, &ctx), &ctx, &self.settings, kept, builds)
                };
                if screening {
                    // A new support from the full answer's twist.
                    self.screen = match &full {
                        Ok((solved, Some(x))) => support_of(&solved.run, &ctx, x)
                            .and_then(|s| Screen::new(&self.grasp, s))
                            .map(Box::new),
                        _ => None,
                    };
                }
                full.map(|(solved, _)| solved)
            }
        };
        let mut a = match first {
            Ok(solved) => dispatch::allocation(solved, self.task.objective, self.plan.path),
            // Not conclusive with what is kept: everything a fresh
            // allocation would try (robust settings, the other formulation).
            Err(spent) => {
                let mut a = dispatch::allocate_whole(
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

    /// Replaces the contact data. Returns `true` when a kept clarabel
    /// solver can take the new grasp's program (same structure: models,
    /// which bounds exist, objective; only values changed) and `false` when
    /// there is none (the structured method keeps only its warm start) or
    /// it will be rebuilt at the next solve. The screened support is dropped either
    /// way; the warm start is kept (a program of another structure ignores
    /// it).
    pub fn update_grasp(&mut self, grasp: Grasp) -> Result<bool, AllocateError> {
        let plan = dispatch::plan(&grasp, &self.task, &self.settings)?;
        let probe = Wrench::ZERO;
        let ctx = Context::new(&grasp, &probe, self.task);
        let program = match &plan.choice {
            Choice::Screw(layout) => ScrewForm::new(layout, &ctx).program,
            Choice::General => Formulation::general(&ctx).program().clone(),
        };
        let kept = self
            .kept
            .solver
            .as_ref()
            .is_some_and(|s| s.same_pattern(&Sparse::of(&program)));
        if !kept {
            self.kept.solver = None;
        }
        self.screen = None;
        self.relaxed = match (grasp.has_agent_limits(), self.relaxed.take()) {
            (false, _) => None,
            (true, Some(mut r)) => {
                r.update_grasp(grasp.without_agents())?;
                Some(r)
            }
            (true, None) => Some(Box::new(ReusableAllocator::new(
                grasp.without_agents(),
                self.task,
                self.settings,
            )?)),
        };
        self.grasp = grasp;
        self.plan = plan;
        Ok(kept)
    }
}

/// The whole program of the planned path. Built only where it is solved:
/// on a large grasp its O(N) build would be much of a screened cycle.
fn whole<'a>(choice: &'a Choice, ctx: &Context<'_>) -> Formulation<'a> {
    match choice {
        Choice::Screw(layout) => Formulation::Screw(layout, ScrewForm::new(layout, ctx)),
        Choice::General => Formulation::general(ctx),
    }
}

/// Whether an agent's limit is active in `a`, or takes part in its
/// certificate.
fn binds(a: &Allocation) -> bool {
    match &a.status {
        Status::Optimal(o) => o.agents.iter().any(|x| !x.active_limits.is_empty()),
        Status::Infeasible(c) => !c.blocking.is_empty(),
        Status::SolverFailure(_) => false,
    }
}

/// One cycle of one program: the structured method from the last cycle's
/// point, then the kept clarabel solver where it does not conclude. `Ok`
/// with the answer and the point it came from (for the support), `Err`
/// with the iterations spent.
fn cycle(
    f: &Formulation<'_>,
    ctx: &Context<'_>,
    settings: &Settings,
    kept: &mut Kept,
    builds: &mut u32,
) -> Result<(Solved, Option<Vec<Real>>), u32> {
    let mut spent = 0;
    if dispatch::engine_for(ctx, settings) != EngineChoice::Clarabel {
        let options = Options::with_limit(settings.max_iterations);
        match solve::structured(f, ctx, &options, kept.warm.as_ref()) {
            Ok(solved) => {
                kept.warm.clone_from(&solved.warm);
                let x = solved.warm.as_ref().map(|p| p.x.clone());
                return Ok((solved, x));
            }
            Err(iterations) => {
                kept.warm = None;
                spent = iterations;
                if settings.engine == EngineChoice::Structured {
                    return Err(spent);
                }
            }
        }
    }
    attempt(&mut kept.solver, builds, f, ctx, settings)
        .map(|(mut run, outcome)| {
            run.iterations = run.iterations.saturating_add(spent);
            run.attempts = run.attempts.saturating_add(u32::from(spent > 0));
            let x = match outcome {
                Outcome::Solved { point, .. } => Some(point.x),
                _ => None,
            };
            (
                Solved {
                    run,
                    engine: Engine::Clarabel,
                    warm: None,
                },
                x,
            )
        })
        .map_err(|more| more.saturating_add(spent))
}

/// A large `min_normal_sum` grasp's cycle without a support that answers:
/// contact generation (its rounds are a few small programs, cheaper than
/// the whole program even warm-started: module docs), from `seed` (the failed support
/// grown by the contacts that broke it; empty: as [`super::allocate`]
/// starts), with its last twist for the next support; [`cycle`] on the
/// whole program, the rounds' cost counted, where it does not conclude.
fn generated_or_cycle(
    choice: &Choice,
    ctx: &Context<'_>,
    settings: &Settings,
    seed: &[usize],
    kept: &mut Kept,
    builds: &mut u32,
) -> Result<(Solved, Option<Vec<Real>>), u32> {
    match support::generate(ctx, settings, seed) {
        Ok(generated) => Ok((generated.solved, generated.twist)),
        Err(spent) => match cycle(&whole(choice, ctx), ctx, settings, kept, builds) {
            Ok((mut solved, x)) => {
                dispatch::add_cost(&mut solved.run, &spent);
                Ok((solved, x))
            }
            Err(more) => Err(more.saturating_add(spent.iterations)),
        },
    }
}

impl Screen {
    fn new(grasp: &Grasp, support: Vec<usize>) -> Option<Screen> {
        let sub = Grasp::new(support.iter().map(|&i| grasp.contacts()[i]).collect()).ok()?;
        Some(Screen {
            grasp: sub,
            support,
            kept: Kept::default(),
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
    let (slacks, scale) = dual_slacks(ctx, x.get(..6)?, Pricing::Point);
    let support: Vec<usize> = (0..ctx.grasp.len())
        .filter(|&i| {
            contacts[i].normal_force > 1e-6 * top
                || ctx.grasp.contacts()[i].min_normal_force > 0.0
                || !(slacks[i] > SUPPORT_SLACK * scale)
        })
        .collect();
    (!support.is_empty() && support.len() < ctx.grasp.len()).then_some(support)
}

/// Solves the screened support: `Ok` with the run when its answer extends
/// to an optimum of the whole grasp; otherwise `Err` with the support grown
/// by the contacts whose KKT conditions failed (empty when the support's
/// own solve did not give an optimum), where contact generation may start.
fn try_screen(
    screen: &mut Screen,
    ctx: &Context<'_>,
    settings: &Settings,
    builds: &mut u32,
) -> Result<Solved, Vec<usize>> {
    let sub = Context::new(&screen.grasp, ctx.external, ctx.task);
    let f = Formulation::Wrench(WrenchSpace::new(&sub));
    let Ok((solved, Some(x))) = cycle(&f, &sub, settings, &mut screen.kept, builds) else {
        return Err(Vec::new());
    };
    let (Status::Optimal(opt), Some(lambda)) = (&solved.run.status, x.get(..6)) else {
        return Err(Vec::new());
    };
    // KKT for the contacts left out: dual slack ≥ 0 under the twist, all in
    // the support's scaled units.
    let whole = Context::with_scaling(ctx.grasp, ctx.external, ctx.task, sub.scaling);
    let mut kept = vec![false; ctx.grasp.len()];
    for &i in &screen.support {
        kept[i] = true;
    }
    let violated = violations(&whole, lambda, Pricing::Point, &kept);
    if !violated.is_empty() {
        return Err(support::grown(&screen.support, &violated));
    }
    let status = support::padded(ctx, &screen.support, &opt.contacts);
    if !matches!(status, Status::Optimal(_)) {
        return Err(Vec::new());
    }
    Ok(Solved {
        run: Run {
            status,
            iterations: solved.run.iterations,
            attempts: 1,
        },
        engine: solved.engine,
        warm: None,
    })
}

/// One attempt with the kept clarabel solver, given this cycle's program
/// (or a new solver when there is none or its pattern differs): `Ok` with
/// the run and clarabel's outcome when conclusive, `Err(iterations spent)`
/// otherwise.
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
