//! The `screwgrasp` command line: parse arguments, call the library, map
//! errors to one line on stderr and an exit code (0: the tool ran to a
//! conclusion, optimal or infeasible; 1: solver failure or internal error;
//! 2: invalid input or usage). A broken pipe is not an error.
#![deny(clippy::unwrap_used, clippy::expect_used)]
// `!(x > t)` on purpose: also true for NaN (see the library's root).
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::io::Write;

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code.into(),
        Err(cli::Failure::BrokenPipe) => ExitCode::SUCCESS,
        Err(e) => {
            let _ = writeln!(
                std::io::stderr(),
                "screwgrasp: {}",
                cli::one_line(&e.to_string())
            );
            e.exit_code().into()
        }
    }
}
