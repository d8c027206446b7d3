//! The state of a run in memory and its epochs: initialisation or resume, the optimiser
//! steps, the best epoch.

use super::config::TrainingConfig;
use super::draw::{DrawnBatch, draw_batch};
use super::loss::binary_cross_entropy;
use super::progress::{BestEpoch, EpochReport, Progress, StepReport};
use super::run::Run;
use super::seeds::{Stream, derive, step_seed};
use super::state::DataIdentity;
use super::validation::Validation;
use crate::FusedAutodiffBackend;
use crate::model::Model;
use crate::{Error, Result};
use burn::optim::adaptor::OptimizerAdaptor;
use burn::optim::{AdamW, AdamWConfig, GradientsParams, Optimizer};
use burn::prelude::*;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use std::sync::Mutex;
use std::time::Instant;

/// Serialises the steps that seed burn's backend generator and draw from it (a process-wide
/// generator): weight initialisation.
static BACKEND_RNG: Mutex<()> = Mutex::new(());

/// Runs `f` with the backend generator seeded with `seed`, no other run drawing meanwhile.
fn with_backend_seed<B: Backend, T>(device: &B::Device, seed: u64, f: impl FnOnce() -> T) -> T {
    let _guard = BACKEND_RNG
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    B::seed(device, seed);
    f()
}

/// AdamW with every field set from `training` (burn's defaults differ from PyTorch's).
fn adamw(training: &TrainingConfig) -> AdamWConfig {
    AdamWConfig::new()
        .with_beta_1(training.beta_1)
        .with_beta_2(training.beta_2)
        .with_epsilon(training.epsilon)
        .with_weight_decay(training.weight_decay)
        .with_cautious_weight_decay(false)
        .with_amsgrad(false)
        .with_grad_clipping(None)
}

/// AdamW over the model.
pub(crate) type AdamWOptimizer<B> = OptimizerAdaptor<AdamW, Model<B>, B>;

/// A run in memory: the model, AdamW's state and what the finished epochs reported.
pub(crate) struct Session<B: FusedAutodiffBackend> {
    /// The model.
    pub model: Model<B>,
    /// AdamW and its moments.
    pub optimizer: AdamWOptimizer<B>,
    /// One report per finished epoch.
    pub history: Vec<EpochReport>,
    /// The best epoch so far.
    pub best: Option<BestEpoch>,
    /// Its model.
    pub best_model: Option<Model<B>>,
    /// What the run trains on, as recorded in checkpoints.
    pub data: DataIdentity,
    /// Optimiser steps an epoch.
    pub steps: usize,
}

impl<B: FusedAutodiffBackend> Session<B> {
    /// A fresh session (weights initialised from the seed), or the one checkpointed in the
    /// run's folder when resuming.
    pub(crate) fn start(run: &Run<'_>, device: &B::Device) -> Result<Self> {
        let data = DataIdentity::of(run.pairs, run.validation.as_ref().map(|v| v.pairs));
        let init_seed = derive(run.training.seed, Stream::Init, 0, 0);
        let mut session = Session {
            model: with_backend_seed::<B, _>(device, init_seed, || run.model.init(device)),
            optimizer: adamw(run.training).init::<B, Model<B>>(),
            history: Vec::new(),
            best: None,
            best_model: None,
            data,
            steps: run.pairs.len().div_ceil(run.training.batch_size),
        };
        let Some(folder) = &run.folder else {
            return Ok(session);
        };
        match folder.read_state()? {
            Some(state) if folder.resume => {
                state.check_matches(
                    run.model,
                    run.training,
                    &session.data,
                    &folder.state_path(),
                )?;
                (session.model, session.optimizer) =
                    folder.load(&state, session.model, session.optimizer, device)?;
                folder.settle(&state)?;
                if state.best.is_some() {
                    session.best_model = Some(folder.load_best::<B>(device)?);
                }
                (session.history, session.best) = (state.history, state.best);
                Ok(session)
            }
            Some(_) => Err(Error::Resume {
                path: folder.state_path(),
                reason: "a checkpoint is already there: resume it, or train into another folder"
                    .into(),
            }),
            None => Ok(session),
        }
    }

    /// Keeps the last epoch as the best one (in memory and in the run's folder) when its
    /// validation max F1 is at least the best so far.
    pub(crate) fn keep_best(
        &mut self,
        run: &Run<'_>,
        validation: Option<Validation>,
    ) -> Result<()> {
        let Some(v) = validation else {
            return Ok(());
        };
        let improves = self.best.is_none_or(|b| v.max_f1 >= b.validation.max_f1);
        if !improves {
            return Ok(());
        }
        self.best = Some(BestEpoch {
            epoch: self.history.len(),
            validation: v,
        });
        self.best_model = Some(self.model.clone());
        if let Some(folder) = &run.folder {
            crate::checkpoint::save(&self.model, run.model, &folder.best_stem())?;
        }
        Ok(())
    }
}

/// Trains epoch `epoch` (from 0) of `run`: shuffles the pairs, draws them in batches of
/// which there are `steps`, and takes an AdamW step on each. Returns the model and the mean
/// loss. (The model is passed by value so that the optimiser can update its tensors in place.)
pub(crate) fn train_epoch<B: FusedAutodiffBackend>(
    mut model: Model<B>,
    optimizer: &mut AdamWOptimizer<B>,
    run: &Run<'_>,
    (epoch, steps): (usize, usize),
    device: &B::Device,
    observer: &mut dyn FnMut(&Progress),
) -> Result<(Model<B>, f64)> {
    let (config, training) = (run.model, run.training);
    let mut order: Vec<usize> = (0..run.pairs.len()).collect();
    let shuffle = derive(training.seed, Stream::Shuffle, epoch as u64, 0);
    order.shuffle(&mut ChaCha8Rng::seed_from_u64(shuffle));
    let mut loss_sum = 0.0;
    for (step, chunk) in order.chunks(training.batch_size).enumerate() {
        let started = Instant::now();
        let draw = (training.seed, epoch, training.augment);
        let batch = draw_batch::<B>(run.pairs, chunk, &config.encoder, draw, device)?;
        let dropout_seed =
            (config.encoder.dropout > 0.0).then(|| step_seed(training.seed, epoch, step));
        let scores = forward_step(&model, &batch, dropout_seed);
        let loss = binary_cross_entropy(scores, batch.targets);
        let value = f64::from(loss.clone().into_scalar().elem::<f32>());
        if !value.is_finite() {
            return Err(Error::Diverged {
                epoch: epoch + 1,
                step: step + 1,
            });
        }
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optimizer.step(training.learning_rate, model, grads);
        loss_sum += value;
        observer(&Progress::Step(StepReport {
            epoch: epoch + 1,
            step: step + 1,
            steps,
            loss: value,
            pairs_per_second: chunk.len() as f64 / started.elapsed().as_secs_f64(),
        }));
    }
    Ok((model, loss_sum / steps as f64))
}

/// The scores of one training step's forward pass; with a dropout seed (a model with
/// dropout), the encoder's masks are drawn from it, a function of (seed, epoch, step).
fn forward_step<B: FusedAutodiffBackend>(
    model: &Model<B>,
    batch: &DrawnBatch<B>,
    dropout_seed: Option<u64>,
) -> Tensor<B, 1> {
    match dropout_seed {
        Some(seed) => model.forward_dropout(&batch.first, &batch.second, seed).0,
        None => model.forward(&batch.first, &batch.second).0,
    }
}
