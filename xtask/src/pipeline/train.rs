//! Stage 2 of a reproduction run: train the paper's model on the pairs of the training
//! sequences and save it as `OUT/model/paper.{mpk,json}`.

use super::Progress;
use super::prepare::PreparedSequence;
use super::reproduce::ReproduceConfig;
use burn::tensor::backend::AutodiffBackend;
use semgat::training::{GraphPair, GraphPairs, Progress as TrainingProgress, Run, Trained, train};
use semgat::{ModelConfig, checkpoint};
use std::collections::BTreeMap;

/// A trained model and what it was trained on.
pub struct TrainedModel<B: AutodiffBackend> {
    /// The training run's result.
    pub trained: Trained<B>,
    /// Training pairs used.
    pub pairs: usize,
}

/// Trains `model_config` on every labelled pair of the training sequences whose two graphs
/// exist, and saves the model.
///
/// # Errors
/// Training and checkpoint errors.
pub fn train_on_sequences<B: AutodiffBackend>(
    config: &ReproduceConfig,
    model_config: &ModelConfig,
    sequences: &BTreeMap<String, PreparedSequence>,
    device: &B::Device,
    progress: Progress,
) -> anyhow::Result<TrainedModel<B>> {
    let mut training_pairs = GraphPairs::new();
    for s in config
        .train_sequences
        .iter()
        .filter_map(|name| sequences.get(name))
    {
        let mut index = BTreeMap::new();
        for p in &s.pairs.pairs {
            for f in [p.i, p.j] {
                if let (None, Some(g)) = (index.get(&f), s.graphs.get(&f)) {
                    index.insert(f, training_pairs.push_graph(g.clone()));
                }
            }
            if let (Some(&first), Some(&second)) = (index.get(&p.i), index.get(&p.j)) {
                training_pairs.push_pair(GraphPair {
                    first,
                    second,
                    positive: p.positive,
                })?;
            }
        }
    }
    let training = config.training.clone().with_seed(config.seed);
    let run = Run::new(model_config, &training, &training_pairs);
    let trained = train::<B>(&run, device, &mut |p| {
        if let TrainingProgress::Epoch { report, .. } = p {
            progress("training", report.epoch, training.epochs);
        }
    })?;
    checkpoint::save(
        &trained.model,
        model_config,
        &config.out.join("model").join("paper"),
    )?;
    Ok(TrainedModel {
        trained,
        pairs: training_pairs.len(),
    })
}
