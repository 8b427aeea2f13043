//! Solving one formulation: our own structured interior-point method
//! first where the settings allow it, clarabel's ladder after (or alone).

use super::clarabel::{self, Ladder, Outcome, Run};
use super::conclude::Context;
use super::formulation::Formulation;
use super::program::{Point, Program};
use super::settings::{EngineChoice, Settings};
use super::solution::{Engine, SolverTrouble, Status};
use super::structured::method::{self, Divergence, Found, Options};

/// A finished solve of one formulation: the run and which engine answered.
#[derive(Clone, Debug)]
pub(crate) struct Solved {
    pub run: Run,
    pub engine: Engine,
    /// The structured method's optimum, the next control cycle's warm start.
    pub warm: Option<Point>,
}

/// The structured method on `formulation` with `options`, from `warm` if
/// given: `Ok` with a verified optimum or certificate, else `Err` with the
/// iterations it spent. Certificates are offered by the method as its
/// iterates run off, and taken only when the formulation's judge verifies
/// them.
pub(crate) fn structured(
    formulation: &Formulation<'_>,
    ctx: &Context<'_>,
    options: &Options,
    warm: Option<&Point>,
) -> Result<Solved, u32> {
    let program = formulation.program();
    let (status, iterations, warm) = match run(
        program,
        formulation,
        ctx,
        formulation.offset(),
        warm,
        options,
    ) {
        Ok(found) => found,
        // A quadratic objective blurs the certificates of an infeasible
        // program: the same constraints with the linear objective
        // `Σ n` have clean ones, and only a certificate is taken from
        // them (their optimum is not this program's).
        Err(spent) => match program.linear() {
            Some(linear) => match run(&linear, formulation, ctx, 0.0, None, options) {
                Ok((status @ Status::Infeasible(_), more, _)) => {
                    (status, spent.saturating_add(more), None)
                }
                Ok((_, more, _)) | Err(more) => return Err(spent.saturating_add(more)),
            },
            None => return Err(spent),
        },
    };
    match status {
        Status::SolverFailure(_) => Err(iterations),
        status => Ok(Solved {
            run: Run {
                status,
                iterations,
                attempts: 1,
            },
            engine: Engine::Structured,
            warm,
        }),
    }
}

/// One run of the method on `program` (the formulation's, or the same
/// constraints with another objective), judged by the formulation: the
/// status, the iterations, and the optimum's point for a warm start.
fn run(
    program: &Program,
    formulation: &Formulation<'_>,
    ctx: &Context<'_>,
    offset: crate::math::Real,
    warm: Option<&Point>,
    options: &Options,
) -> Result<(Status, u32, Option<Point>), u32> {
    let mut certified: Option<Status> = None;
    let mut accept = |kind: Divergence, point: &Point| {
        let point = point.clone();
        let outcome = match kind {
            Divergence::Unbounded => Outcome::Unbounded { point },
            Divergence::Infeasible => Outcome::Infeasible { point },
        };
        let status = formulation.judge(ctx, &outcome);
        let proven = matches!(status, Status::Infeasible(_));
        if proven {
            certified = Some(status);
        }
        proven
    };
    match method::solve(program, offset, warm, options, &mut accept)? {
        (Found::Optimal(point), iterations) => {
            let outcome = Outcome::Solved {
                point,
                almost: false,
            };
            let status = formulation.judge(ctx, &outcome);
            let Outcome::Solved { point, .. } = outcome else {
                return Err(iterations);
            };
            Ok((status, iterations, Some(point)))
        }
        (Found::Certificate(..), iterations) => match certified.take() {
            Some(status) => Ok((status, iterations, None)),
            None => Err(iterations),
        },
    }
}

/// Solves `formulation` as the settings say: the structured method (with
/// `warm`), then clarabel's ladder (`ladder` deep) where it does not
/// conclude; or either alone.
pub(crate) fn solve(
    formulation: &Formulation<'_>,
    ctx: &Context<'_>,
    settings: &Settings,
    ladder: Ladder,
    warm: Option<&Point>,
) -> Solved {
    let options = Options::with_limit(settings.max_iterations);
    solve_with(formulation, ctx, settings, &options, ladder, warm)
}

/// [`solve`] with the structured method's options given.
fn solve_with(
    formulation: &Formulation<'_>,
    ctx: &Context<'_>,
    settings: &Settings,
    options: &Options,
    ladder: Ladder,
    warm: Option<&Point>,
) -> Solved {
    let mut spent = 0;
    let mut tried = 0;
    if settings.engine != EngineChoice::Clarabel {
        match structured(formulation, ctx, options, warm) {
            Ok(solved) => return solved,
            Err(iterations) if settings.engine == EngineChoice::Structured => {
                return Solved {
                    run: Run {
                        status: Status::SolverFailure(SolverTrouble::NotConcluded),
                        iterations,
                        attempts: 1,
                    },
                    engine: Engine::None,
                    warm: None,
                };
            }
            Err(iterations) => {
                spent = iterations;
                tried = 1;
            }
        }
    }
    let mut run = clarabel::run_ladder(
        formulation.program(),
        formulation.form(),
        settings.max_iterations,
        ladder,
        |o| formulation.judge(ctx, o),
    );
    run.iterations = run.iterations.saturating_add(spent);
    run.attempts = run.attempts.saturating_add(tried);
    let engine = match run.status {
        Status::SolverFailure(_) => Engine::None,
        _ => Engine::Clarabel,
    };
    Solved {
        run,
        engine,
        warm: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::allocate::settings::Task;
    use crate::random::{RandomSpec, random_problem};

    /// Where the structured method does not conclude (here: an iteration
    /// limit it cannot meet), `auto` hands the same formulation over to
    /// clarabel, whose answer the judge verified; `structured` alone
    /// reports solver trouble, not an answer.
    #[test]
    fn a_structured_failure_hands_over_to_clarabel() {
        let auto = Settings::default();
        let full = Options::with_limit(auto.max_iterations);
        let starved = Options::with_limit(2);
        // The first random grasp that holds.
        let (p, fresh) = (0..)
            .find_map(|seed| {
                let p = random_problem(&RandomSpec::default(), seed).ok()?;
                let ctx = Context::new(&p.grasp, &p.external, Task::default());
                let fresh = solve_with(
                    &Formulation::general(&ctx),
                    &ctx,
                    &auto,
                    &full,
                    Ladder::Full,
                    None,
                );
                matches!(fresh.run.status, Status::Optimal(_)).then_some((p, fresh))
            })
            .unwrap();
        let ctx = Context::new(&p.grasp, &p.external, Task::default());
        let f = Formulation::general(&ctx);
        assert_eq!(fresh.engine, Engine::Structured, "{:?}", fresh.run.status);
        let handed = solve_with(&f, &ctx, &auto, &starved, Ladder::Full, None);
        assert_eq!(handed.engine, Engine::Clarabel);
        assert_eq!(handed.run.attempts, 2, "the structured attempt is counted");
        let (Status::Optimal(a), Status::Optimal(b)) = (&fresh.run.status, &handed.run.status)
        else {
            panic!("{:?} {:?}", fresh.run.status, handed.run.status);
        };
        let rel = (a.objective_value - b.objective_value).abs() / a.objective_value.abs();
        assert!(rel < 1e-7, "{} {}", a.objective_value, b.objective_value);
        let alone = Settings::default().with_engine(EngineChoice::Structured);
        let failed = solve_with(&f, &ctx, &alone, &starved, Ladder::Full, None);
        assert_eq!(failed.engine, Engine::None);
        assert!(matches!(
            failed.run.status,
            Status::SolverFailure(SolverTrouble::NotConcluded)
        ));
    }

    /// When the strict tolerances are out of reach, the best iterate that
    /// met the loose ones is the answer, and it still verifies (the judge
    /// polishes and checks it) and agrees with clarabel's.
    #[test]
    fn the_loose_tolerance_branch_answers_when_the_strict_one_cannot() {
        let mut checked = 0;
        for seed in 0..20 {
            let p = random_problem(&RandomSpec::default(), seed).unwrap();
            let ctx = Context::new(&p.grasp, &p.external, Task::default());
            let f = Formulation::general(&ctx);
            let unreachable = Options {
                feas_tol: 0.0,
                gap_tol: 0.0,
                ..Options::with_limit(40)
            };
            let clarabel_only = Settings::default().with_engine(EngineChoice::Clarabel);
            let reference = solve(&f, &ctx, &clarabel_only, Ladder::Full, None);
            let Status::Optimal(b) = &reference.run.status else {
                continue;
            };
            let loose = structured(&f, &ctx, &unreachable, None).unwrap();
            let Status::Optimal(a) = &loose.run.status else {
                panic!("seed {seed}: {:?}", loose.run.status);
            };
            let rel = (a.objective_value - b.objective_value).abs() / b.objective_value.abs();
            assert!(
                rel < 1e-7,
                "seed {seed}: {} {}",
                a.objective_value,
                b.objective_value
            );
            checked += 1;
        }
        assert!(checked >= 5, "only {checked} grasps held");
    }
}
