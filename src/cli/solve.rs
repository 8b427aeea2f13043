//! `screwgrasp solve`: one problem, a table or the solution JSON.

use std::path::PathBuf;

use screwgrasp::allocate::Status;
use screwgrasp::problem::{Answer, Problem, SolutionOut};

use super::{
    Exit, Failure, ObjectiveArg, Out, SolverArgs, allocate_failure, read_problem, shown, table,
};

/// Solve one problem file: the smallest contact forces that hold the object.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  screwgrasp solve problems/tripod_sphere.json\n  screwgrasp solve problems/planar_tripod.json --json | jq .contacts\n  screwgrasp solve problems/box_four_fingers.json --objective min_max_normal\n  screwgrasp solve problems/tripod_swinging_load.json   (a disturbance: the worst case)\n\nExit code 0 for optimal or infeasible, 1 for solver failure, 2 for invalid input."
)]
pub struct Args {
    /// The problem file (JSON, format 1).
    file: PathBuf,
    /// Print the solution object as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Override the file's objective.
    #[arg(long, value_enum)]
    objective: Option<ObjectiveArg>,
    #[command(flatten)]
    solver: SolverArgs,
    /// Override the file's friction margin s, in [0, 1): every friction
    /// limit is used at (1 - s) of its value.
    #[arg(long, allow_negative_numbers = true)]
    friction_margin: Option<f64>,
    /// The most iterations of each solver run (default 100).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    max_iterations: Option<u32>,
}

/// The solver choices of the command line.
#[derive(Clone, Copy, Debug)]
pub struct Choices {
    pub objective: Option<ObjectiveArg>,
    pub solver: SolverArgs,
    pub friction_margin: Option<f64>,
    pub max_iterations: Option<u32>,
}

/// Solves a problem (its load, or the worst case over its disturbance)
/// with the given overrides: the problem as solved (its task overridden,
/// so that the solution's analytic section has the same margin) and its
/// answer. A refused `--path screw` is an input error naming the flag.
pub fn solve_problem(
    problem: &Problem,
    file: &std::path::Path,
    choices: Choices,
) -> Result<(Problem, Answer), Failure> {
    let mut settings = choices.solver.settings();
    if let Some(n) = choices.max_iterations {
        settings.max_iterations = n;
    }
    let mut task = problem.task;
    if let Some(o) = choices.objective {
        task.objective = o.into();
    }
    if let Some(s) = choices.friction_margin {
        task = task.with_friction_margin(s);
        task.validate()
            .map_err(|e| Failure::Input(format!("--friction-margin: {}", e.kind)))?;
    }
    let answer = problem
        .answer(&task, &settings)
        .map_err(|e| allocate_failure(&shown(file), e))?;
    Ok((
        Problem {
            task,
            ..problem.clone()
        },
        answer,
    ))
}

pub fn run(args: Args) -> Result<Exit, Failure> {
    let problem = read_problem(&args.file)?;
    let choices = Choices {
        objective: args.objective,
        solver: args.solver,
        friction_margin: args.friction_margin,
        max_iterations: args.max_iterations,
    };
    let (problem, answer) = solve_problem(&problem, &args.file, choices)?;
    let solution = SolutionOut::of(&problem, &answer);
    let a = answer.allocation();
    let mut out = Out::new();
    if args.json {
        out.json(&solution)?;
    } else {
        let at_load = Problem {
            external: answer.load(&problem),
            ..problem.clone()
        };
        for line in table::solution(&shown(&args.file), &at_load, a, &solution) {
            out.line(line)?;
        }
    }
    out.flush()?;
    Ok(match a.status {
        Status::SolverFailure(_) => Exit::SolverFailure,
        _ => Exit::Done,
    })
}
