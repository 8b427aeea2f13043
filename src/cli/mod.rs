//! The commands, one module each, and what they share.

mod analyze;
mod app;
mod args;
mod batch;
mod bench;
mod check;
mod generate;
mod io;
mod locate;
mod rank;
mod report;
mod solve;
mod table;
mod validate;

pub use app::{Cli, run};
pub use args::{ObjectiveArg, SolverArgs};
pub use io::{
    Exit, Failure, Out, allocate_failure, escaped, json_files, one_line, read_problem, shown,
};
