//! Problem files (format 1, the problem-format document) and solutions.
//!
//! `types.rs` holds the problem and its errors; [`Problem::from_json`]
//! reads (`read.rs`): strictly, every error named by its JSON path, all of
//! a file's errors at once. [`Problem::to_json`] and [`SolutionOut`] write
//! (`write.rs`); [`AnalysisOut`] and [`LocateOut`] are the analyses of
//! `analyze` and `locate` (`analysis.rs`); [`JsonLines`] splits a `.jsonl`
//! file into problems (`lines.rs`). Decisions where the format is silent are listed in
//! `read.rs` and the README.

mod analysis;
mod lines;
mod rank;
mod read;
mod types;
mod write;

pub use analysis::{
    AnalysisOut, AxisOut, CandidateOut, ClosedFormOut, ClosureOut, GraspMatrixOut, LocateOut,
    third_finger,
};
pub use lines::{JsonLine, JsonLines};
pub use rank::{RankedOut, RankingOut};
pub use read::{SolutionForces, contact_forces_from_json, read_disturbance, read_limited};
pub use types::{Answer, FORMAT_VERSION, FileError, MAX_FILE_BYTES, Problem, ProblemError};
pub use write::{
    AgentOut, AnalyticOut, CheckOut, ContactOut, LimitOut, LineStatus, SolutionOut, SolverOut,
    TwistOut, WorstCaseOut, WrenchOut, solution_line,
};
