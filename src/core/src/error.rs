//! The crate's error type. Reader errors name the file and the line; history errors name the sample.

use std::path::PathBuf;

/// Everything that can go wrong in `neurosym-core`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file or directory could not be read.
    #[error("cannot read {}: {reason}", path.display())]
    Io {
        /// The path that failed.
        path: PathBuf,
        /// The operating system's reason.
        reason: std::io::Error,
    },
    /// A line of a data file is malformed (wrong column count, not a number, non-finite, ...).
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// A split directory holds no data file.
    #[error("no data files (*.txt) in {}", path.display())]
    NoDataFiles {
        /// The directory that was searched.
        path: PathBuf,
    },
    /// A timestamped history cannot be resampled.
    #[error(transparent)]
    History(#[from] HistoryError),
    /// An argument is out of its domain (e.g. `pred_len = 0`).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
}

/// Why a timestamped history was refused. Indices are 0-based positions in the history.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HistoryError {
    /// The history has no points.
    #[error("history is empty")]
    Empty,
    /// A time stamp or coordinate is NaN or infinite.
    #[error("history point {index} has a non-finite value ({field} = {value})")]
    NonFinite {
        /// Index of the offending point.
        index: usize,
        /// `t`, `x` or `y`.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// Time stamps go backwards.
    #[error("history is not sorted: point {index} has t = {t} < previous t = {previous}")]
    Unsorted {
        /// Index of the offending point.
        index: usize,
        /// Its time stamp.
        t: f64,
        /// The previous time stamp.
        previous: f64,
    },
    /// Two points share a time stamp.
    #[error("history has a duplicate time stamp t = {t} at points {} and {index}", index - 1)]
    DuplicateTime {
        /// Index of the second point with that stamp.
        index: usize,
        /// The repeated time stamp.
        t: f64,
    },
    /// The newest point is further behind the reference time than the policy allows.
    #[error(
        "history is stale: newest point at t = {newest}, {age:.3} s before the snapshot stamp (limit {limit:.3} s)"
    )]
    Stale {
        /// Time of the newest point.
        newest: f64,
        /// Seconds between the newest point and the reference time.
        age: f64,
        /// The policy's limit.
        limit: f64,
    },
    /// The newest point lies after the reference time.
    #[error("history point at t = {newest} is after the snapshot stamp {stamp}")]
    FromTheFuture {
        /// Time of the newest point.
        newest: f64,
        /// The reference time.
        stamp: f64,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
