//! Small models, the validation metric and a weight reader shared by the training tests.

use crate::places::max_f1;
use burn::backend::Autodiff;
use burn::prelude::*;
use semgat::training::Validation;
use semgat::{ComparatorConfig, CpuBackend, EncoderConfig, Model, ModelConfig};

/// The training backend.
pub type Train = Autodiff<CpuBackend>;

/// The paper's architecture, small: 12 nodes, k = 5, two GAT layers of 16, 16-d vectors.
pub fn small_model() -> ModelConfig {
    ModelConfig::new(
        EncoderConfig::paper()
            .with_node_num(12)
            .with_k(5)
            .with_hidden(vec![16])
            .with_vector_size(16),
        ComparatorConfig::paper().with_vector_size(16),
    )
}

/// [`small_model`] with its encoder changed by `change`.
pub fn small_model_with(change: impl FnOnce(EncoderConfig) -> EncoderConfig) -> ModelConfig {
    let mut model = small_model();
    model.encoder = change(model.encoder);
    model
}

/// Max F1 by the test's oracle; no AP (0).
pub fn metric(scores: &[f64], labels: &[bool]) -> Validation {
    Validation {
        max_f1: max_f1(scores, labels),
        average_precision: 0.0,
    }
}

/// Every float parameter and batch-norm statistic of `model`, as bits.
pub fn weights<B: Backend>(model: &Model<B>) -> Vec<Vec<u32>> {
    let values = semgat::checkpoint::tensor_values(model).unwrap();
    values
        .iter()
        .map(|t| t.iter().map(|v| v.to_bits()).collect())
        .collect()
}

/// Serialises the tests that run burn's autodiff: a `backward()` in one thread can free the
/// graph another thread is still building (tracel-ai/burn#5573), which loses a gradient.
/// Training itself runs one backward at a time; only tests run several at once.
pub fn autodiff_lock() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}
