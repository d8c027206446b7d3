//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong in registration, odometry, the pose graph and its files.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading a scan, poses or calibration failed.
    #[error(transparent)]
    Data(#[from] semgraph::Error),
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

    /// Wraps an I/O error with the file it concerns.
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        semgraph::Error::io(path, source).into()
    }

    /// A malformed line of a text file.
    pub(crate) fn parse(path: impl Into<PathBuf>, line: usize, reason: impl Into<String>) -> Self {
        semgraph::Error::parse(path, line, reason).into()
    }
}
