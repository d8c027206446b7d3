//! A run's folder: the checkpoint of the latest epoch (model, optimiser state, history, best
//! so far), the best model and the log of every epoch.
//!
//! ```text
//! ROOT/checkpoint/state.json          what was trained so far, and on what
//! ROOT/checkpoint/model-EEEE.mpk      the model after epoch EEEE
//! ROOT/checkpoint/optimizer-EEEE.mpk  AdamW's moments after epoch EEEE
//! ROOT/best/model.{mpk,json}          the best epoch's model (loadable by `checkpoint::load`)
//! ROOT/log.jsonl                      one `EpochReport` a line
//! ```
//!
//! Every file is written by atomic rename. The records of an epoch are written first, then
//! `state.json`, which names them, then the older records are removed: a run killed at any
//! point leaves a `state.json` whose records are complete. No generator state is saved: every
//! random step of epoch `e` is seeded from the run's seed and `e` (see `seeds`).

use super::config::TrainingConfig;
use super::pairs::GraphPairs;
use super::progress::{BestEpoch, EpochReport};
use crate::checkpoint::{read_record, write_record};
use crate::model::{Model, ModelConfig};
use crate::{Error, Result};
use burn::module::Module;
use burn::optim::Optimizer;
use burn::prelude::Backend;
use burn::tensor::backend::AutodiffBackend;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The version of `state.json`'s layout.
const FORMAT: u32 = 1;

/// Where a run keeps its files, and whether it continues from them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunFolder {
    /// The folder.
    pub root: PathBuf,
    /// Continue from the checkpoint there (a fresh start when there is none).
    pub resume: bool,
}

impl RunFolder {
    /// `ROOT/checkpoint/state.json`.
    pub fn state_path(&self) -> PathBuf {
        self.root.join("checkpoint").join("state.json")
    }

    /// `ROOT/best/model`: the stem of the best model (`.mpk` record, `.json` config).
    pub fn best_stem(&self) -> PathBuf {
        self.root.join("best").join("model")
    }

    /// `ROOT/log.jsonl`.
    pub fn log_path(&self) -> PathBuf {
        self.root.join("log.jsonl")
    }

    /// A record file of the checkpoint.
    fn record_path(&self, name: &str) -> PathBuf {
        self.root.join("checkpoint").join(name)
    }

    /// The state of the checkpoint, `None` when there is none.
    ///
    /// # Errors
    /// [`semgraph::Error::Io`] or [`Error::Json`] naming `state.json` when it cannot be read.
    pub(crate) fn read_state(&self) -> Result<Option<RunState>> {
        let path = self.state_path();
        if !path.exists() {
            return Ok(None);
        }
        let text =
            std::fs::read_to_string(&path).map_err(|source| Error::io(path.clone(), source))?;
        let state: RunState = serde_json::from_str(&text).map_err(|e| Error::Json {
            path: path.clone(),
            reason: e.to_string(),
        })?;
        if state.format != FORMAT {
            return Err(Error::Resume {
                path,
                reason: format!(
                    "checkpoint format {} (this build reads {FORMAT})",
                    state.format
                ),
            });
        }
        Ok(Some(state))
    }

    /// Writes the checkpoint of `state` with `model` and `optimizer`, then the log.
    ///
    /// # Errors
    /// [`Error::Record`] or I/O errors naming the file.
    pub(crate) fn save<B, O>(&self, state: &RunState, model: &Model<B>, optimizer: &O) -> Result<()>
    where
        B: AutodiffBackend,
        O: Optimizer<Model<B>, B>,
    {
        write_record::<B, _>(
            model.clone().into_record(),
            &self.record_path(&state.model_record),
        )?;
        write_record::<B, _>(
            optimizer.to_record(),
            &self.record_path(&state.optimizer_record),
        )?;
        let json = serde_json::to_string_pretty(state).map_err(|e| Error::Json {
            path: self.state_path(),
            reason: e.to_string(),
        })?;
        semgraph::write_atomic(&self.state_path(), json.as_bytes())?;
        self.settle(state)
    }

    /// What follows `state.json` in [`RunFolder::save`]: the older records removed, the log
    /// written from the state's history. Also called when a run is resumed, so that a run
    /// killed between `state.json` and the log (even after its last epoch, when the resumed
    /// run has nothing left to train) ends with its log and records complete.
    ///
    /// # Errors
    /// I/O errors naming the file.
    pub(crate) fn settle(&self, state: &RunState) -> Result<()> {
        self.remove_stale_records(state)?;
        let mut log = String::new();
        for report in &state.history {
            let line = serde_json::to_string(report).map_err(|e| Error::Json {
                path: self.log_path(),
                reason: e.to_string(),
            })?;
            log.push_str(&line);
            log.push('\n');
        }
        Ok(semgraph::write_atomic(&self.log_path(), log.as_bytes())?)
    }

    /// Removes the checkpoint's records of earlier epochs (the state names the current ones).
    fn remove_stale_records(&self, state: &RunState) -> Result<()> {
        let dir = self.root.join("checkpoint");
        let entries = std::fs::read_dir(&dir).map_err(|source| Error::io(dir.clone(), source))?;
        for entry in entries {
            let entry = entry.map_err(|source| Error::io(dir.clone(), source))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            let record = name.ends_with(".mpk");
            if record && name != state.model_record && name != state.optimizer_record {
                std::fs::remove_file(entry.path())
                    .map_err(|source| Error::io(entry.path(), source))?;
            }
        }
        Ok(())
    }

    /// Loads the checkpoint's model and optimiser state into `model` and `optimizer`.
    ///
    /// # Errors
    /// [`semgraph::Error::Io`] or [`Error::Record`] naming the record file.
    pub(crate) fn load<B, O>(
        &self,
        state: &RunState,
        model: Model<B>,
        optimizer: O,
        device: &B::Device,
    ) -> Result<(Model<B>, O)>
    where
        B: AutodiffBackend,
        O: Optimizer<Model<B>, B>,
    {
        let model_record = read_record::<B, _>(&self.record_path(&state.model_record), device)?;
        let optimizer_record =
            read_record::<B, _>(&self.record_path(&state.optimizer_record), device)?;
        Ok((
            model.load_record(model_record),
            optimizer.load_record(optimizer_record),
        ))
    }

    /// The best model saved by the run.
    ///
    /// # Errors
    /// As [`crate::checkpoint::load`].
    pub(crate) fn load_best<B: Backend>(&self, device: &B::Device) -> Result<Model<B>> {
        Ok(crate::checkpoint::load::<B>(&self.best_stem(), device)?.0)
    }
}

/// What a training run trains on: pair counts and fingerprints of both sets.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct DataIdentity {
    /// Training pairs.
    pub training_pairs: usize,
    /// [`GraphPairs::fingerprint`] of the training set, as hex.
    pub training_fingerprint: String,
    /// Validation pairs, when validated.
    pub validation_pairs: Option<usize>,
    /// Fingerprint of the validation set.
    pub validation_fingerprint: Option<String>,
}

impl DataIdentity {
    /// The identity of a training set and its validation set.
    pub fn of(training: &GraphPairs, validation: Option<&GraphPairs>) -> Self {
        DataIdentity {
            training_pairs: training.len(),
            training_fingerprint: format!("{:016x}", training.fingerprint()),
            validation_pairs: validation.map(GraphPairs::len),
            validation_fingerprint: validation.map(|v| format!("{:016x}", v.fingerprint())),
        }
    }
}

/// `checkpoint/state.json`: everything of a run but its tensors.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct RunState {
    /// Layout version.
    pub format: u32,
    /// The model's configuration.
    pub model: Value,
    /// The training settings (`epochs` may grow when a run is resumed).
    pub training: TrainingConfig,
    /// The data trained on.
    pub data: DataIdentity,
    /// One report per finished epoch.
    pub history: Vec<EpochReport>,
    /// The best epoch so far.
    pub best: Option<BestEpoch>,
    /// The model record's file name in `checkpoint/`.
    pub model_record: String,
    /// The optimiser record's file name in `checkpoint/`.
    pub optimizer_record: String,
}

impl RunState {
    /// The state after the epochs of `history`.
    pub fn new(
        model: &ModelConfig,
        training: &TrainingConfig,
        data: &DataIdentity,
        history: &[EpochReport],
        best: Option<BestEpoch>,
    ) -> Result<Self> {
        let done = history.len();
        Ok(RunState {
            format: FORMAT,
            model: config_value(model)?,
            training: training.clone(),
            data: data.clone(),
            history: history.to_vec(),
            best,
            model_record: format!("model-{done:04}.mpk"),
            optimizer_record: format!("optimizer-{done:04}.mpk"),
        })
    }

    /// Checks that this checkpoint was trained with `model`, `training` (its epochs aside) on
    /// `data`; `path` names the state file in the error.
    ///
    /// # Errors
    /// [`Error::Resume`] naming the first setting that differs.
    pub fn check_matches(
        &self,
        model: &ModelConfig,
        training: &TrainingConfig,
        data: &DataIdentity,
        path: &Path,
    ) -> Result<()> {
        let mismatch = |what: &str, difference: String| {
            Err(Error::Resume {
                path: path.to_path_buf(),
                reason: format!(
                    "the checkpoint was trained with another {what} ({difference}): \
                     resume with the same one, or train into another folder"
                ),
            })
        };
        if let Some(d) = first_difference(&self.model, &config_value(model)?, "model") {
            return mismatch("model", d);
        }
        let same_epochs = training.clone().with_epochs(self.training.epochs);
        let (was, now) = (to_value(&self.training)?, to_value(&same_epochs)?);
        if let Some(d) = first_difference(&was, &now, "training") {
            return mismatch("training setting", d);
        }
        if self.data != *data {
            return mismatch(
                "data",
                format!(
                    "{} training pairs {} then, {} {} now",
                    self.data.training_pairs,
                    self.data.training_fingerprint,
                    data.training_pairs,
                    data.training_fingerprint
                ),
            );
        }
        Ok(())
    }
}

/// A model configuration as JSON.
fn config_value(model: &ModelConfig) -> Result<Value> {
    to_value(model)
}

/// Any serialisable value as JSON.
fn to_value<T: Serialize>(value: &T) -> Result<Value> {
    serde_json::to_value(value).map_err(|e| Error::Input(format!("unserialisable setting: {e}")))
}

/// The path and both values of the first place where `a` and `b` differ.
fn first_difference(a: &Value, b: &Value, path: &str) -> Option<String> {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            keys.into_iter().find_map(|k| {
                let (u, v) = (
                    x.get(k).unwrap_or(&Value::Null),
                    y.get(k).unwrap_or(&Value::Null),
                );
                first_difference(u, v, &format!("{path}.{k}"))
            })
        }
        _ if a == b => None,
        _ => Some(format!("{path} was {a}, is {b}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_name_the_nested_field() {
        let a = serde_json::json!({"encoder": {"k": 10, "node_num": 50}, "x": 1});
        let b = serde_json::json!({"encoder": {"k": 10, "node_num": 100}, "x": 1});
        assert_eq!(
            first_difference(&a, &b, "model").as_deref(),
            Some("model.encoder.node_num was 50, is 100")
        );
        assert_eq!(first_difference(&a, &a, "model"), None);
    }
}
