//! `screwgrasp batch`: many problems in parallel, one solution per line.
//!
//! Inputs are streamed: problems are read, solved (rayon, `--jobs`
//! threads) and written in chunks of [`CHUNK`], in input order, so memory
//! stays flat however many there are. A bad problem gives a line with
//! `"status": "invalid_input"` and does not stop the batch. `--resume`
//! continues a stopped run from its output file: one line per problem, in
//! input order, so the complete lines say which problems are done.

use std::fs::File;
use std::io::{BufRead, BufReader, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use screwgrasp::allocate::Settings;
use screwgrasp::problem::{JsonLines, LineStatus, MAX_FILE_BYTES, Problem, solution_line};

use super::{Exit, Failure, SolverArgs, json_files, shown};

/// Problems solved (in parallel) and written per chunk.
const CHUNK: usize = 256;

/// Solve many problems in parallel: INPUT is problem files, directories of
/// `*.json` files, or `.jsonl` files with one problem per line. Writes one
/// JSON solution per line (with `file`, and `line` for `.jsonl` input) and
/// ends with a summary on stderr.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  screwgrasp batch problems --out solutions.jsonl\n  screwgrasp batch grasps.jsonl --jobs 2 | jq -c 'select(.status == \"infeasible\") | .file'\n\nExit code: 0 if every problem was solved or proven infeasible, 1 if any ran into solver trouble, 2 if any was invalid."
)]
pub struct Args {
    /// Problem files, directories of *.json, or .jsonl files.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Write the solutions here instead of to stdout.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Threads to solve with (default: one per core).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    jobs: Option<u32>,
    /// Continue a run that stopped part-way: keep the complete lines of
    /// `--out` (a torn last line is cut off and redone), skip the problems
    /// they answer, and append the rest. A kept line that is not the
    /// solution of the problem in its place (by `file` and `line`) is
    /// refused.
    #[arg(long, requires = "out")]
    resume: bool,
    #[command(flatten)]
    solver: SolverArgs,
}

/// Opens `path` to continue a stopped run: the file cut back to its last
/// complete line (one ending in a newline), opened for appending, and the
/// count of its complete lines by status (they count in the summary and
/// the exit code as if solved now). A missing file starts afresh. Every
/// kept line must be the solution of the problem in its place among
/// `inputs` (its `file` and `line`, and a `status` of a solution line), or
/// resuming is refused: an output from other inputs, a blank or foreign
/// line, or more lines than problems would otherwise be kept as answers.
fn reopen(path: &Path, inputs: &[PathBuf]) -> Result<(File, [usize; 4]), Failure> {
    let fail = |e: std::io::Error| Failure::Input(format!("{}: cannot resume: {e}", shown(path)));
    let refuse = |n: usize, what: String| {
        Failure::Input(format!("{}: cannot resume: line {n} {what}", shown(path)))
    };
    let (mut keep, mut done, mut counts) = (0u64, 0usize, [0usize; 4]);
    match File::open(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(fail(e)),
        Ok(f) => {
            let mut reader = BufReader::new(f);
            let mut expected = items(inputs);
            let mut buf = Vec::new();
            loop {
                buf.clear();
                let n = std::io::Read::take(&mut reader, MAX_FILE_BYTES + 1)
                    .read_until(b'\n', &mut buf)
                    .map_err(fail)?;
                if n == 0 || buf.last() != Some(&b'\n') {
                    break; // the end, or a torn last line to redo
                }
                let number = done + 1;
                let Some(item) = expected.next() else {
                    return Err(refuse(
                        number,
                        "answers no problem: the inputs have fewer".into(),
                    ));
                };
                let (file, line) = item.origin();
                let kept: serde_json::Value = serde_json::from_slice(&buf)
                    .map_err(|_| refuse(number, "is not a solution line".into()))?;
                let answers = (
                    kept.get("file").and_then(|f| f.as_str()),
                    kept.get("line").and_then(|l| l.as_u64()),
                );
                if answers != (Some(file.as_str()), line.map(|l| l as u64)) {
                    let place = line.map_or(file.clone(), |l| format!("{file}:{l}"));
                    return Err(refuse(
                        number,
                        format!("is not the solution of problem {number} ({place})"),
                    ));
                }
                let status = kept
                    .get("status")
                    .and_then(|s| s.as_str())
                    .and_then(LineStatus::of_name)
                    .filter(|s| {
                        // What every line of its status carries, of its type.
                        let text = |field: &str| kept.get(field).is_some_and(|v| v.is_string());
                        match s {
                            LineStatus::Invalid => text("error"),
                            _ => {
                                text("objective")
                                    && kept.get("contacts").is_some_and(|v| v.is_array())
                            }
                        }
                    })
                    .ok_or_else(|| refuse(number, "is not a solution line".into()))?;
                counts[status as usize] += 1;
                keep += n as u64;
                done += 1;
            }
        }
    }
    let file = std::fs::OpenOptions::new()
        .create(true)
        .write(true)
        .truncate(false)
        .open(path)
        .map_err(fail)?;
    file.set_len(keep).map_err(fail)?;
    let mut file = file;
    std::io::Seek::seek(&mut file, std::io::SeekFrom::End(0)).map_err(fail)?;
    Ok((file, counts))
}

/// Refuses an output path that is one of the inputs, or a `*.json` file in
/// an input directory: writing it would destroy a problem before it is read.
fn check_output(out: &Path, inputs: &[PathBuf]) -> Result<(), Failure> {
    // Where it is (or will be): a file not yet there, by its directory.
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let target = match (std::fs::canonicalize(out), out.file_name()) {
        (Ok(t), _) => t,
        (Err(_), Some(name)) => match std::fs::canonicalize(parent) {
            Ok(dir) => dir.join(name),
            Err(_) => return Ok(()), // no such directory: writing fails clearly
        },
        (Err(_), None) => return Ok(()),
    };
    let read_as_input = inputs.iter().any(|input| {
        same_file(input, &target)
            || std::fs::canonicalize(input).is_ok_and(|i| {
                i == target
                    || (i.is_dir()
                        && target.parent() == Some(i.as_path())
                        && target.extension().is_some_and(|x| x == "json"))
            })
    });
    if read_as_input {
        return Err(Failure::Input(format!(
            "{}: is one of the inputs; write the solutions elsewhere",
            shown(out)
        )));
    }
    Ok(())
}

/// Whether two existing paths are one file under two names (a hard link):
/// the same device and inode. Elsewhere than Unix, only paths compare.
#[cfg(unix)]
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.is_file() && x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &Path, _: &Path) -> bool {
    false
}

/// One problem to solve.
enum Item {
    File(PathBuf),
    Line {
        file: String,
        line: usize,
        text: String,
    },
    /// An input that could not even be read.
    Broken {
        file: String,
        line: Option<usize>,
        error: String,
    },
}

fn process(item: &Item, settings: &Settings) -> (String, LineStatus) {
    match item {
        Item::File(path) => {
            let file = shown(path);
            let p = Problem::from_file(path).map_err(|e| e.error.to_string());
            solution_line(&file, None, p, settings)
        }
        Item::Line { file, line, text } => {
            let p = Problem::from_json(text).map_err(|e| e.to_string());
            solution_line(file, Some(*line), p, settings)
        }
        Item::Broken { file, line, error } => {
            solution_line(file, *line, Err(error.clone()), settings)
        }
    }
}

impl Item {
    /// Where the problem comes from, as its solution line names it: the
    /// file, and the line of a `.jsonl` file.
    fn origin(&self) -> (String, Option<usize>) {
        match self {
            Item::File(path) => (shown(path), None),
            Item::Line { file, line, .. } => (file.clone(), Some(*line)),
            Item::Broken { file, line, .. } => (file.clone(), *line),
        }
    }
}

/// The items of every input, lazily for `.jsonl` files.
fn items(inputs: &[PathBuf]) -> impl Iterator<Item = Item> + '_ {
    inputs
        .iter()
        .flat_map(|input| -> Box<dyn Iterator<Item = Item>> {
            let file = shown(input);
            if input.is_dir() {
                match json_files(input) {
                    Ok(files) => Box::new(files.into_iter().map(Item::File)),
                    Err(error) => Box::new(std::iter::once(Item::Broken {
                        file,
                        line: None,
                        error,
                    })),
                }
            } else if input.extension().is_some_and(|x| x == "jsonl") {
                match File::open(input) {
                    Ok(f) => Box::new(JsonLines::new(BufReader::new(f)).map(
                        move |l| match l.text {
                            Ok(text) => Item::Line {
                                file: file.clone(),
                                line: l.line,
                                text,
                            },
                            Err(error) => Item::Broken {
                                file: file.clone(),
                                line: Some(l.line),
                                error,
                            },
                        },
                    )),
                    Err(e) => Box::new(std::iter::once(Item::Broken {
                        file,
                        line: None,
                        error: e.to_string(),
                    })),
                }
            } else {
                Box::new(std::iter::once(Item::File(input.clone())))
            }
        })
}

pub fn run(args: Args) -> Result<Exit, Failure> {
    let jobs = args
        .jobs
        .map(|j| j as usize)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| Failure::Internal(format!("starting {jobs} threads: {e}")))?;
    let settings = args.solver.settings();
    let (mut skip, mut kept) = (0, [0usize; 4]);
    if let Some(out) = &args.out {
        check_output(out, &args.inputs)?;
    }
    let mut sink: Box<dyn Write> = match &args.out {
        Some(path) if args.resume => {
            let (file, counts) = reopen(path, &args.inputs)?;
            (skip, kept) = (counts.iter().sum(), counts);
            Box::new(std::io::BufWriter::new(file))
        }
        Some(path) => Box::new(std::io::BufWriter::new(
            File::create(path)
                .map_err(|e| Failure::Input(format!("{}: cannot write: {e}", shown(path))))?,
        )),
        None => Box::new(std::io::BufWriter::new(std::io::stdout().lock())),
    };
    // A bar on a terminal only; its length when it is known up front.
    let bar = if std::io::stderr().is_terminal() {
        let streamed = args
            .inputs
            .iter()
            .any(|p| p.extension().is_some_and(|x| x == "jsonl"));
        let bar = if streamed {
            ProgressBar::new_spinner()
        } else {
            let n: usize = args
                .inputs
                .iter()
                .map(|p| {
                    if p.is_dir() {
                        json_files(p).map_or(1, |f| f.len())
                    } else {
                        1
                    }
                })
                .sum();
            ProgressBar::new(n as u64)
        };
        if let Ok(style) = ProgressStyle::with_template(
            "{spinner} {pos}/{len} problems {per_sec} {wide_bar} {eta}",
        ) {
            bar.set_style(style);
        }
        Some(bar)
    } else {
        None
    };
    let start = Instant::now();
    let mut counts = [0usize; 4];
    let mut chunk: Vec<Item> = Vec::with_capacity(CHUNK);
    // On --resume, the problems the kept lines answer (one line each, in
    // input order) are passed over unsolved.
    let mut items = items(&args.inputs).skip(skip).peekable();
    while items.peek().is_some() {
        // Up to CHUNK problems, and no more than MAX_FILE_BYTES of text held.
        chunk.clear();
        let mut held: usize = 0;
        while chunk.len() < CHUNK && (held as u64) < MAX_FILE_BYTES {
            let Some(item) = items.next() else { break };
            if let Item::Line { text, .. } = &item {
                held += text.len();
            }
            chunk.push(item);
        }
        let results: Vec<(String, LineStatus)> =
            pool.install(|| chunk.par_iter().map(|i| process(i, &settings)).collect());
        for (line, kind) in results {
            writeln!(sink, "{line}")?;
            counts[kind as usize] += 1;
        }
        if let Some(bar) = &bar {
            bar.inc(chunk.len() as u64);
        }
    }
    sink.flush()?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let total: usize = counts.iter().sum();
    let secs = start.elapsed().as_secs_f64();
    // The statuses (and so the exit code) are of every line of the output,
    // the kept ones included: a resumed run ends as the whole run would.
    for (all, k) in counts.iter_mut().zip(kept) {
        *all += k;
    }
    let resumed = if args.resume {
        format!(" after the {skip} kept from the stopped run")
    } else {
        String::new()
    };
    let _ = writeln!(
        std::io::stderr(),
        "screwgrasp batch: {total} problems{resumed} in {secs:.2} s ({:.0}/s, {jobs} thread{}): {} optimal, {} infeasible, {} solver_failure, {} invalid{}",
        total as f64 / secs.max(1e-9),
        if jobs == 1 { "" } else { "s" },
        counts[LineStatus::Optimal as usize],
        counts[LineStatus::Infeasible as usize],
        counts[LineStatus::SolverFailure as usize],
        counts[LineStatus::Invalid as usize],
        if args.resume {
            " (the kept lines included)"
        } else {
            ""
        },
    );
    Ok(if counts[LineStatus::Invalid as usize] > 0 {
        Exit::InvalidInput
    } else if counts[LineStatus::SolverFailure as usize] > 0 {
        Exit::SolverFailure
    } else {
        Exit::Done
    })
}
