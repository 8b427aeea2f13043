//! The command line's top level: the commands and their dispatch.

use clap::{Parser, Subcommand};

use super::io::{Exit, Failure};
use super::{analyze, batch, bench, check, generate, locate, rank, report, solve, validate};

/// Grasp force allocation: the contact forces that hold an object with the
/// least squeezing, inside every friction cone.
///
/// Problem files are JSON (format 1); units are SI, one object frame,
/// torques about its origin, normals into the object.
#[derive(Parser, Debug)]
#[command(name = "screwgrasp", version, about, long_about = None)]
#[command(
    after_help = "Examples:\n  screwgrasp solve problems/tripod_sphere.json\n  screwgrasp batch problems --out solutions.jsonl\n\nExit codes: 0 ran to a conclusion (optimal or infeasible), 1 solver failure (or a failure that is not the input's, such as a full disk), 2 invalid input or usage."
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    Solve(solve::Args),
    Analyze(analyze::Args),
    Locate(locate::Args),
    Rank(rank::Args),
    Batch(batch::Args),
    Bench(bench::Args),
    Check(check::Args),
    Validate(validate::Args),
    Generate(generate::Args),
    Report(report::Args),
}

/// Runs the command.
pub fn run(cli: Cli) -> Result<Exit, Failure> {
    match cli.command {
        Command::Solve(a) => solve::run(a),
        Command::Analyze(a) => analyze::run(a),
        Command::Locate(a) => locate::run(a),
        Command::Rank(a) => rank::run(a),
        Command::Batch(a) => batch::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Check(a) => check::run(a),
        Command::Validate(a) => validate::run(a),
        Command::Generate(a) => generate::run(a),
        Command::Report(a) => report::run(a),
    }
}
