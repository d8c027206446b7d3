//! A small training loop: binary cross-entropy on pair labels with AdamW.

use crate::data::GraphBatch;
use crate::model::{Model, ModelConfig};
use burn::module::AutodiffModule;
use burn::optim::{AdamWConfig, GradientsParams, Optimizer};
use burn::prelude::*;
use burn::tensor::backend::AutodiffBackend;

/// Optimiser settings; every AdamW field is set explicitly (burn's defaults differ from
/// PyTorch's).
#[derive(Config, Debug)]
pub struct TrainingConfig {
    /// The model to train.
    pub model: ModelConfig,
    /// Learning rate.
    #[config(default = 1e-3)]
    pub learning_rate: f64,
    /// AdamW beta 1.
    #[config(default = 0.9)]
    pub beta_1: f32,
    /// AdamW beta 2.
    #[config(default = 0.999)]
    pub beta_2: f32,
    /// AdamW epsilon (PyTorch's default).
    #[config(default = 1e-8)]
    pub epsilon: f32,
    /// AdamW weight decay.
    #[config(default = 5e-4)]
    pub weight_decay: f32,
}

impl TrainingConfig {
    /// The AdamW optimiser of these settings.
    pub fn optimizer(&self) -> AdamWConfig {
        AdamWConfig::new()
            .with_beta_1(self.beta_1)
            .with_beta_2(self.beta_2)
            .with_epsilon(self.epsilon)
            .with_weight_decay(self.weight_decay)
    }
}

/// Mean binary cross-entropy of scores in (0, 1) against labels in {0, 1}.
///
/// # Shapes
/// - scores, labels: `[batch]`
/// - output: `[1]`
pub fn bce_loss<B: Backend>(scores: Tensor<B, 1>, labels: Tensor<B, 1>) -> Tensor<B, 1> {
    let eps = 1e-7;
    let p = scores.clamp(eps, 1.0 - eps);
    let ones = labels.ones_like();
    (labels.clone() * p.clone().log() + (ones.clone() - labels) * (ones - p).log())
        .mean()
        .neg()
}

/// The loss of a batch of labelled pairs.
///
/// # Shapes
/// - labels: `[batch]` (1 same place, 0 different)
/// - output: `[1]`
pub fn pair_loss<B: Backend>(
    model: &Model<B>,
    g1: &GraphBatch<B>,
    g2: &GraphBatch<B>,
    labels: Tensor<B, 1>,
) -> Tensor<B, 1> {
    let (scores, _, _) = model.forward(g1, g2);
    bce_loss(scores, labels)
}

/// Trains `model` for one step per item of `batches` (first graphs, second graphs, labels)
/// and returns it with the loss of every step.
pub fn train<B, I>(mut model: Model<B>, config: &TrainingConfig, batches: I) -> (Model<B>, Vec<f32>)
where
    B: AutodiffBackend,
    I: IntoIterator<Item = (GraphBatch<B>, GraphBatch<B>, Tensor<B, 1>)>,
{
    let mut optimizer = config.optimizer().init::<B, Model<B>>();
    let mut losses = Vec::new();
    for (g1, g2, labels) in batches {
        let loss = pair_loss(&model, &g1, &g2, labels);
        losses.push(loss.clone().into_scalar().elem::<f32>());
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optimizer.step(config.learning_rate, model, grads);
    }
    (model, losses)
}

/// The trained model without its autodiff wrapper, for inference.
pub fn into_inference<B: AutodiffBackend>(model: Model<B>) -> Model<B::InnerBackend> {
    model.valid()
}
