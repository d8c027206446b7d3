//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong when simulating a sequence.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a SemanticKITTI file failed.
    #[error(transparent)]
    Data(#[from] semgraph::Error),
    /// A sensor configuration file is malformed or inconsistent.
    #[error("{context}: {reason}")]
    Config {
        /// The file or option.
        context: String,
        /// What is wrong.
        reason: String,
    },
    /// A trajectory is missing, empty or unusable.
    #[error("trajectory {name}: {reason}")]
    Trajectory {
        /// The sequence or file.
        name: String,
        /// What is wrong.
        reason: String,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A bad configuration value.
    pub(crate) fn config(context: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Config {
            context: context.into(),
            reason: reason.into(),
        }
    }

    /// An unusable trajectory.
    pub(crate) fn trajectory(name: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Trajectory {
            name: name.into(),
            reason: reason.into(),
        }
    }

    /// Wraps an I/O error with the file it concerns.
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        semgraph::Error::io(path, source).into()
    }
}
