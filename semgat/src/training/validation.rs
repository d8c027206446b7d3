//! Validation after every epoch: every graph of the validation set is encoded once (in
//! inference mode), each pair is scored from the cached vectors, and the caller turns the
//! scores into metrics (semgat does not compute precision-recall curves).

use super::draw::validation_input;
use super::pairs::GraphPairs;
use crate::Result;
use crate::model::{Model, ModelConfig};
use serde::{Deserialize, Serialize};

/// Graphs encoded per forward pass.
const ENCODE_BATCH: usize = 64;
/// Pairs compared per forward pass.
const COMPARE_BATCH: usize = 4096;

/// What the caller measured on the validation scores of an epoch.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Validation {
    /// Best F1 over all thresholds; the best checkpoint is the epoch with the highest.
    pub max_f1: f64,
    /// Average precision.
    pub average_precision: f64,
}

/// The metric a caller computes from the scores (one per pair, higher: more alike) and the
/// labels (true: revisit) of the validation pairs, in pair order.
pub type ValidationMetric<'a> = &'a dyn Fn(&[f64], &[bool]) -> Validation;

/// A held-out set of pairs scored after every epoch, and the metric that rates the scores.
#[derive(Clone, Copy)]
pub struct ValidationSet<'a> {
    /// The pairs (with their graphs).
    pub pairs: &'a GraphPairs,
    /// Turns scores and labels into the epoch's [`Validation`].
    pub metric: ValidationMetric<'a>,
}

/// Scores every pair of `set` with `model` (in inference mode when `B` records no gradients).
/// Graphs with more nodes than the model takes are subsampled with seeds of `seed` and the
/// graph, the same in every epoch.
///
/// # Errors
/// [`crate::Error::Input`] when the graphs do not fit the model.
pub fn validation_scores<B: crate::FusedBackend>(
    model: &Model<B>,
    config: &ModelConfig,
    set: &GraphPairs,
    seed: u64,
    device: &B::Device,
) -> Result<Vec<f64>> {
    let inputs: Vec<_> = (0..set.graphs().len())
        .map(|g| validation_input(set, g, &config.encoder, seed))
        .collect();
    let vectors = model
        .encoder
        .encode(&inputs, &config.encoder, ENCODE_BATCH, device)?;
    let mut scores = Vec::with_capacity(set.len());
    for chunk in set.pairs().chunks(COMPARE_BATCH) {
        let e1: Vec<Vec<f32>> = chunk.iter().map(|p| vectors[p.first].clone()).collect();
        let e2: Vec<Vec<f32>> = chunk.iter().map(|p| vectors[p.second].clone()).collect();
        let batch = model.comparator.compare(&e1, &e2, device)?;
        scores.extend(batch.into_iter().map(f64::from));
    }
    Ok(scores)
}
