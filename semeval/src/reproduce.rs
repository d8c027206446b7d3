//! Reproduction runs: simulate sequences, build their graphs and pairs, train the paper's
//! model on some sequences and evaluate it on others with the paper's protocol, and write the
//! measured table.

use crate::protocol::{PairEvaluation, encode_pair_frames, score_cached_pairs};
use crate::{Error, Result};
use burn::module::AutodiffModule;
use burn::tensor::backend::AutodiffBackend;
use semgat::training::{
    GraphPair, GraphPairs, Progress as TrainingProgress, Run, TrainingConfig, train,
};
use semgat::{ModelConfig, checkpoint};
use semgraph::batch::{build_sequence_graphs, graph_path};
use semgraph::dataset::SequenceDir;
use semgraph::graph_file::read_graph;
use semgraph::pairs::{PairGeneration, PairSet, generate_pairs, write_labelled_pairs};
use semgraph::{GraphConfig, SemanticGraph, write_atomic};
use semsim::{LidarConfig, SequenceOptions, Trajectory, TrajectorySource, simulate_sequence};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Frames (at 10 Hz) two scans must be apart to form a pair: revisits, not neighbours.
const REVISIT_GAP_FRAMES: usize = 100;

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

/// Measured results of one test sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SequenceResult {
    /// The sequence.
    pub sequence: String,
    /// Scans (graphs) evaluated.
    pub scans: usize,
    /// Mean nodes per graph.
    pub mean_nodes: f64,
    /// The paper's model, trained here.
    pub ours: PairEvaluation,
}

/// The report of a reproduction run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// One entry per test sequence.
    pub sequences: Vec<SequenceResult>,
    /// Training pairs used.
    pub training_pairs: usize,
    /// Final training loss (mean binary cross-entropy of the last epoch).
    pub final_loss: f64,
    /// Parameters of the trained model.
    pub parameters: usize,
    /// Wall-clock seconds per stage.
    pub seconds: BTreeMap<String, f64>,
}

impl Report {
    /// The report as a Markdown table.
    pub fn to_markdown(&self) -> String {
        let mut md = String::from(
            "| sequence | scans | mean nodes | positives | negatives | max F1 | AP |\n",
        );
        md.push_str("| --- | --- | --- | --- | --- | --- | --- |\n");
        for s in &self.sequences {
            md.push_str(&format!(
                "| {} | {} | {:.1} | {} | {} | {:.3} | {:.3} |\n",
                s.sequence,
                s.scans,
                s.mean_nodes,
                s.ours.positives,
                s.ours.negatives,
                s.ours.max_f1,
                s.ours.average_precision
            ));
        }
        md.push_str(&format!(
            "\nTrained on {} pairs, final loss {:.4}, {} parameters.\n",
            self.training_pairs, self.final_loss, self.parameters
        ));
        md
    }
}

/// A stage of the run, for progress reports: `(stage, done, total)`.
pub type Progress<'a> = &'a (dyn Fn(&str, usize, usize) + Sync);

/// Runs the whole reproduction on backend `B` and writes `report.json` and `report.md` into
/// the work folder. Every stage resumes: scans and graphs already written are kept.
///
/// # Errors
/// The first error of any stage (simulation, graphs, training, evaluation), naming its file.
pub fn reproduce<B: AutodiffBackend>(
    config: &ReproduceConfig,
    device: &B::Device,
    progress: Progress,
) -> Result<Report> {
    let mut seconds = BTreeMap::new();
    let dataset = config.out.join("dataset");
    let mut timer = Instant::now();
    let mut lap = |name: &str, seconds: &mut BTreeMap<String, f64>| {
        seconds.insert(name.to_string(), timer.elapsed().as_secs_f64());
        timer = Instant::now();
    };

    let all: Vec<&String> = config
        .train_sequences
        .iter()
        .chain(&config.test_sequences)
        .collect();
    let mut sequences = BTreeMap::new();
    for &name in &all {
        sequences.insert(
            name.clone(),
            prepare_sequence(config, &dataset, name, progress)?,
        );
    }
    lap("simulate + graphs + pairs", &mut seconds);

    let model_config = ModelConfig::paper();
    let mut training_pairs = GraphPairs::new();
    for name in &config.train_sequences {
        let s = &sequences[name];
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
    let run = Run::new(&model_config, &training, &training_pairs);
    let trained = train::<B>(&run, device, &mut |p| {
        if let TrainingProgress::Epoch { report, .. } = p {
            progress("training", report.epoch, config.training.epochs);
        }
    })?;
    checkpoint::save(
        &trained.model,
        &model_config,
        &config.out.join("model").join("paper"),
    )?;
    lap("training", &mut seconds);

    let model = trained.model.valid();
    let inference_device = device.clone();
    let mut results = Vec::new();
    for name in &config.test_sequences {
        let s = &sequences[name];
        let vectors = encode_pair_frames(
            &model.encoder,
            &model_config.encoder,
            &s.graphs,
            &s.pairs.pairs,
            config.seed,
            &inference_device,
        )?;
        let scores = score_cached_pairs(
            &model.comparator,
            &vectors,
            &s.pairs.pairs,
            &inference_device,
        )?;
        let nodes: usize = s.graphs.values().map(SemanticGraph::len).sum();
        results.push(SequenceResult {
            sequence: name.clone(),
            scans: s.graphs.len(),
            mean_nodes: nodes as f64 / s.graphs.len().max(1) as f64,
            ours: PairEvaluation::new(&s.pairs.pairs, &scores),
        });
    }
    lap("evaluation", &mut seconds);

    let report = Report {
        sequences: results,
        training_pairs: training_pairs.len(),
        final_loss: trained.final_loss(),
        parameters: checkpoint::parameter_count(&model),
        seconds,
    };
    let json = serde_json::to_string_pretty(&report).unwrap_or_default();
    write_atomic(&config.out.join("report.json"), json.as_bytes())?;
    write_atomic(
        &config.out.join("report.md"),
        report.to_markdown().as_bytes(),
    )?;
    Ok(report)
}

/// A sequence ready for the protocol: its graphs by frame and its labelled pairs.
struct PreparedSequence {
    graphs: BTreeMap<usize, SemanticGraph>,
    pairs: PairSet,
}

/// Simulates a sequence, builds its graphs and generates its pairs (over the simulated
/// frames only).
fn prepare_sequence(
    config: &ReproduceConfig,
    dataset: &Path,
    name: &str,
    progress: Progress,
) -> Result<PreparedSequence> {
    let trajectory = Trajectory::load(&config.trajectory, name)?;
    let mut options = SequenceOptions::new(dataset, name);
    options.stride = config.stride;
    options.frames = config.frames.clone();
    options.lidar = config.lidar.clone();
    options.world.seed = config.seed;
    options.jobs = config.jobs;
    let frames = options.frame_list(trajectory.len());
    let done = std::sync::atomic::AtomicUsize::new(0);
    let tick = |stage: &str| {
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        progress(&format!("{stage} {name}"), n, frames.len());
    };
    simulate_sequence(&trajectory, &options, &|_| tick("simulate"))?;
    done.store(0, std::sync::atomic::Ordering::Relaxed);

    let dir = SequenceDir::new(dataset, name);
    let graph_dir = config.out.join("graphs");
    build_sequence_graphs(
        &dir,
        name,
        &graph_dir,
        &GraphConfig::default(),
        config.jobs,
        &|_| tick("graphs"),
    )?;
    let mut graphs = BTreeMap::new();
    for &frame in &frames {
        graphs.insert(frame, read_graph(&graph_path(&graph_dir, name, frame))?);
    }

    let poses: Vec<_> = frames.iter().map(|&f| trajectory.camera_poses[f]).collect();
    // Only true revisits count: frames less than 10 s (100 frames) apart are left out.
    let min_frame_gap = REVISIT_GAP_FRAMES.div_ceil(config.stride.max(1));
    let generation = PairGeneration {
        seed: config.seed,
        min_frame_gap,
        ..PairGeneration::default()
    };
    let mut pairs = generate_pairs(&poses, &generation);
    for p in &mut pairs.pairs {
        (p.i, p.j) = (frames[p.i], frames[p.j]);
    }
    let counts = pairs.counts(generation.thresholds, Some(config.seed));
    write_labelled_pairs(
        &config.out.join("pairs").join(format!("{name}.txt")),
        &pairs,
        &counts,
    )?;
    if pairs.positives() == 0 || pairs.negatives() == 0 {
        return Err(Error::Graph(semgraph::Error::Invalid {
            context: format!("sequence {name}"),
            reason: format!(
                "{} positives and {} negatives: too few frames",
                pairs.positives(),
                pairs.negatives()
            ),
        }));
    }
    Ok(PreparedSequence { graphs, pairs })
}
