//! `screwgrasp bench`: in-process timing of problem files.

use std::path::Path;
use std::time::Instant;

use screwgrasp::Real;
use screwgrasp::allocate::{Settings, Status};
use screwgrasp::problem::{Answer, Problem};
use serde::Serialize;

use super::{Exit, Failure, Out, SolverArgs, read_problem, shown};

/// Time problem files in process: each is solved once to warm up, then
/// `--repeat` times, as `solve` solves it (with a disturbance, the worst
/// case over its loads); one JSON line per file with the median and the
/// fastest solve. (`cargo bench` is the statistics-backed measurement.)
#[derive(clap::Args, Debug)]
#[command(after_help = "Example:\n  screwgrasp bench problems/*.json --repeat 200")]
pub struct Args {
    /// The problem files.
    #[arg(required = true)]
    files: Vec<std::path::PathBuf>,
    /// Timed solves per file, after one warm-up solve.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    repeat: u32,
    #[command(flatten)]
    solver: SolverArgs,
}

/// What timing a problem gave.
#[derive(Clone, Debug)]
pub struct Timing {
    pub median_s: Real,
    pub min_s: Real,
    /// The last timed solve: `solve`'s answer (with a disturbance, the
    /// worst case over its loads).
    pub answer: Answer,
}

/// Runs `f` once to warm up, then `repeat` times, timing each run: the
/// (median, fastest) in seconds, and the last run's value. The one timing
/// method of the command line: `bench` and `report` both use it.
pub fn time_runs<T>(repeat: u32, mut f: impl FnMut() -> T) -> (Real, Real, T) {
    let mut last = f();
    let mut times = Vec::with_capacity(repeat.max(1) as usize);
    for _ in 0..repeat.max(1) {
        let start = Instant::now();
        last = std::hint::black_box(f());
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(Real::total_cmp);
    let n = times.len();
    let median = if n % 2 == 1 {
        times[n / 2]
    } else {
        0.5 * (times[n / 2 - 1] + times[n / 2])
    };
    (median, times[0], last)
}

/// Times what `solve` does with `problem` ([`Problem::answer`]: the
/// allocation against its load, or with a disturbance the worst case over
/// its loads) with [`time_runs`], with `settings`.
pub fn time_problem(
    problem: &Problem,
    file: &Path,
    repeat: u32,
    settings: &Settings,
) -> Result<Timing, Failure> {
    let solve = || problem.answer(&problem.task, settings);
    let (median_s, min_s, last) = time_runs(repeat, solve);
    let answer = last.map_err(|e| Failure::Input(format!("{}: {e}", shown(file))))?;
    Ok(Timing {
        median_s,
        min_s,
        answer,
    })
}

#[derive(Serialize)]
struct BenchLine {
    file: String,
    repeat: u32,
    median_s: Real,
    min_s: Real,
    iterations: u32,
    path: &'static str,
    /// The engine that gave the answer (`structured`, `clarabel`, `none`).
    engine: &'static str,
    status: &'static str,
    /// The loads solved (1 without a disturbance; with one, the worst
    /// case's solved loads, the rest skipped by a bound).
    loads: usize,
}

pub fn run(args: Args) -> Result<Exit, Failure> {
    let mut out = Out::new();
    let mut exit = Exit::Done;
    for file in &args.files {
        let problem = read_problem(file)?;
        let t = time_problem(&problem, file, args.repeat, &args.solver.settings())?;
        // Seconds to the nanosecond: the clock's resolution, and what a
        // reader can use (not 0.00025071800000000003).
        let ns = |s: Real| (s * 1e9).round() / 1e9;
        let a = t.answer.allocation();
        let line = BenchLine {
            file: shown(file),
            repeat: args.repeat,
            median_s: ns(t.median_s),
            min_s: ns(t.min_s),
            iterations: a.solver.iterations,
            path: a.solver.path.name(),
            engine: a.solver.engine.name(),
            status: a.status.name(),
            loads: match &t.answer {
                Answer::Single(_) => 1,
                Answer::Worst(w) => w.loads_solved,
            },
        };
        if matches!(a.status, Status::SolverFailure(_)) {
            exit = Exit::SolverFailure;
        }
        out.line(serde_json::to_string(&line).map_err(|e| Failure::Internal(e.to_string()))?)?;
        out.flush()?;
    }
    Ok(exit)
}
