//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong in registration, odometry, the pose graph and its files.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading a scan, poses or calibration failed.
    #[error(transparent)]
    Data(#[from] semgraph::Error),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// A line of a g2o file is malformed.
    #[error("{path}:{line}: {reason}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// One-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// Registration found too few same-label correspondences to constrain a pose.
    #[error("registration: {found} correspondences, at least {needed} needed")]
    TooFewCorrespondences {
        /// Correspondences found.
        found: usize,
        /// The minimum required.
        needed: usize,
    },
    /// A solve produced a non-finite or singular step.
    #[error("{what}: {reason}")]
    Numerical {
        /// Which solve.
        what: &'static str,
        /// What went wrong.
        reason: String,
    },
    /// Values that do not fit together (indices, lengths, configuration).
    #[error("{context}: {reason}")]
    Invalid {
        /// Where the values come from.
        context: String,
        /// What is wrong.
        reason: String,
    },
    /// Processing one frame of a run failed.
    #[error("frame {frame}: {source}")]
    Frame {
        /// The frame number.
        frame: usize,
        /// What failed.
        source: Box<Error>,
    },
    /// A loop scorer failed.
    #[error("loop scorer: {0}")]
    Scorer(String),
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Values that do not fit together.
    pub(crate) fn invalid(context: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Invalid {
            context: context.into(),
            reason: reason.into(),
        }
    }

    /// A malformed line of a text file.
    pub(crate) fn parse(path: impl Into<PathBuf>, line: usize, reason: impl Into<String>) -> Self {
        Error::Parse {
            path: path.into(),
            line,
            reason: reason.into(),
        }
    }
}
