//! The training settings: the paper's recipe by default, the released config as one switch.

use crate::model::ModelConfig;
use crate::{Error, Result};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

/// Settings of [`train`](super::train). The defaults are the paper's text: AdamW at learning
/// rate 1e-4, batch 128, 50 epochs, the six augmentations. Every AdamW field is set
/// explicitly because burn's defaults differ from PyTorch's; the paper does not state a
/// weight decay, so PyTorch's AdamW default (1e-2) stands.
#[derive(Config, Debug, PartialEq)]
pub struct TrainingConfig {
    /// Passes over the training pairs.
    #[config(default = 50)]
    pub epochs: usize,
    /// Pairs per optimiser step.
    #[config(default = 128)]
    pub batch_size: usize,
    /// AdamW learning rate (constant: the released trainer never steps its scheduler).
    #[config(default = 1e-4)]
    pub learning_rate: f64,
    /// AdamW decoupled weight decay.
    #[config(default = 1e-2)]
    pub weight_decay: f32,
    /// AdamW first-moment decay.
    #[config(default = 0.9)]
    pub beta_1: f32,
    /// AdamW second-moment decay.
    #[config(default = 0.999)]
    pub beta_2: f32,
    /// AdamW epsilon (PyTorch's default).
    #[config(default = 1e-8)]
    pub epsilon: f32,
    /// Whether each drawn pair is augmented (the six transforms of [`super::augment`]).
    #[config(default = true)]
    pub augment: bool,
    /// Seed of every random step: initial weights, shuffling, node subsampling,
    /// augmentation and dropout.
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

    /// Checks the settings.
    ///
    /// # Errors
    /// [`Error::Setting`] naming the setting: no epochs, an empty batch, a learning rate that
    /// is not a positive finite number, a weight decay or beta outside its range.
    pub fn check(&self) -> Result<()> {
        let bad = |setting: &str, reason: String| {
            Err(Error::Setting {
                setting: setting.into(),
                reason,
            })
        };
        if self.epochs == 0 {
            return bad("epochs", "0: at least one epoch is needed".into());
        }
        if self.batch_size == 0 {
            return bad("batch_size", "0: at least one pair a step is needed".into());
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return bad(
                "learning_rate",
                format!("{}: must be positive", self.learning_rate),
            );
        }
        if !(self.weight_decay.is_finite() && self.weight_decay >= 0.0) {
            return bad(
                "weight_decay",
                format!("{}: must be 0 or more", self.weight_decay),
            );
        }
        for (name, beta) in [("beta_1", self.beta_1), ("beta_2", self.beta_2)] {
            if !(0.0..1.0).contains(&beta) {
                return bad(name, format!("{beta}: must be in [0, 1)"));
            }
        }
        Ok(())
    }
}

/// The two published sets of hyper-parameters (see `shared/reference/TRAINING.md`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Recipe {
    /// The paper's text: learning rate 1e-4, weight decay unstated (PyTorch's default 1e-2),
    /// dropout unstated (the model's own, 0 by default).
    #[default]
    Paper,
    /// The released config `sgpr_geo_attention_attention_fusion.yml`: learning rate 1e-3,
    /// weight decay 5e-4, dropout 0.05.
    Released,
}

impl Recipe {
    /// The training settings of the recipe (50 epochs, batch 128, seed 0).
    pub fn training(self) -> TrainingConfig {
        match self {
            Recipe::Paper => TrainingConfig::new(),
            Recipe::Released => TrainingConfig::new()
                .with_learning_rate(1e-3)
                .with_weight_decay(5e-4),
        }
    }

    /// The dropout probability the recipe sets, `None` where it keeps the model's own (the
    /// paper's text states none, and [`crate::EncoderConfig`] defaults to 0).
    pub fn dropout(self) -> Option<f64> {
        match self {
            Recipe::Paper => None,
            Recipe::Released => Some(0.05),
        }
    }

    /// `model` with the recipe's dropout.
    pub fn model(self, model: &ModelConfig) -> ModelConfig {
        let mut model = model.clone();
        if let Some(dropout) = self.dropout() {
            model.encoder.dropout = dropout;
        }
        model
    }
}
