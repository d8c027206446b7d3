//! `OUT/summary.json`: what a training run did, with the validation set's chance level.

use super::Args;
use semgat::training::{GraphPairs, History, Run, TrainingConfig, Validation};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// `OUT/summary.json`.
#[derive(Serialize)]
pub struct Summary<'a> {
    model: &'a str,
    config: serde_json::Value,
    training: &'a TrainingConfig,
    train_sequences: &'a [String],
    validation_sequence: &'a str,
    pair_source: String,
    training_pairs: usize,
    training_positives: usize,
    validation_pairs: usize,
    validation_positives: usize,
    /// Max F1 and AP of a constant score on the validation pairs.
    validation_chance: Validation,
    best_epoch: Option<usize>,
    best_validation: Option<Validation>,
    epochs: usize,
    final_loss: f64,
    /// Mean training pairs per second over the epochs (validation excluded).
    pairs_per_second: f64,
    /// Wall-clock seconds of this invocation.
    seconds: f64,
}

impl<'a> Summary<'a> {
    /// The summary of a finished run of `args` validated on `validation`.
    pub fn of(
        args: &'a Args,
        (run, validation): (&Run<'a>, &GraphPairs),
        history: &History,
        pair_source: String,
        started: Instant,
    ) -> anyhow::Result<Self> {
        let positives = validation.positives();
        let chance = semeval::Chance::of(positives, validation.len() - positives);
        // Each epoch's training time is its pairs over its rate (validation excluded).
        let training_seconds: f64 = history
            .epochs
            .iter()
            .map(|e| run.pairs.len() as f64 / e.pairs_per_second)
            .sum();
        Ok(Summary {
            model: &args.model,
            config: serde_json::to_value(run.model)?,
            training: run.training,
            train_sequences: &args.train_sequences,
            validation_sequence: &args.validation_sequence,
            pair_source,
            training_pairs: run.pairs.len(),
            training_positives: run.pairs.positives(),
            validation_pairs: validation.len(),
            validation_positives: validation.positives(),
            validation_chance: Validation {
                max_f1: chance.max_f1,
                average_precision: chance.average_precision,
            },
            best_epoch: history.best.map(|b| b.epoch),
            best_validation: history.best.map(|b| b.validation),
            epochs: history.epochs.len(),
            final_loss: history.final_loss(),
            pairs_per_second: (run.pairs.len() * history.epochs.len()) as f64 / training_seconds,
            seconds: started.elapsed().as_secs_f64(),
        })
    }

    /// Writes `OUT/summary.json` atomically.
    pub fn write(&self, out: &Path) -> anyhow::Result<()> {
        let json = serde_json::to_string_pretty(self)?;
        Ok(semgraph::write_atomic(
            &out.join("summary.json"),
            json.as_bytes(),
        )?)
    }

    /// The run in one line.
    pub fn line(&self, out: &Path) -> String {
        format!(
            "{} epochs on {} pairs; best epoch {} with validation max F1 {:.3} (chance {:.3}) -> {}",
            self.epochs,
            self.training_pairs,
            self.best_epoch.map_or("-".into(), |e| e.to_string()),
            self.best_validation.map_or(f64::NAN, |v| v.max_f1),
            self.validation_chance.max_f1,
            out.join("best").display()
        )
    }
}
