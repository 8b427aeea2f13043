//! Solving one formulation: our own interior-point method first where the
//! formulation has one and the settings allow it, clarabel's ladder after.

use super::clarabel::{self, Ladder, Outcome, Run};
use super::conclude::Context;
use super::formulation::Formulation;
use super::program::Point;
use super::screw::dense_ipm::{DenseProgram, DenseSolution};
use super::settings::{EngineChoice, Settings};
use super::solution::{Engine, Status};

/// A finished solve of one formulation: the run and which engine answered.
#[derive(Clone, Debug)]
pub(crate) struct Solved {
    pub run: Run,
    pub engine: Engine,
    /// The dense method's optimum, the next control cycle's warm start.
    pub warm: Option<DenseSolution>,
}

/// The dense method on `formulation` (a screw-path program), from `warm`
/// if given: `Ok` with a verified optimum, else `Err` with the iterations
/// it spent.
pub(crate) fn dense(
    formulation: &Formulation<'_>,
    dense: &DenseProgram,
    ctx: &Context<'_>,
    settings: &Settings,
    warm: Option<&DenseSolution>,
) -> Result<Solved, u32> {
    let program = formulation.program();
    let offset = match formulation {
        Formulation::Screw(_, f) => f.offset,
        _ => 0.0,
    };
    let found = dense.solve(
        &program.b,
        &program.q_global,
        offset,
        warm,
        settings.max_iterations,
    )?;
    let outcome = Outcome::Solved {
        point: Point {
            x: found.x.clone(),
            s: found.s.clone(),
            z: found.z.clone(),
        },
        almost: false,
    };
    match formulation.judge(ctx, &outcome) {
        status @ Status::Optimal(_) => Ok(Solved {
            run: Run {
                status,
                iterations: found.iterations,
                attempts: 1,
            },
            engine: Engine::Structured,
            warm: Some(found),
        }),
        _ => Err(found.iterations),
    }
}

/// Solves `formulation`: the dense method first (where `dense` is given and
/// the engine is `auto`), then clarabel's ladder (`ladder` deep).
pub(crate) fn solve(
    formulation: &Formulation<'_>,
    ctx: &Context<'_>,
    settings: &Settings,
    ladder: Ladder,
    structured: Option<&DenseProgram>,
) -> Solved {
    let mut spent = 0;
    let mut tried = 0;
    if let (Some(d), EngineChoice::Auto) = (structured, settings.engine) {
        match dense(formulation, d, ctx, settings, None) {
            Ok(solved) => return solved,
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
