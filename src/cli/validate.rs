//! `screwgrasp validate`: check problem files without solving them.

use screwgrasp::problem::Problem;

use super::{Exit, Failure, Out, one_line, shown};

/// Check problem files: prints `FILE: ok`, or `FILE: <what is wrong>` once
/// for every error in the file, on stdout; exits 2 if any is invalid.
#[derive(clap::Args, Debug)]
#[command(after_help = "Example:\n  screwgrasp validate problems/*.json")]
pub struct Args {
    /// The problem files.
    #[arg(required = true)]
    files: Vec<std::path::PathBuf>,
}

pub fn run(args: Args) -> Result<Exit, Failure> {
    let mut out = Out::new();
    let mut exit = Exit::Done;
    for file in &args.files {
        match Problem::from_file(file) {
            Ok(_) => out.line(one_line(&format!("{}: ok", shown(file))))?,
            Err(e) => {
                for line in e.lines() {
                    out.line(one_line(&line))?;
                }
                exit = Exit::InvalidInput;
            }
        }
    }
    out.flush()?;
    Ok(exit)
}
