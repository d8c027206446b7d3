//! The training loop: shuffle, draw, step, validate, keep the best, checkpoint.

use super::config::TrainingConfig;
use super::pairs::GraphPairs;
use super::progress::{BestEpoch, EpochReport, Progress};
use super::session::{Session, train_epoch};
use super::state::{RunFolder, RunState};
use super::validation::{ValidationSet, validation_scores};
use crate::data::Geometry;
use crate::model::{Model, ModelConfig};
use crate::{AutodiffJob, Device, Error, Result};
use burn::module::AutodiffModule;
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
pub struct Trained<B: crate::FusedAutodiffBackend> {
    /// The model after the last epoch.
    pub model: Model<B>,
    /// The model of the best epoch (the last epoch's without validation).
    pub best_model: Model<B>,
    /// The epochs and the best of them.
    pub history: History,
}

/// What a training run went through, whatever backend ran it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct History {
    /// The best epoch, when validated.
    pub best: Option<BestEpoch>,
    /// One report per epoch (a resumed run's earlier epochs included).
    pub epochs: Vec<EpochReport>,
}

impl History {
    /// Mean binary cross-entropy of the last epoch.
    pub fn final_loss(&self) -> f64 {
        self.epochs.last().map_or(f64::NAN, |e| e.mean_loss)
    }
}

/// Trains `run.model` on `run.pairs` with the published recipe: every epoch shuffles the
/// pairs, draws each pair anew (node subsampling, augmentation), takes AdamW steps on the
/// binary cross-entropy, scores the validation pairs, keeps the best epoch, and checkpoints.
/// Every random step is seeded from `run.training.seed`; a resumed run ends with the weights
/// of an uninterrupted one. `observer` sees every step and epoch.
///
/// # Errors
/// [`Error::ModelSetting`] for a model configuration out of range ([`ModelConfig::check`]),
/// [`Error::Setting`] for settings out of range, [`Error::NoPairs`] for an empty training or
/// validation set, [`Error::Input`] when the graphs do not fit the model, [`Error::Resume`]
/// when the folder's checkpoint is of another model, settings or data (or a fresh run would
/// overwrite it), [`Error::Diverged`] when the loss stops being finite, and the errors of
/// reading and writing checkpoints. Nothing is written before the first epoch ends.
pub fn train<B: crate::FusedAutodiffBackend>(
    run: &Run<'_>,
    device: &B::Device,
    observer: &mut dyn FnMut(&Progress),
) -> Result<Trained<B>> {
    run.model.check()?;
    run.training.check()?;
    check_pairs(run.pairs, run.model, "training")?;
    if let Some(v) = &run.validation {
        check_pairs(v.pairs, run.model, "validation")?;
    }
    let mut session = Session::<B>::start(run, device)?;
    let (first, epochs) = (session.history.len(), run.training.epochs);
    observer(&Progress::Start {
        first_epoch: first + 1,
        epochs,
        steps: session.steps,
    });
    for epoch in first..epochs {
        let started = Instant::now();
        let (model, mean_loss) = train_epoch(
            session.model,
            &mut session.optimizer,
            run,
            (epoch, session.steps),
            device,
            observer,
        )?;
        session.model = model;
        let pairs_per_second = run.pairs.len() as f64 / started.elapsed().as_secs_f64();
        let validation = match &run.validation {
            Some(v) => {
                let model = session.model.valid();
                let scores =
                    validation_scores(&model, run.model, v.pairs, run.training.seed, device)?;
                Some((v.metric)(&scores, &v.pairs.labels()))
            }
            None => None,
        };
        session.history.push(EpochReport {
            epoch: epoch + 1,
            mean_loss,
            validation,
            pairs_per_second,
            seconds: started.elapsed().as_secs_f64(),
            learning_rate: run.training.learning_rate,
        });
        session.keep_best(run, validation)?;
        if let Some(folder) = &run.folder {
            let state = RunState::new(
                run.model,
                run.training,
                &session.data,
                &session.history,
                session.best,
            )?;
            folder.save(&state, &session.model, &session.optimizer)?;
        }
        observer(&Progress::Epoch {
            report: &session.history[epoch],
            best: session.best.as_ref(),
        });
    }
    Ok(Trained {
        best_model: session.best_model.unwrap_or_else(|| session.model.clone()),
        model: session.model,
        history: History {
            best: session.best,
            epochs: session.history,
        },
    })
}

/// [`train`] on the backend of `device`, for callers that do not name one: the models are
/// in the run's folder (its `best/`), the history is returned.
///
/// # Errors
/// The errors of [`train`], and [`Error::Device`] when `device` cannot run.
pub fn train_on(
    run: &Run<'_>,
    device: Device,
    observer: &mut dyn FnMut(&Progress),
) -> Result<History> {
    struct Job<'r, 'a, 'o> {
        run: &'r Run<'a>,
        observer: &'o mut dyn FnMut(&Progress),
    }
    impl AutodiffJob for Job<'_, '_, '_> {
        type Output = Result<History>;
        fn run<B: crate::FusedAutodiffBackend>(self, device: &B::Device) -> Result<History> {
            train::<B>(self.run, device, self.observer).map(|t| t.history)
        }
    }
    device.train(Job { run, observer })?
}

/// Checks that `set` has pairs and that its graphs fit `config`: every node class has its
/// one-hot row, and every node the FPFH descriptor a geometry branch on FPFH reads.
fn check_pairs(set: &GraphPairs, config: &ModelConfig, name: &str) -> Result<()> {
    if set.is_empty() {
        return Err(Error::NoPairs { set: name.into() });
    }
    let layout = config.encoder.input_config();
    for (graph, source) in set.graphs().iter().zip(set.sources()) {
        layout.check_graph(graph, &format!("{name} {source}"))?;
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
                "{name} {} has nodes without a {}-value FPFH descriptor, which the model's \
                 geometry branch reads (build the graphs with FPFH)",
                set.sources()[g],
                semgraph::FPFH_LEN
            )));
        }
    }
    Ok(())
}
