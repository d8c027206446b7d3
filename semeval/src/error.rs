//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong when scoring, evaluating, plotting or tabulating.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading scans, poses or pair lists.
    #[error(transparent)]
    Graph(#[from] semgraph::Error),
    /// A pair names a frame for which there is nothing to score (no scan, graph or vector).
    #[error("{pairs}: pair ({i}, {j}) names frame {frame}, but {missing}")]
    MissingFrame {
        /// Where the pairs come from (usually the pair list's path).
        pairs: String,
        /// First frame of the pair.
        i: usize,
        /// Second frame of the pair.
        j: usize,
        /// The frame that is missing.
        frame: usize,
        /// What is missing, e.g. `graphs/08/000123.json does not exist`.
        missing: String,
    },
    /// There are no pairs to evaluate.
    #[error("{pairs}: no pairs to evaluate")]
    EmptyPairs {
        /// Where the pairs come from.
        pairs: String,
    },
    /// The pairs are all revisits or all non-revisits, so precision-recall and ROC are undefined.
    #[error("{pairs}: {positives} revisits and {negatives} non-revisits: both are needed")]
    OneClass {
        /// Where the pairs come from.
        pairs: String,
        /// Revisit pairs.
        positives: usize,
        /// Non-revisit pairs.
        negatives: usize,
    },
    /// Scores and labels differ in number.
    #[error("{pairs}: {scores} scores for {labels} pairs")]
    ScoreCount {
        /// Where the pairs come from.
        pairs: String,
        /// Scores given.
        scores: usize,
        /// Pairs given.
        labels: usize,
    },
    /// A score is NaN or infinite.
    #[error("{pairs}: pair ({i}, {j}) has the score {score}")]
    NonFiniteScore {
        /// Where the pairs come from.
        pairs: String,
        /// First frame of the pair.
        i: usize,
        /// Second frame of the pair.
        j: usize,
        /// The score.
        score: f64,
    },
    /// A descriptor setting that cannot work (no rings, no range, ...).
    #[error("invalid descriptor configuration: {0}")]
    Config(String),
    /// A figure could not be drawn or written.
    #[error("{path}: {reason}")]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// What the plotting library reported.
        reason: String,
    },
    /// JSON could not be read or written (the embedded paper tables, a metrics file).
    #[error("{context}: {reason}")]
    Json {
        /// The file or data concerned.
        context: String,
        /// What the parser reported.
        reason: String,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Wraps an I/O error with the file it concerns.
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        semgraph::Error::io(path, source).into()
    }

    /// A malformed line of a text file.
    pub(crate) fn parse(path: impl Into<PathBuf>, line: usize, reason: impl Into<String>) -> Self {
        semgraph::Error::parse(path, line, reason).into()
    }
}
