//! What a training run reports as it goes: a step, an epoch, the best epoch so far.

use super::validation::Validation;
use serde::{Deserialize, Serialize};

/// One optimiser step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// The epoch, from 1.
    pub epoch: usize,
    /// The step within the epoch, from 1.
    pub step: usize,
    /// Steps in an epoch.
    pub steps: usize,
    /// Binary cross-entropy of the step's batch.
    pub loss: f64,
    /// Pairs per second of the step (drawing, forward, backward and update).
    pub pairs_per_second: f64,
}

/// One finished epoch: a line of `log.jsonl`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpochReport {
    /// The epoch, from 1.
    pub epoch: usize,
    /// Mean binary cross-entropy over the epoch's steps.
    pub mean_loss: f64,
    /// The caller's metrics on the validation pairs, when there are any.
    pub validation: Option<Validation>,
    /// Training pairs per second over the epoch (validation excluded).
    pub pairs_per_second: f64,
    /// Wall-clock seconds of the epoch, validation included.
    pub seconds: f64,
    /// The learning rate of the epoch.
    pub learning_rate: f64,
}

/// The epoch with the highest validation max F1 so far (a later epoch wins a tie, as in the
/// released trainer).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BestEpoch {
    /// The epoch, from 1.
    pub epoch: usize,
    /// Its validation metrics.
    pub validation: Validation,
}

/// An event of a training run, passed to the caller's observer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Progress<'a> {
    /// Training starts (or resumes) at epoch `first_epoch` (from 1) of `epochs`, with
    /// `steps` optimiser steps an epoch.
    Start {
        /// The first epoch this call trains.
        first_epoch: usize,
        /// The last epoch.
        epochs: usize,
        /// Optimiser steps an epoch.
        steps: usize,
    },
    /// An optimiser step is done.
    Step(StepReport),
    /// An epoch is done, validated and checkpointed.
    Epoch {
        /// The epoch.
        report: &'a EpochReport,
        /// The best epoch so far.
        best: Option<&'a BestEpoch>,
    },
}
