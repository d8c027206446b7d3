//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong when reading, writing or building semantic graphs.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// A text file has a malformed line.
    #[error("{path}:{line}: {reason}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// One-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// An input path is not a regular file (a FIFO, a device, a folder, ...).
    #[error("{path}: {kind}, not a regular file")]
    NotAFile {
        /// The path.
        path: PathBuf,
        /// What it is instead (`a FIFO`, `a folder`, ...).
        kind: &'static str,
    },
    /// A binary file's size does not fit its record size.
    #[error("{path}: size {len} bytes is not a multiple of {record} bytes")]
    BinarySize {
        /// The file.
        path: PathBuf,
        /// Its size in bytes.
        len: u64,
        /// The record size it must be a multiple of.
        record: usize,
    },
    /// A `.bin` scan holds more points than a scan may (`scan::MAX_SCAN_POINTS`).
    #[error("{path}: {points} points, more than the {max} a scan may hold")]
    ScanTooLarge {
        /// The file.
        path: PathBuf,
        /// Points in the file (its size over 16 bytes).
        points: u64,
        /// The most a scan may hold.
        max: usize,
    },
    /// A label file does not have one label per point.
    #[error("{path}: {labels} labels for {points} points")]
    LabelCount {
        /// The label file.
        path: PathBuf,
        /// Labels in the file.
        labels: usize,
        /// Points in the scan.
        points: usize,
    },
    /// A JSON file is malformed or does not have the expected shape.
    #[error("{path}: {reason}")]
    Json {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// An output folder was made with other settings than a run that would add to it (see
    /// [`crate::settings::check_or_record`]).
    #[error(
        "{path}: this folder was made with other settings ({difference}); use another --out \
         or delete the folder"
    )]
    OtherSettings {
        /// The folder's settings record.
        path: PathBuf,
        /// The first setting that differs.
        difference: String,
    },
    /// A binary file ends before the data its header announces.
    #[error("{path}: truncated: {len} bytes, {needed} needed")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Its size in bytes.
        len: u64,
        /// The size its header announces.
        needed: u64,
    },
    /// A pose file has no pose for a frame (KITTI-360 leaves out frames where the car
    /// stood still).
    #[error("{path}: no pose for frame {frame}")]
    NoPose {
        /// The pose file.
        path: PathBuf,
        /// The frame asked for.
        frame: usize,
    },
    /// Values that do not fit together (array lengths, class indices, ...).
    #[error("{context}: {reason}")]
    Invalid {
        /// Where the values come from (a file or an argument).
        context: String,
        /// What is wrong.
        reason: String,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Wraps an I/O error with the file it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// A malformed line of a text file.
    pub fn parse(path: impl Into<PathBuf>, line: usize, reason: impl Into<String>) -> Self {
        Error::Parse {
            path: path.into(),
            line,
            reason: reason.into(),
        }
    }

    /// A malformed JSON file.
    pub(crate) fn json(path: impl Into<PathBuf>, reason: impl ToString) -> Self {
        Error::Json {
            path: path.into(),
            reason: reason.to_string(),
        }
    }

    /// Values that do not fit together.
    pub(crate) fn invalid(context: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Invalid {
            context: context.into(),
            reason: reason.into(),
        }
    }
}
