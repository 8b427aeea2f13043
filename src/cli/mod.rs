//! The commands, one module each, and what they share: exit codes, errors,
//! writing to stdout without panicking on a closed pipe.

mod analyze;
mod batch;
mod bench;
mod generate;
mod locate;
mod report;
mod solve;
mod table;
mod validate;

use std::fmt;
use std::io::{self, Write};

use clap::{Parser, Subcommand, ValueEnum};
use screwgrasp::allocate::{EngineChoice, Objective, PathChoice};
use screwgrasp::problem::{FileError, Problem};

/// How the tool ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exit {
    /// Ran to a conclusion (optimal or infeasible): 0.
    Done,
    /// Solver failure: 1.
    SolverFailure,
    /// Invalid input in a command that reports per item (validate, batch): 2.
    InvalidInput,
}

impl From<Exit> for std::process::ExitCode {
    fn from(e: Exit) -> std::process::ExitCode {
        std::process::ExitCode::from(match e {
            Exit::Done => 0,
            Exit::SolverFailure => 1,
            Exit::InvalidInput => 2,
        })
    }
}

impl Exit {
    /// The worse of two outcomes (invalid input, then solver failure).
    pub fn worst(self, other: Exit) -> Exit {
        use Exit::*;
        match (self, other) {
            (InvalidInput, _) | (_, InvalidInput) => InvalidInput,
            (SolverFailure, _) | (_, SolverFailure) => SolverFailure,
            _ => Done,
        }
    }
}

/// Why a command stopped.
#[derive(Debug)]
pub enum Failure {
    /// Invalid input or usage (exit 2): the message names the file and field.
    Input(String),
    /// Something failed that is not the input's fault (exit 1).
    Internal(String),
    /// stdout was closed by the reader: stop quietly (exit 0).
    BrokenPipe,
}

impl Failure {
    /// The process exit code.
    pub fn exit_code(&self) -> Exit {
        match self {
            Failure::Input(_) => Exit::InvalidInput,
            Failure::Internal(_) => Exit::SolverFailure,
            Failure::BrokenPipe => Exit::Done,
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::Input(m) | Failure::Internal(m) => f.write_str(m),
            Failure::BrokenPipe => f.write_str("broken pipe"),
        }
    }
}

impl From<FileError> for Failure {
    /// The file's first error (a command that reports every error, such
    /// as `validate`, reads [`FileError::lines`] itself).
    fn from(e: FileError) -> Failure {
        Failure::Input(e.to_string())
    }
}

impl From<io::Error> for Failure {
    fn from(e: io::Error) -> Failure {
        if e.kind() == io::ErrorKind::BrokenPipe {
            Failure::BrokenPipe
        } else {
            Failure::Internal(format!("writing output: {e}"))
        }
    }
}

/// Standard output, buffered; write errors become [`Failure`]s.
pub struct Out {
    inner: io::BufWriter<io::StdoutLock<'static>>,
}

impl Out {
    pub fn new() -> Out {
        Out {
            inner: io::BufWriter::new(io::stdout().lock()),
        }
    }

    /// Writes one line.
    pub fn line(&mut self, s: impl fmt::Display) -> Result<(), Failure> {
        writeln!(self.inner, "{s}")?;
        Ok(())
    }

    /// Writes a value as pretty JSON.
    pub fn json(&mut self, v: &impl serde::Serialize) -> Result<(), Failure> {
        serde_json::to_writer_pretty(&mut self.inner, v)
            .map_err(|e| Failure::Internal(format!("writing JSON: {e}")))?;
        writeln!(self.inner)?;
        Ok(())
    }

    pub fn flush(&mut self) -> Result<(), Failure> {
        self.inner.flush()?;
        Ok(())
    }
}

/// Reads a problem file, the error naming file and field.
pub fn read_problem(file: &std::path::Path) -> Result<Problem, Failure> {
    Ok(Problem::from_file(file)?)
}

/// An objective on the command line.
// The names are the problem format's, `min_` included.
#[allow(clippy::enum_variant_names)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "snake_case")]
pub enum ObjectiveArg {
    /// Σ n_i: the least total squeeze.
    MinNormalSum,
    /// max n_i: the least peak finger load.
    MinMaxNormal,
    /// Σ ‖f_i‖²: the least squared contact force.
    MinForceNorm,
}

impl From<ObjectiveArg> for Objective {
    fn from(o: ObjectiveArg) -> Objective {
        match o {
            ObjectiveArg::MinNormalSum => Objective::MinNormalSum,
            ObjectiveArg::MinMaxNormal => Objective::MinMaxNormal,
            ObjectiveArg::MinForceNorm => Objective::MinForceNorm,
        }
    }
}

/// A formulation on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PathArg {
    /// The screw path for three frictional contacts, the general one otherwise.
    Auto,
    /// The three-contact screw path (an error where it does not apply).
    Screw,
    /// The general path.
    General,
}

impl From<PathArg> for PathChoice {
    fn from(p: PathArg) -> PathChoice {
        match p {
            PathArg::Auto => PathChoice::Auto,
            PathArg::Screw => PathChoice::Screw,
            PathArg::General => PathChoice::General,
        }
    }
}

/// A solver on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum EngineArg {
    /// Our own interior-point method where it applies, clarabel otherwise
    /// and as the fallback.
    Auto,
    /// clarabel alone.
    Clarabel,
}

impl From<EngineArg> for EngineChoice {
    fn from(e: EngineArg) -> EngineChoice {
        match e {
            EngineArg::Auto => EngineChoice::Auto,
            EngineArg::Clarabel => EngineChoice::Clarabel,
        }
    }
}

/// Grasp force allocation: the contact forces that hold an object with the
/// least squeezing, inside every friction cone.
///
/// Problem files are JSON (format 1); units are SI, one object frame,
/// torques about its origin, normals into the object.
#[derive(Parser, Debug)]
#[command(name = "screwgrasp", version, about, long_about = None)]
#[command(
    after_help = "Examples:\n  screwgrasp solve problems/tripod_sphere.json\n  screwgrasp batch problems --out solutions.jsonl\n\nExit codes: 0 ran to a conclusion (optimal or infeasible), 1 solver failure, 2 invalid input or usage."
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
    Batch(batch::Args),
    Bench(bench::Args),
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
        Command::Batch(a) => batch::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Validate(a) => validate::run(a),
        Command::Generate(a) => generate::run(a),
        Command::Report(a) => report::run(a),
    }
}

/// A path argument as shown in messages.
pub fn shown(p: &std::path::Path) -> String {
    p.display().to_string()
}
