//! A reproduction run, the stages in order: prepare every sequence (simulate, graphs,
//! pairs), train the paper's model on the training sequences, score the test sequences'
//! pairs with it, and write the report.

use super::Progress;
use super::network::NetworkScorer;
use super::prepare::prepare_sequence;
use super::report::{Report, SequenceResult};
use super::train::train_on_sequences;
use burn::module::AutodiffModule;
use burn::tensor::backend::AutodiffBackend;
use semeval::{Evaluation, ScoredPair};
use semgat::training::TrainingConfig;
use semgat::{ModelConfig, checkpoint};
use semgraph::SemanticGraph;
use semsim::{LidarConfig, TrajectorySource};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::PathBuf;
use std::time::Instant;

/// What a reproduction run does.
#[derive(Clone, Debug, PartialEq)]
pub struct ReproduceConfig {
    /// Work folder: `dataset/`, `graphs/`, `pairs/`, `model/` and the report go here.
    pub out: PathBuf,
    /// Sequences the model is trained on.
    pub train_sequences: Vec<String>,
    /// Sequences it is evaluated on.
    pub test_sequences: Vec<String>,
    /// Where the trajectories come from.
    pub trajectory: TrajectorySource,
    /// Simulate every `stride`-th frame.
    pub stride: usize,
    /// Frames to consider before the stride (`None`: all).
    pub frames: Option<Range<usize>>,
    /// The simulated sensor.
    pub lidar: LidarConfig,
    /// Seed of the worlds, pair draws, node sampling and training (it replaces
    /// `training.seed`).
    pub seed: u64,
    /// Training settings.
    pub training: TrainingConfig,
    /// Worker threads for simulation and graphs (0: all cores).
    pub jobs: usize,
}

impl ReproduceConfig {
    /// The quick run: generated loops (no dataset needed), one training and one test
    /// sequence, every 10th frame of the HDL-64E, a short training.
    pub fn quick(out: impl Into<PathBuf>) -> ReproduceConfig {
        ReproduceConfig {
            out: out.into(),
            train_sequences: vec!["00".into()],
            test_sequences: vec!["08".into()],
            trajectory: TrajectorySource::Generated,
            stride: 10,
            frames: None,
            lidar: LidarConfig::hdl64(),
            seed: 0,
            training: TrainingConfig::quick(),
            jobs: 0,
        }
    }
}

/// Runs the whole reproduction on backend `B` and writes `report.json` and `report.md` into
/// the work folder. Every stage resumes: scans and graphs already written are kept.
///
/// # Errors
/// The first error of any stage (simulation, graphs, training, evaluation), naming its file.
pub fn reproduce<B: AutodiffBackend>(
    config: &ReproduceConfig,
    device: &B::Device,
    progress: Progress,
) -> anyhow::Result<Report> {
    let mut seconds = BTreeMap::new();
    let dataset = config.out.join("dataset");
    let mut timer = Instant::now();
    let mut lap = |name: &str, seconds: &mut BTreeMap<String, f64>| {
        seconds.insert(name.to_string(), timer.elapsed().as_secs_f64());
        timer = Instant::now();
    };

    let mut sequences = BTreeMap::new();
    for name in config.train_sequences.iter().chain(&config.test_sequences) {
        let prepared = prepare_sequence(config, &dataset, name, progress)?;
        sequences.insert(name.clone(), prepared);
    }
    lap("simulate + graphs + pairs", &mut seconds);

    let model_config = ModelConfig::paper();
    let trained = train_on_sequences::<B>(config, &model_config, &sequences, device, progress)?;
    lap("training", &mut seconds);

    let model = trained.trained.model.valid();
    let inference_device = device.clone();
    let scorer = NetworkScorer {
        model: &model,
        config: &model_config,
        seed: config.seed,
        device: &inference_device,
    };
    let mut results = Vec::new();
    for name in &config.test_sequences {
        let s = &sequences[name];
        let source = format!("sequence {name}");
        let scores = scorer.score(&s.graphs, &source, &s.pairs.pairs, &|done, total| {
            progress(&format!("encode {name}"), done, total)
        })?;
        let scored = ScoredPair::zip(&source, &s.pairs.pairs, &scores)?;
        let nodes: usize = s.graphs.values().map(SemanticGraph::len).sum();
        results.push(SequenceResult {
            sequence: name.clone(),
            scans: s.graphs.len(),
            mean_nodes: nodes as f64 / s.graphs.len().max(1) as f64,
            ours: Evaluation::new(&source, &scored)?,
        });
    }
    lap("evaluation", &mut seconds);

    let report = Report {
        sequences: results,
        training_pairs: trained.pairs,
        final_loss: trained.trained.final_loss(),
        parameters: checkpoint::parameter_count(&model),
        seconds,
    };
    report.write(&config.out)?;
    Ok(report)
}
