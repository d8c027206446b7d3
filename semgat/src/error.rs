//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong in `semgat`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A checkpoint file could not be read at all (not a zip, truncated, bad pickle, ...).
    #[error("{path}: not a readable checkpoint: {reason}")]
    CheckpointFormat {
        /// The checkpoint file.
        path: PathBuf,
        /// What the reader reported.
        reason: String,
    },
    /// The model expects a tensor that the checkpoint lacks.
    #[error("{path}: missing key `{key}` (model parameter `{param}`)")]
    MissingKey {
        /// The checkpoint file.
        path: PathBuf,
        /// The checkpoint's key name that was looked for.
        key: String,
        /// The model's parameter path.
        param: String,
    },
    /// The checkpoint holds a tensor that the model has no place for.
    #[error("{path}: unexpected key `{key}`")]
    UnexpectedKey {
        /// The checkpoint file.
        path: PathBuf,
        /// The checkpoint's key name.
        key: String,
    },
    /// A checkpoint tensor has another shape than the model's parameter.
    #[error("{path}: key `{key}` has shape {found:?}, the model expects {expected:?}")]
    Shape {
        /// The checkpoint file.
        path: PathBuf,
        /// The checkpoint's key name.
        key: String,
        /// The model's shape.
        expected: Vec<usize>,
        /// The checkpoint's shape.
        found: Vec<usize>,
    },
    /// A checkpoint tensor could not be applied for another reason.
    #[error("{path}: key `{key}`: {reason}")]
    Tensor {
        /// The checkpoint file.
        path: PathBuf,
        /// The checkpoint's key name.
        key: String,
        /// What went wrong.
        reason: String,
    },
    /// A record of the project's own format could not be saved or loaded.
    #[error("{path}: {reason}")]
    Record {
        /// The record file.
        path: PathBuf,
        /// What the recorder reported.
        reason: String,
    },
    /// A JSON file (pairs, config) could not be parsed.
    #[error("{path}: {reason}")]
    Json {
        /// The file.
        path: PathBuf,
        /// What the parser reported.
        reason: String,
    },
    /// A training setting is out of its range.
    #[error("training setting `{setting}` is {reason}")]
    Setting {
        /// The setting's name (a field of `TrainingConfig`).
        setting: String,
        /// The value and what is wrong with it.
        reason: String,
    },
    /// A model configuration's setting is out of its range (see [`crate::ModelConfig::check`]).
    #[error("model setting `{setting}` is {reason}")]
    ModelSetting {
        /// The setting's path in the configuration (`encoder.node_num`).
        setting: String,
        /// The value and what is wrong with it.
        reason: String,
    },
    /// A set of pairs to train or validate on is empty.
    #[error("no {set} pairs")]
    NoPairs {
        /// Which set (`training`, `validation`).
        set: String,
    },
    /// A pair names a frame whose graph file does not exist.
    #[error("{list}: pair ({i}, {j}) needs {graph}, which does not exist")]
    MissingGraph {
        /// Where the pair came from (a pair list, a generated set).
        list: String,
        /// The pair's first frame.
        i: usize,
        /// The pair's second frame.
        j: usize,
        /// The missing graph file.
        graph: PathBuf,
    },
    /// A run cannot be resumed from its checkpoint (another model, other settings or data,
    /// no checkpoint), or a fresh run would overwrite one.
    #[error("{path}: {reason}")]
    Resume {
        /// The checkpoint's state file (or the run folder).
        path: PathBuf,
        /// What does not match.
        reason: String,
    },
    /// The training loss stopped being a finite number.
    #[error(
        "training diverged: the loss of epoch {epoch}, step {step} is not finite (try a lower learning rate)"
    )]
    Diverged {
        /// The epoch, from 1.
        epoch: usize,
        /// The step within the epoch, from 1.
        step: usize,
    },
    /// An input does not fit the model (wrong layout, missing descriptor, ...).
    #[error("invalid input: {0}")]
    Input(String),
    /// The device asked for cannot run (see [`crate::Device`]).
    #[error("device: {0}")]
    Device(String),
    /// The backend could not read a tensor back (or its values were not floats).
    #[error("a tensor could not be read from the backend: {0}")]
    TensorRead(String),
    /// An error from `semgraph`.
    #[error(transparent)]
    Graph(#[from] semgraph::Error),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Wraps an I/O error with the file it concerns.
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        semgraph::Error::io(path, source).into()
    }
}
