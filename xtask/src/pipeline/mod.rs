//! The paper's pipeline, one module per stage: prepare a sequence (simulate, graphs, pairs),
//! train, score pairs with a network or a descriptor and evaluate them, report.

mod evaluate;
mod network;
mod prepare;
mod report;
mod reproduce;
mod train;

pub use evaluate::{Detector, Evaluated, EvaluationJob, Metrics, evaluate_pairs, write_evaluation};
pub use network::{NetworkScorer, frame_input, load_model};
pub use prepare::{PreparedSequence, prepare_sequence};
pub use report::{Report, SequenceResult};
pub use reproduce::{ReproduceConfig, reproduce};
pub use train::{TrainedModel, train_on_sequences};

/// Progress of a stage: `(stage, done, total)`.
pub type Progress<'a> = &'a (dyn Fn(&str, usize, usize) + Sync);
