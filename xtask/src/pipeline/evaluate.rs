//! Evaluating a detector on a pair list: the pairs are labelled from poses (3 m / 20 m),
//! scored by a network on graphs or by Scan Context / ISC on scans, and measured beside the
//! chance level of the pair set. Outputs: `scores.csv` and `metrics.json`.

use super::Progress;
use super::network::{NetworkScorer, load_model};
use anyhow::{Context, bail};
use rayon::prelude::*;
use semeval::{
    DescribeOptions, Evaluation, ScoredPair, check_classes, check_pair_frames,
    describe_pair_frames, pair_frames, score_descriptor_pairs, write_scores,
};
use semgat::{CpuBackend, ModelKind};
use semgraph::SemanticGraph;
use semgraph::dataset::SequenceDir;
use semgraph::graph_file::read_graph;
use semgraph::math::Iso3;
use semgraph::pairs::{PairSet, PairThresholds, label_pairs, read_pair_list};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What scores the pairs.
#[derive(Clone, Debug, PartialEq)]
pub enum Detector {
    /// A network checkpoint on the sequence's graphs.
    Network {
        /// The project's record (`stem.mpk`) or a released `.pth`.
        checkpoint: PathBuf,
        /// The published architecture of a `.pth` (`None`: tried as each).
        kind: Option<ModelKind>,
        /// The sequence's graph folder, `NNNNNN.json` a frame.
        graphs: PathBuf,
        /// Seed of the node sampling of graphs larger than the model's input.
        seed: u64,
    },
    /// Scan Context or Intensity Scan Context on the sequence's scans.
    Descriptor {
        /// The descriptor, and any perturbation of the scans.
        options: DescribeOptions,
        /// The sequence holding `velodyne/`.
        sequence: SequenceDir,
    },
}

/// One evaluation: a pair list, a detector, and where the poses that label the pairs are.
#[derive(Clone, Debug, PartialEq)]
pub struct EvaluationJob {
    /// Method name written to the metrics (e.g. `slc`, `sc`).
    pub name: String,
    /// The pair list (`i j` a line; extra columns, as in a list written by `xtask pairs`,
    /// are ignored).
    pub pairs: PathBuf,
    /// What scores the pairs.
    pub detector: Detector,
    /// The sequence whose `poses.txt` labels the pairs; `None`: the scored sequence's own
    /// (for a network: the poses stored in its graph files).
    pub poses: Option<SequenceDir>,
}

/// The content of `metrics.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// The method.
    pub method: String,
    /// The pair list.
    pub pairs: PathBuf,
    /// Listed pairs left out as ambiguous (between 3 m and 20 m).
    pub ambiguous: usize,
    /// The metrics and the chance level.
    #[serde(flatten)]
    pub evaluation: Evaluation,
}

/// Scored pairs and their metrics.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluated {
    /// Every labelled pair with its score, in list order.
    pub scored: Vec<ScoredPair>,
    /// What goes to `metrics.json`.
    pub metrics: Metrics,
}

/// Runs an evaluation; writes nothing.
///
/// # Errors
/// A pair naming a frame without a graph, scan or pose ([`semeval::Error::MissingFrame`] or
/// the pose error, naming the list and the frame); an empty or one-class pair set; a
/// checkpoint that does not hold the model asked for; any reader's error naming its file.
pub fn evaluate_pairs(job: &EvaluationJob, progress: Progress) -> anyhow::Result<Evaluated> {
    let source = job.pairs.display().to_string();
    let list = read_pair_list(&job.pairs)?;
    let scores_and_set = match &job.detector {
        Detector::Network {
            checkpoint,
            kind,
            graphs,
            seed,
        } => {
            let device = Default::default();
            let (model, config) = load_model::<CpuBackend>(checkpoint, *kind, &device)?;
            let graphs = read_pair_graphs(&source, &list, graphs, progress)?;
            let set = match &job.poses {
                Some(sequence) => label(&source, &list, &sequence.camera_poses()?)?,
                None => label(&source, &list, &graph_poses(&graphs)?)?,
            };
            let scorer = NetworkScorer {
                model: &model,
                config: &config,
                seed: *seed,
                device: &device,
            };
            let scores = scorer.score(&graphs, &source, &set.pairs, &|done, total| {
                progress("encode", done, total)
            })?;
            (scores, set)
        }
        Detector::Descriptor { options, sequence } => {
            let poses = job.poses.as_ref().unwrap_or(sequence).camera_poses()?;
            let set = label(&source, &list, &poses)?;
            let descriptors =
                describe_pair_frames(sequence, &source, &set.pairs, options, &|done, total| {
                    progress("describe", done, total)
                })?;
            (
                score_descriptor_pairs(&source, &descriptors, &set.pairs)?,
                set,
            )
        }
    };
    let (scores, set) = scores_and_set;
    let scored = ScoredPair::zip(&source, &set.pairs, &scores)?;
    Ok(Evaluated {
        metrics: Metrics {
            method: job.name.clone(),
            pairs: job.pairs.clone(),
            ambiguous: set.ambiguous,
            evaluation: Evaluation::new(&source, &scored)?,
        },
        scored,
    })
}

/// Labels the listed pairs under `poses` and checks that both classes are there.
fn label(source: &str, list: &[(usize, usize)], poses: &[Iso3]) -> anyhow::Result<PairSet> {
    let set = label_pairs(source, list, poses, PairThresholds::default())?;
    check_classes(source, set.positives(), set.negatives())?;
    Ok(set)
}

/// Reads the graph of every listed frame from `dir/NNNNNN.json`, in parallel.
fn read_pair_graphs(
    source: &str,
    list: &[(usize, usize)],
    dir: &Path,
    progress: Progress,
) -> anyhow::Result<BTreeMap<usize, SemanticGraph>> {
    let path = |frame: usize| dir.join(format!("{frame:06}.json"));
    check_pair_frames(source, list, |frame| {
        let p = path(frame);
        (!p.is_file()).then(|| format!("{} does not exist", p.display()))
    })?;
    let frames = pair_frames(list);
    let done = std::sync::atomic::AtomicUsize::new(0);
    frames
        .par_iter()
        .map(|&frame| {
            let graph = read_graph(&path(frame))?;
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress("read graphs", n, frames.len());
            Ok((frame, graph))
        })
        .collect()
}

/// The camera-frame poses stored in the graphs, indexed by frame. Frames without a graph
/// get the identity: [`label_pairs`] reads only the listed frames, which all have one.
fn graph_poses(graphs: &BTreeMap<usize, SemanticGraph>) -> anyhow::Result<Vec<Iso3>> {
    let len = graphs.keys().next_back().map_or(0, |f| f + 1);
    let mut poses = vec![Iso3::identity(); len];
    for (&frame, graph) in graphs {
        let Some(pose) = graph.pose else {
            bail!(
                "the graph of frame {frame} has no pose: give --dataset and --sequence to label \
                 the pairs from poses.txt"
            );
        };
        poses[frame] = pose;
    }
    Ok(poses)
}

/// Writes `OUT/scores.csv` (`frame_i,frame_j,label,score`) and `OUT/metrics.json`, each
/// atomically.
///
/// # Errors
/// Serialisation or I/O errors naming the file.
pub fn write_evaluation(out: &Path, evaluated: &Evaluated) -> anyhow::Result<()> {
    let json =
        serde_json::to_string_pretty(&evaluated.metrics).context("serialising the metrics")?;
    write_scores(&out.join("scores.csv"), &evaluated.scored)?;
    semgraph::write_atomic(&out.join("metrics.json"), json.as_bytes())?;
    Ok(())
}
