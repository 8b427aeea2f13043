//! `screwgrasp rank`: candidate grasps of one object, best first.

use std::path::PathBuf;

use screwgrasp::problem::RankingOut;

use super::table::worst_value;
use screwgrasp::Wrench;
use screwgrasp::allocate::{AllocateError, allocate};

use super::{Exit, Failure, Out, SolverArgs, allocate_failure, read_problem, shown};

/// Rank candidate grasps by the objective they need in the worst case over
/// their loads (each file's `external_wrench`, and its `disturbance` if it
/// has one), least first. Infeasible candidates go last, with the load
/// that cannot be held. Loads are solved only as far as the order needs:
/// a candidate whose interval of possible worst values overlaps no other's
/// keeps the rest unsolved.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  screwgrasp rank problems/candidates/*.json\n\nAll files should share one objective; exit code 2 if they do not."
)]
pub struct Args {
    /// The candidate problem files (JSON, format 1).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Print the ranking as JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    solver: SolverArgs,
}

pub fn run(args: Args) -> Result<Exit, Failure> {
    let mut problems = Vec::with_capacity(args.files.len());
    for f in &args.files {
        problems.push((shown(f), read_problem(f)?));
    }
    // Candidates of different objectives: `<file>: objective: ...`.
    let settings = args.solver.settings();
    let out_data = RankingOut::new(&problems, &settings).map_err(|e| match e {
        // Which candidate: the first that the screw path refuses.
        AllocateError::ScrewPathUnavailable(reason) => {
            let file = problems
                .iter()
                .find(|(_, p)| {
                    matches!(
                        allocate(&p.grasp, &Wrench::ZERO, &p.task, &settings),
                        Err(AllocateError::ScrewPathUnavailable(_))
                    )
                })
                .map_or("a candidate", |(f, _)| f.as_str());
            allocate_failure(file, AllocateError::ScrewPathUnavailable(reason))
        }
        e => Failure::Input(e.to_string()),
    })?;
    // Exit 1 where a candidate ran into solver trouble, as `batch` does.
    let exit = if out_data
        .candidates
        .iter()
        .any(|c| c.status == "solver_failure")
    {
        Exit::SolverFailure
    } else {
        Exit::Done
    };
    let mut out = Out::new();
    if args.json {
        out.json(&out_data)?;
        out.flush()?;
        return Ok(exit);
    }
    let unit = problems
        .first()
        .map(|(_, p)| p.task.objective.unit())
        .unwrap_or("");
    let width = out_data
        .candidates
        .iter()
        .map(|c| c.candidate.chars().count())
        .fold("candidate".len(), usize::max);
    out.line(format!(
        "  {:>5}  {:<width$}  {:<8}  {:>22}  loads solved/skipped",
        "place",
        "candidate",
        "status",
        format!("worst value [{unit}]")
    ))?;
    for c in &out_data.candidates {
        let value = worst_value(c, "-");
        out.line(format!(
            "  {:>5}  {:<width$}  {:<8}  {:>22}  {}/{}",
            c.place, c.candidate, c.status, value, c.loads_solved, c.loads_skipped
        ))?;
        if let Some(cause) = &c.cause {
            out.line(format!("         {cause}"))?;
        }
    }
    out.line(format!(
        "  {} programs solved ({} loads in all the candidates' sets)",
        out_data.programs_solved, out_data.loads
    ))?;
    out.flush()?;
    Ok(exit)
}
