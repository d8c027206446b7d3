//! The training loop: shuffle, draw, step, validate, keep the best, checkpoint.

use super::config::TrainingConfig;
use super::draw::{DrawnBatch, draw_batch};
use super::loss::binary_cross_entropy;
use super::pairs::GraphPairs;
use super::progress::{BestEpoch, EpochReport, Progress, StepReport};
use super::seeds::{Stream, derive, step_seed};
use super::state::{DataIdentity, RunFolder, RunState};
use super::validation::{ValidationSet, validation_scores};
use crate::encoder::Geometry;
use crate::model::{Model, ModelConfig};
use crate::{Error, Result};
use burn::module::AutodiffModule;
use burn::optim::{AdamWConfig, GradientsParams, Optimizer};
use burn::prelude::*;
use burn::tensor::backend::AutodiffBackend;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use std::sync::Mutex;
use std::time::Instant;

/// One training run: the model, the settings, the pairs, and optionally a validation set and
/// a folder for checkpoints.
#[derive(Clone)]
pub struct Run<'a> {
    /// The model to train (the paper's, SGPR, an ablation, any node count).
    pub model: &'a ModelConfig,
    /// The settings.
    pub training: &'a TrainingConfig,
    /// The training pairs.
    pub pairs: &'a GraphPairs,
    /// Pairs scored after every epoch; the best epoch's model is kept.
    pub validation: Option<ValidationSet<'a>>,
    /// Where checkpoints, the best model and the log go (`None`: nothing is written).
    pub folder: Option<RunFolder>,
}

impl<'a> Run<'a> {
    /// A run of `model` on `pairs` with `training`, without validation or files.
    pub fn new(
        model: &'a ModelConfig,
        training: &'a TrainingConfig,
        pairs: &'a GraphPairs,
    ) -> Self {
        Run {
            model,
            training,
            pairs,
            validation: None,
            folder: None,
        }
    }

    /// The run validated on `validation` after every epoch.
    pub fn with_validation(mut self, validation: ValidationSet<'a>) -> Self {
        self.validation = Some(validation);
        self
    }

    /// The run checkpointed into `root` after every epoch; with `resume`, continued from the
    /// checkpoint found there.
    pub fn in_folder(mut self, root: impl Into<std::path::PathBuf>, resume: bool) -> Self {
        self.folder = Some(RunFolder {
            root: root.into(),
            resume,
        });
        self
    }
}

/// A trained model and its history.
#[derive(Debug)]
pub struct Trained<B: AutodiffBackend> {
    /// The model after the last epoch.
    pub model: Model<B>,
    /// The model of the best epoch (the last epoch's without validation).
    pub best_model: Model<B>,
    /// The best epoch, when validated.
    pub best: Option<BestEpoch>,
    /// One report per epoch (a resumed run's earlier epochs included).
    pub epochs: Vec<EpochReport>,
}

impl<B: AutodiffBackend> Trained<B> {
    /// Mean binary cross-entropy of the last epoch.
    pub fn final_loss(&self) -> f64 {
        self.epochs.last().map_or(f64::NAN, |e| e.mean_loss)
    }
}

/// Serialises the steps that seed burn's backend generator and draw from it (a process-wide
/// generator): weight initialisation, and forward passes with dropout.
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

/// Trains `run.model` on `run.pairs` with the published recipe: every epoch shuffles the
/// pairs, draws each pair anew (node subsampling, augmentation), takes AdamW steps on the
/// binary cross-entropy, scores the validation pairs, keeps the best epoch, and checkpoints.
/// Every random step is seeded from `run.training.seed`; a resumed run ends with the weights
/// of an uninterrupted one. `observer` sees every step and epoch.
///
/// # Errors
/// [`Error::Setting`] for settings out of range, [`Error::NoPairs`] for an empty training or
/// validation set, [`Error::Input`] when the graphs do not fit the model, [`Error::Resume`]
/// when the folder's checkpoint is of another model, settings or data (or a fresh run would
/// overwrite it), [`Error::Diverged`] when the loss stops being finite, and the errors of
/// reading and writing checkpoints. Nothing is written before the first epoch ends.
pub fn train<B: AutodiffBackend>(
    run: &Run<'_>,
    device: &B::Device,
    observer: &mut dyn FnMut(&Progress),
) -> Result<Trained<B>> {
    let (config, training) = (run.model, run.training);
    training.check()?;
    check_pairs(run.pairs, config, "training")?;
    if let Some(v) = &run.validation {
        check_pairs(v.pairs, config, "validation")?;
    }
    let data = DataIdentity::of(run.pairs, run.validation.as_ref().map(|v| v.pairs));
    let mut model: Model<B> =
        with_backend_seed::<B, _>(device, derive(training.seed, Stream::Init, 0, 0), || {
            config.init(device)
        });
    let mut optimizer = adamw(training).init::<B, Model<B>>();
    let mut history = Vec::new();
    let mut best: Option<BestEpoch> = None;
    let mut best_model: Option<Model<B>> = None;
    if let Some(folder) = &run.folder {
        match folder.read_state()? {
            Some(state) if folder.resume => {
                state.check_matches(config, training, &data, &folder.state_path())?;
                (model, optimizer) = folder.load(&state, model, optimizer, device)?;
                if state.best.is_some() {
                    best_model = Some(folder.load_best::<B>(device)?);
                }
                (history, best) = (state.history, state.best);
            }
            Some(_) => {
                return Err(Error::Resume {
                    path: folder.state_path(),
                    reason: "a checkpoint is already there: resume it, or train into another \
                             folder"
                        .into(),
                });
            }
            None => {}
        }
    }

    let steps = run.pairs.len().div_ceil(training.batch_size);
    observer(&Progress::Start {
        first_epoch: history.len() + 1,
        epochs: training.epochs,
        steps,
    });
    for epoch in history.len()..training.epochs {
        let started = Instant::now();
        let mut order: Vec<usize> = (0..run.pairs.len()).collect();
        let shuffle = derive(training.seed, Stream::Shuffle, epoch as u64, 0);
        order.shuffle(&mut ChaCha8Rng::seed_from_u64(shuffle));
        let mut loss_sum = 0.0;
        for (step, chunk) in order.chunks(training.batch_size).enumerate() {
            let step_started = Instant::now();
            let draw = (training.seed, epoch, training.augment);
            let batch = draw_batch::<B>(run.pairs, chunk, &config.encoder, draw, device)?;
            let dropout_seed =
                (config.encoder.dropout > 0.0).then(|| step_seed(training.seed, epoch, step));
            let scores = forward_step(&model, &batch, dropout_seed, device);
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
                pairs_per_second: chunk.len() as f64 / step_started.elapsed().as_secs_f64(),
            }));
        }
        let training_seconds = started.elapsed().as_secs_f64();
        let validation = match &run.validation {
            Some(v) => {
                let scores =
                    validation_scores(&model.valid(), config, v.pairs, training.seed, device)?;
                Some((v.metric)(&scores, &v.pairs.labels()))
            }
            None => None,
        };
        history.push(EpochReport {
            epoch: epoch + 1,
            mean_loss: loss_sum / steps as f64,
            validation,
            pairs_per_second: run.pairs.len() as f64 / training_seconds,
            seconds: started.elapsed().as_secs_f64(),
            learning_rate: training.learning_rate,
        });
        if let Some(v) = validation
            && best.is_none_or(|b| v.max_f1 >= b.validation.max_f1)
        {
            best = Some(BestEpoch {
                epoch: epoch + 1,
                validation: v,
            });
            best_model = Some(model.clone());
            if let Some(folder) = &run.folder {
                crate::checkpoint::save(&model, config, &folder.best_stem())?;
            }
        }
        if let Some(folder) = &run.folder {
            let state = RunState::new(config, training, &data, &history, best)?;
            folder.save(&state, &model, &optimizer)?;
        }
        observer(&Progress::Epoch {
            report: &history[epoch],
            best: best.as_ref(),
        });
    }
    Ok(Trained {
        best_model: best_model.unwrap_or_else(|| model.clone()),
        model,
        best,
        epochs: history,
    })
}

/// The scores of one training step's forward pass. With a dropout seed (a model with
/// dropout), the backend generator is seeded with it first, so that the masks are a function
/// of (seed, epoch, step).
fn forward_step<B: AutodiffBackend>(
    model: &Model<B>,
    batch: &DrawnBatch<B>,
    dropout_seed: Option<u64>,
    device: &B::Device,
) -> Tensor<B, 1> {
    let forward = || model.forward(&batch.first, &batch.second).0;
    match dropout_seed {
        Some(seed) => with_backend_seed::<B, _>(device, seed, forward),
        None => forward(),
    }
}

/// Checks that `set` has pairs and that its graphs fit `config`.
fn check_pairs(set: &GraphPairs, config: &ModelConfig, name: &str) -> Result<()> {
    if set.is_empty() {
        return Err(Error::NoPairs {
            set: name.into(),
            detail: String::new(),
        });
    }
    if config.encoder.geometry == Some(Geometry::Fpfh) {
        let lacking = set.graphs().iter().position(|g| {
            g.nodes.iter().any(|n| {
                n.descriptor
                    .as_ref()
                    .is_none_or(|d| d.len() != semgraph::FPFH_LEN)
            })
        });
        if let Some(g) = lacking {
            return Err(Error::Input(format!(
                "{name} graph {g} has nodes without a {}-value FPFH descriptor, which the \
                 model's geometry branch reads (build the graphs with FPFH)",
                semgraph::FPFH_LEN
            )));
        }
    }
    Ok(())
}
