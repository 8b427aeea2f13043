//! The arguments several commands share.

use clap::ValueEnum;
use screwgrasp::allocate::{EngineChoice, Objective, PathChoice, Settings};

/// The formulation and the solver, for every command that solves
/// (`--path`, `--engine`).
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct SolverArgs {
    /// Which formulation to use.
    #[arg(long, value_enum, default_value = "auto")]
    pub path: PathArg,
    /// Which solver to use.
    #[arg(long, value_enum, default_value = "auto")]
    pub engine: EngineArg,
}

impl SolverArgs {
    /// The settings they choose (the rest at their defaults).
    pub fn settings(&self) -> Settings {
        Settings::default()
            .with_path(self.path.into())
            .with_engine(self.engine.into())
    }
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
    /// Our own structured interior-point method, clarabel where it does
    /// not conclude.
    Auto,
    /// Our own method alone (solver failure where it does not conclude).
    Structured,
    /// clarabel alone.
    Clarabel,
}

impl From<EngineArg> for EngineChoice {
    fn from(e: EngineArg) -> EngineChoice {
        match e {
            EngineArg::Auto => EngineChoice::Auto,
            EngineArg::Structured => EngineChoice::Structured,
            EngineArg::Clarabel => EngineChoice::Clarabel,
        }
    }
}
