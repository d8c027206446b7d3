//! Training with the published recipe (`shared/reference/TRAINING.md`): labelled graph pairs,
//! node subsampling redrawn at every draw, the six augmentations, binary cross-entropy, AdamW,
//! validation after every epoch with the best epoch kept, and a checkpoint after every epoch
//! from which a killed run resumes to the weights an uninterrupted run ends with.
//!
//! ```no_run
//! use burn::backend::Autodiff;
//! use semgat::training::{GraphPairs, Run, TrainingConfig, Validation, ValidationSet, train};
//! use semgat::{CpuBackend, ModelConfig};
//! # fn pairs() -> GraphPairs { GraphPairs::new() }
//! let (training_pairs, validation_pairs) = (pairs(), pairs());
//! let model = ModelConfig::paper();
//! let settings = TrainingConfig::new().with_epochs(2);
//! // The caller rates validation scores (e.g. max F1 with `semeval`).
//! let metric = |_scores: &[f64], _labels: &[bool]| Validation {
//!     max_f1: 0.0,
//!     average_precision: 0.0,
//! };
//! let run = Run::new(&model, &settings, &training_pairs)
//!     .with_validation(ValidationSet { pairs: &validation_pairs, metric: &metric })
//!     .in_folder("out/train", true);
//! let trained = train::<Autodiff<CpuBackend>>(&run, &Default::default(), &mut |_| {})?;
//! # Ok::<(), semgat::Error>(())
//! ```

pub mod augment;
mod config;
mod draw;
mod loss;
mod pairs;
mod progress;
mod run;
mod seeds;
mod session;
mod state;
mod validation;

pub use config::{Recipe, TrainingConfig};
pub use draw::draw_pair;
pub use loss::binary_cross_entropy;
pub use pairs::{GraphPair, GraphPairs};
pub use progress::{BestEpoch, EpochReport, Progress, StepReport};
pub use run::{History, Run, Trained, train, train_on};
pub use seeds::step_seed;
pub use state::RunFolder;
pub use validation::{Validation, ValidationMetric, ValidationSet, validation_scores};
