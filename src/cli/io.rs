//! What every command shares: exit codes, errors, reading a problem,
//! writing to stdout without panicking on a closed pipe.

use std::fmt;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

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
    /// `check`: the forces do not hold (1, as `cmp` says "they differ").
    Rejected,
}

impl From<Exit> for std::process::ExitCode {
    fn from(e: Exit) -> std::process::ExitCode {
        std::process::ExitCode::from(match e {
            Exit::Done => 0,
            Exit::SolverFailure | Exit::Rejected => 1,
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
            (Rejected, _) | (_, Rejected) => Rejected,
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

/// A message made fit for one line of a terminal: control characters
/// (newlines, escape sequences) written out as escapes, and a message
/// longer than 480 characters (a megabyte-long unknown key echoed back)
/// cut in the middle, keeping where it starts (the file and field) and how
/// it ends.
pub fn one_line(message: &str) -> String {
    const HEAD: usize = 360;
    const TAIL: usize = 120;
    let mut escaped = String::with_capacity(message.len());
    for c in message.chars() {
        if c.is_control() {
            escaped.extend(c.escape_default());
        } else {
            escaped.push(c);
        }
    }
    let count = escaped.chars().count();
    if count <= HEAD + TAIL {
        return escaped;
    }
    let head: String = escaped.chars().take(HEAD).collect();
    let tail: String = escaped.chars().skip(count - TAIL).collect();
    format!(
        "{head}… ({} characters left out) …{tail}",
        count - HEAD - TAIL
    )
}

/// An allocation that could not start, as one line naming `file`: an
/// input error's field, or the `--path screw` that does not apply.
pub fn allocate_failure(file: &str, e: screwgrasp::allocate::AllocateError) -> Failure {
    use screwgrasp::allocate::AllocateError;
    match e {
        AllocateError::ScrewPathUnavailable(reason) => Failure::Input(format!(
            "{file}: --path screw: the screw path does not apply to this grasp: {reason}"
        )),
        AllocateError::Input(e) => Failure::Input(format!("{file}: {e}")),
    }
}

/// A path argument as shown in messages and in output (`batch`'s `file`):
/// its text, with every byte that is not UTF-8 written `\xNN`, so that two
/// files whose names differ only there stay apart (as U+FFFD they read the
/// same).
pub fn shown(p: &std::path::Path) -> String {
    escaped(p.as_os_str())
}

/// An OS string as text, its bytes that are not UTF-8 as `\xNN`.
pub fn escaped(s: &std::ffi::OsStr) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let mut out = String::new();
        for chunk in s.as_bytes().utf8_chunks() {
            out.push_str(chunk.valid());
            for b in chunk.invalid() {
                out.push_str(&format!("\\x{b:02X}"));
            }
        }
        out
    }
    #[cfg(not(unix))]
    {
        s.to_string_lossy().into_owned()
    }
}

/// The `*.json` files of a directory (broken links among them, so that a
/// command says it cannot read one rather than leave it out unseen),
/// sorted by name.
pub fn json_files(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| e.to_string())?
        .filter_map(|e| e.ok().map(|e| e.path()))
        // A directory, a FIFO or a socket is not a file.
        .filter(|p| {
            (p.is_file() || (p.is_symlink() && !p.exists()))
                && p.extension().is_some_and(|x| x == "json")
        })
        .collect();
    files.sort();
    Ok(files)
}
