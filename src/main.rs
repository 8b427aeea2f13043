//! The `screwgrasp` command line: parse arguments, call the library, map
//! errors to one line on stderr and an exit code (0: the tool ran to a
//! conclusion, optimal or infeasible; 1: solver failure or internal error;
//! 2: invalid input or usage). A broken pipe is not an error.
#![deny(clippy::unwrap_used, clippy::expect_used)]

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code.into(),
        Err(cli::Failure::BrokenPipe) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("screwgrasp: {e}");
            e.exit_code().into()
        }
    }
}
