//! Evaluating a detector on one sequence, under one of two protocols: a pair list labelled
//! from poses (3 m / 20 m; SG_PR's lists or SSC's), or the retrieval protocol (every scan
//! queries the scans stored at least 50 frames before it). Detectors: a network on graphs,
//! or Scan Context / ISC / Semantic Scan Context on scans; each measured beside the chance
//! level. Outputs: `scores.csv` or `retrieval.csv`, and `metrics.json`.

use super::Progress;
use super::network::{NetworkScorer, load_model};
use super::scores::CachedDetector;
use super::vsg_scores::VsgCache;
use anyhow::{Context, bail};
use rayon::prelude::*;
use semeval::retrieval::{RetrievalEvaluation, RetrievalProtocol, Retrieved, write_retrieved};
use semeval::{
    DescribeOptions, Evaluation, ScoredPair, check_classes, check_pair_frames, describe_frames,
    describe_pair_frames, pair_frames, retrieve_descriptors, score_descriptor_pairs, write_scores,
};
use semgat::FusedBackend;
use semgat::vsg::VsgConfig;
use semgat::{BackendJob, Device, ModelKind};
use semgraph::SemanticGraph;
use semgraph::dataset::SequenceDir;
use semgraph::graph_file::read_graph;
use semgraph::math::Iso3;
use semgraph::pairs::{PairSet, PairThresholds, label_pairs, read_pair_list};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The radius of the second retrieval figures (SSC's recall plots use 5 m).
pub const LOOSE_RADIUS_M: f64 = 5.0;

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
    /// VSG, the true-loop detector, on the sequence's graphs with the network of a record.
    Vsg {
        /// The project's record of VSG's network (`stem.mpk`).
        checkpoint: PathBuf,
        /// The sequence's graph folder, `NNNNNN.json` a frame.
        graphs: PathBuf,
        /// Seed of the node sampling of graphs larger than the network's input.
        seed: u64,
        /// The detector's settings.
        config: VsgConfig,
    },
    /// Scan Context, ISC or Semantic Scan Context on the sequence's scans.
    Descriptor {
        /// The descriptor, and any perturbation of the scans.
        options: DescribeOptions,
        /// The sequence holding `velodyne/` (and the labels SSC reads).
        sequence: SequenceDir,
    },
}

/// What an evaluation measures.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// A pair list (`i j` a line; extra columns, as in a list written by `xtask pairs`,
    /// are ignored), labelled from the poses.
    Pairs(PathBuf),
    /// A retrieval run over every frame the detector has (every graph, or every scan).
    Retrieval(RetrievalProtocol),
}

/// One evaluation: what is measured, by which detector, and where the poses are.
#[derive(Clone, Debug, PartialEq)]
pub struct EvaluationJob {
    /// Method name written to the metrics (e.g. `slc`, `sc`).
    pub name: String,
    /// The pair list or the retrieval run.
    pub target: Target,
    /// What scores.
    pub detector: Detector,
    /// The sequence whose `poses.txt` labels the pairs; `None`: the scored sequence's own
    /// (for a network: the poses stored in its graph files).
    pub poses: Option<SequenceDir>,
    /// Where a network runs.
    pub device: Device,
}

/// The content of `metrics.json` for a pair list.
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

/// The content of `metrics.json` for a retrieval run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RetrievalMetrics {
    /// The method.
    pub method: String,
    /// The metrics with true detections within the protocol's radius (3 m).
    pub evaluation: RetrievalEvaluation,
    /// The same candidates with revisits and true detections within 5 m.
    pub loose: RetrievalEvaluation,
}

/// What an evaluation produced.
#[derive(Clone, Debug, PartialEq)]
pub enum Evaluated {
    /// A pair list's scores and metrics.
    Pairs {
        /// Every labelled pair with its score, in list order.
        scored: Vec<ScoredPair>,
        /// What goes to `metrics.json`.
        metrics: Metrics,
    },
    /// A retrieval run's candidates and metrics.
    Retrieval {
        /// Each query's best candidates, in query order.
        retrieved: Vec<Retrieved>,
        /// What goes to `metrics.json`.
        metrics: RetrievalMetrics,
    },
}

/// Runs an evaluation; writes nothing.
///
/// # Errors
/// A pair naming a frame without a graph, scan or pose ([`semeval::Error::MissingFrame`] or
/// the pose error, naming the list and the frame); an empty or one-class pair set, or a
/// retrieval run without a revisit query; a checkpoint that does not hold the model asked
/// for; any reader's error naming its file.
pub fn evaluate(job: &EvaluationJob, progress: Progress) -> anyhow::Result<Evaluated> {
    match &job.target {
        Target::Pairs(list) => evaluate_pairs(job, list, progress),
        Target::Retrieval(protocol) => evaluate_retrieval(job, protocol, progress),
    }
}

/// [`evaluate`] on a pair list.
fn evaluate_pairs(
    job: &EvaluationJob,
    list_path: &Path,
    progress: Progress,
) -> anyhow::Result<Evaluated> {
    let source = list_path.display().to_string();
    let list = read_pair_list(list_path)?;
    let (scores, set) = match &job.detector {
        Detector::Network {
            checkpoint,
            kind,
            graphs,
            seed,
        } => {
            let read = || -> anyhow::Result<(Graphs, PairSet)> {
                let graphs = read_frame_graphs(&source, &list, graphs, progress)?;
                let set = label(&source, &list, &job_poses(job, &graphs)?)?;
                Ok((graphs, set))
            };
            let work = ScorePairs {
                read: &read,
                source: &source,
                progress: &|done, total| progress("encode", done, total),
            };
            with_scorer(checkpoint, *kind, *seed, job.device, work)?
        }
        Detector::Vsg {
            checkpoint,
            graphs,
            seed,
            config,
        } => {
            let read = || -> anyhow::Result<(Graphs, Vec<usize>, PairSet)> {
                let graphs = read_frame_graphs(&source, &list, graphs, progress)?;
                let set = label(&source, &list, &job_poses(job, &graphs)?)?;
                Ok((graphs, pair_frames(&set.pairs), set))
            };
            let work = IndexVsg {
                config: config.clone(),
                read: &read,
                progress: &|done, total| progress("encode", done, total),
            };
            let (cache, set) = with_scorer(checkpoint, None, *seed, job.device, work)?;
            (cache.score_pairs(&source, &set.pairs)?, set)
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
    let scored = ScoredPair::zip(&source, &set.pairs, &scores)?;
    Ok(Evaluated::Pairs {
        metrics: Metrics {
            method: job.name.clone(),
            pairs: list_path.to_path_buf(),
            ambiguous: set.ambiguous,
            evaluation: Evaluation::new(&source, &scored)?,
        },
        scored,
    })
}

/// [`evaluate`] as a retrieval run.
fn evaluate_retrieval(
    job: &EvaluationJob,
    protocol: &RetrievalProtocol,
    progress: Progress,
) -> anyhow::Result<Evaluated> {
    let (source, frames, poses, retrieved) = match &job.detector {
        Detector::Network {
            checkpoint,
            kind,
            graphs: dir,
            seed,
        } => {
            let read = || sequence_graphs(job, dir, progress);
            let work = RetrieveByNetwork {
                read: &read,
                protocol,
                progress: &|done, total| progress("encode", done, total),
            };
            let (sequence, retrieved) = with_scorer(checkpoint, *kind, *seed, job.device, work)?;
            (sequence.source, sequence.frames, sequence.poses, retrieved)
        }
        Detector::Vsg {
            checkpoint,
            graphs: dir,
            seed,
            config,
        } => {
            let read = || -> anyhow::Result<(Graphs, Vec<usize>, SequenceGraphs)> {
                let mut sequence = sequence_graphs(job, dir, progress)?;
                let graphs = std::mem::take(&mut sequence.graphs);
                Ok((graphs, sequence.frames.clone(), sequence))
            };
            let work = IndexVsg {
                config: config.clone(),
                read: &read,
                progress: &|done, total| progress("encode", done, total),
            };
            let (cache, sequence) = with_scorer(checkpoint, None, *seed, job.device, work)?;
            let retrieved = cache.retrieve(&sequence.source, protocol)?;
            (sequence.source, sequence.frames, sequence.poses, retrieved)
        }
        Detector::Descriptor { options, sequence } => {
            let source = sequence.root.display().to_string();
            let poses = job.poses.as_ref().unwrap_or(sequence).camera_poses()?;
            let frames = sequence.frames()?;
            let descriptors =
                describe_frames(sequence, &source, &frames, options, &|done, total| {
                    progress("describe", done, total)
                })?;
            let retrieved = retrieve_descriptors(&source, &descriptors, protocol)?;
            (source, frames, poses, retrieved)
        }
    };
    let measure =
        |p: &RetrievalProtocol| RetrievalEvaluation::new(&source, &retrieved, &frames, &poses, p);
    let metrics = RetrievalMetrics {
        method: job.name.clone(),
        evaluation: measure(protocol)?,
        loose: measure(&protocol.with_radius(LOOSE_RADIUS_M))?,
    };
    Ok(Evaluated::Retrieval { retrieved, metrics })
}

/// What [`with_scorer`] does with a network, written once for any backend.
trait ScorerWork {
    /// What the work returns.
    type Output;
    /// Does the work with `scorer`.
    fn run<B: FusedBackend>(self, scorer: &NetworkScorer<'_, B>) -> anyhow::Result<Self::Output>;
}

/// Loads the model of `checkpoint` (checked to be `kind` when given) on `device` and hands
/// `work` its scorer.
fn with_scorer<W: ScorerWork>(
    checkpoint: &Path,
    kind: Option<ModelKind>,
    seed: u64,
    device: Device,
    work: W,
) -> anyhow::Result<W::Output> {
    struct Job<'a, W> {
        checkpoint: &'a Path,
        kind: Option<ModelKind>,
        seed: u64,
        work: W,
    }
    impl<W: ScorerWork> BackendJob for Job<'_, W> {
        type Output = anyhow::Result<W::Output>;
        fn run<B: FusedBackend>(self, device: &B::Device) -> Self::Output {
            let (model, config) = load_model::<B>(self.checkpoint, self.kind, device)?;
            self.work.run(&NetworkScorer {
                model: &model,
                config: &config,
                seed: self.seed,
                device,
            })
        }
    }
    let job = Job {
        checkpoint,
        kind,
        seed,
        work,
    };
    device.run(job).context("--device")?
}

/// Graphs by frame.
type Graphs = BTreeMap<usize, SemanticGraph>;

/// A pair list's scores: the graphs and labelled pairs read (once the model has loaded),
/// each graph encoded once, the pairs compared from the cache.
struct ScorePairs<'a> {
    read: &'a dyn Fn() -> anyhow::Result<(Graphs, PairSet)>,
    source: &'a str,
    progress: &'a dyn Fn(usize, usize),
}

impl ScorerWork for ScorePairs<'_> {
    type Output = (Vec<f64>, PairSet);
    fn run<B: FusedBackend>(self, scorer: &NetworkScorer<'_, B>) -> anyhow::Result<Self::Output> {
        let (graphs, set) = (self.read)()?;
        let scores = scorer.score(&graphs, self.source, &set.pairs, self.progress)?;
        Ok((scores, set))
    }
}

/// A retrieval run of the network alone: the sequence's graphs read, every frame encoded,
/// then compared from the cache.
struct RetrieveByNetwork<'a> {
    read: &'a dyn Fn() -> anyhow::Result<SequenceGraphs>,
    protocol: &'a RetrievalProtocol,
    progress: &'a dyn Fn(usize, usize),
}

impl ScorerWork for RetrieveByNetwork<'_> {
    type Output = (SequenceGraphs, Vec<Retrieved>);
    fn run<B: FusedBackend>(self, scorer: &NetworkScorer<'_, B>) -> anyhow::Result<Self::Output> {
        let sequence = (self.read)()?;
        let vectors = scorer.encode_frames(&sequence.graphs, &sequence.frames, self.progress)?;
        let retrieved = scorer.retrieve_cached(&vectors, &sequence.source, self.protocol)?;
        Ok((sequence, retrieved))
    }
}

/// VSG's index of the frames `read` gives, with the network's graph vectors; the rest of
/// what it read comes back beside the index.
struct IndexVsg<'a, T> {
    config: VsgConfig,
    read: &'a dyn Fn() -> anyhow::Result<(Graphs, Vec<usize>, T)>,
    progress: &'a dyn Fn(usize, usize),
}

impl<T> ScorerWork for IndexVsg<'_, T> {
    type Output = (VsgCache, T);
    fn run<B: FusedBackend>(self, scorer: &NetworkScorer<'_, B>) -> anyhow::Result<Self::Output> {
        let (graphs, frames, rest) = (self.read)()?;
        let cache = VsgCache::new(scorer, self.config, &graphs, &frames, self.progress)?;
        Ok((cache, rest))
    }
}

/// Every graph of a sequence folder, with what a retrieval run needs beside them.
struct SequenceGraphs {
    /// The folder, for messages.
    source: String,
    /// Its frames, ascending.
    frames: Vec<usize>,
    /// The graph of each frame.
    graphs: BTreeMap<usize, SemanticGraph>,
    /// The poses that label them.
    poses: Vec<Iso3>,
}

/// Reads every graph of the sequence folder `dir` (see [`SequenceGraphs`]).
fn sequence_graphs(
    job: &EvaluationJob,
    dir: &Path,
    progress: Progress,
) -> anyhow::Result<SequenceGraphs> {
    let source = dir.display().to_string();
    let frames = semgraph::batch::graph_frames(dir)
        .with_context(|| format!("listing the graphs of {source}"))?;
    let own: Vec<(usize, usize)> = frames.iter().map(|&f| (f, f)).collect();
    let graphs = read_frame_graphs(&source, &own, dir, progress)?;
    let poses = job_poses(job, &graphs)?;
    Ok(SequenceGraphs {
        source,
        frames,
        graphs,
        poses,
    })
}

/// The poses that label the pairs: the job's sequence, else those stored in the graphs.
fn job_poses(
    job: &EvaluationJob,
    graphs: &BTreeMap<usize, SemanticGraph>,
) -> anyhow::Result<Vec<Iso3>> {
    match &job.poses {
        Some(sequence) => Ok(sequence.camera_poses()?),
        None => graph_poses(graphs),
    }
}

/// Labels the listed pairs under `poses` and checks that both classes are there.
fn label(source: &str, list: &[(usize, usize)], poses: &[Iso3]) -> anyhow::Result<PairSet> {
    let set = label_pairs(source, list, poses, PairThresholds::default())?;
    check_classes(source, set.positives(), set.negatives())?;
    Ok(set)
}

/// Reads the graph of every listed frame from `dir/NNNNNN.json`, in parallel.
fn read_frame_graphs(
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

/// Writes `OUT/scores.csv` (`frame_i,frame_j,label,score`) or `OUT/retrieval.csv`
/// (`query,rank,candidate,score`), and `OUT/metrics.json`, each atomically.
///
/// # Errors
/// Serialisation or I/O errors naming the file.
pub fn write_evaluation(out: &Path, evaluated: &Evaluated) -> anyhow::Result<()> {
    let json = match evaluated {
        Evaluated::Pairs { scored, metrics } => {
            write_scores(&out.join("scores.csv"), scored)?;
            serde_json::to_string_pretty(metrics)
        }
        Evaluated::Retrieval { retrieved, metrics } => {
            write_retrieved(&out.join("retrieval.csv"), retrieved)?;
            serde_json::to_string_pretty(metrics)
        }
    }
    .context("serialising the metrics")?;
    semgraph::write_atomic(&out.join("metrics.json"), json.as_bytes())?;
    Ok(())
}
