//! Training: binary cross-entropy on labelled graph pairs with AdamW, seeded shuffling.

use crate::data::GraphBatch;
use crate::model::{Model, ModelConfig};
use crate::{Error, Result};
use burn::optim::{AdamWConfig, GradientsParams, Optimizer};
use burn::prelude::*;
use burn::tensor::backend::AutodiffBackend;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use semgraph::ModelInput;

/// One labelled pair of model inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainingPair {
    /// The first graph.
    pub first: ModelInput,
    /// The second graph.
    pub second: ModelInput,
    /// Whether the pair is a revisit.
    pub positive: bool,
}

/// Settings of [`train`]. The defaults are the paper's (AdamW, learning rate 1e-4, batch 128,
/// 50 epochs); every AdamW field is set explicitly because burn's defaults differ from
/// PyTorch's.
#[derive(Config, Debug, PartialEq)]
pub struct TrainingConfig {
    /// Passes over the training pairs.
    #[config(default = 50)]
    pub epochs: usize,
    /// Pairs per optimiser step.
    #[config(default = 128)]
    pub batch_size: usize,
    /// AdamW learning rate.
    #[config(default = 1e-4)]
    pub learning_rate: f64,
    /// AdamW decoupled weight decay (PyTorch's default).
    #[config(default = 1e-2)]
    pub weight_decay: f32,
    /// AdamW epsilon (PyTorch's default).
    #[config(default = 1e-8)]
    pub epsilon: f32,
    /// Seed of the initial weights and of the shuffling.
    #[config(default = 0)]
    pub seed: u64,
}

impl TrainingConfig {
    /// A short schedule for quick runs and tests: 8 epochs of batch 64 at learning rate 1e-3.
    pub fn quick() -> Self {
        Self::new()
            .with_epochs(8)
            .with_batch_size(64)
            .with_learning_rate(1e-3)
    }
}

/// A trained model and its loss history.
#[derive(Debug)]
pub struct Trained<B: AutodiffBackend> {
    /// The model after the last step.
    pub model: Model<B>,
    /// Mean binary cross-entropy of each epoch.
    pub epoch_losses: Vec<f64>,
    /// Mean binary cross-entropy of the last epoch.
    pub final_loss: f64,
}

/// Binary cross-entropy of probabilities `p` against 0/1 `targets`, clamped away from 0 and 1.
///
/// # Shapes
/// - p, targets: `[batch]`
/// - output: `[1]`
pub fn binary_cross_entropy<B: Backend>(p: Tensor<B, 1>, targets: Tensor<B, 1>) -> Tensor<B, 1> {
    let p = p.clamp(1e-7, 1.0 - 1e-7);
    let ones = targets.ones_like();
    let loss = targets.clone() * p.clone().log() + (ones.clone() - targets) * (ones - p).log();
    loss.mean().neg()
}

/// Trains a model of `config` on `pairs`, calling `progress(epoch, epochs)` after each epoch.
///
/// # Errors
/// [`Error::Input`] when there are no pairs or the inputs do not fit the model.
pub fn train<B: AutodiffBackend>(
    config: &ModelConfig,
    pairs: &[TrainingPair],
    training: &TrainingConfig,
    device: &B::Device,
    progress: &dyn Fn(usize, usize),
) -> Result<Trained<B>> {
    if pairs.is_empty() {
        return Err(Error::Input("no training pairs".into()));
    }
    B::seed(device, training.seed);
    let mut model: Model<B> = config.init(device);
    let mut optimizer = AdamWConfig::new()
        .with_beta_1(0.9)
        .with_beta_2(0.999)
        .with_epsilon(training.epsilon)
        .with_weight_decay(training.weight_decay)
        .init();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(training.seed);
    let mut order: Vec<usize> = (0..pairs.len()).collect();
    let mut epoch_losses = Vec::with_capacity(training.epochs);
    for epoch in 0..training.epochs {
        order.shuffle(&mut rng);
        let (mut sum, mut batches) = (0.0, 0usize);
        for chunk in order.chunks(training.batch_size.max(1)) {
            let first: Vec<&ModelInput> = chunk.iter().map(|&i| &pairs[i].first).collect();
            let second: Vec<&ModelInput> = chunk.iter().map(|&i| &pairs[i].second).collect();
            let targets: Vec<f32> = chunk
                .iter()
                .map(|&i| f32::from(u8::from(pairs[i].positive)))
                .collect();
            let g1 = GraphBatch::new(&first, config.encoder.geometry, device)?;
            let g2 = GraphBatch::new(&second, config.encoder.geometry, device)?;
            let (scores, _, _) = model.forward(&g1, &g2);
            let targets =
                Tensor::<B, 1>::from_data(TensorData::new(targets, [chunk.len()]), device);
            let loss = binary_cross_entropy(scores, targets);
            sum += f64::from(loss.clone().into_scalar().elem::<f32>());
            batches += 1;
            let grads = GradientsParams::from_grads(loss.backward(), &model);
            model = optimizer.step(training.learning_rate, model, grads);
        }
        epoch_losses.push(sum / batches.max(1) as f64);
        progress(epoch + 1, training.epochs);
    }
    let final_loss = epoch_losses.last().copied().unwrap_or(f64::NAN);
    Ok(Trained {
        model,
        epoch_losses,
        final_loss,
    })
}
