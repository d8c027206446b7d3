//! `cargo xtask evaluate`: score one sequence with a network checkpoint (on graphs) or with
//! Scan Context / ISC / Semantic Scan Context (on scans), under a pair list or the retrieval
//! protocol, and write the scores and `metrics.json`.

use crate::device_arg::DeviceArg;
use crate::model_arg::ModelArg;
use crate::progress::StageBars;
use anyhow::{Context, bail};
use semeval::retrieval::RetrievalProtocol;
use semeval::{DescribeOptions, DescriptorConfig, ScanContextConfig};
use semgat::vsg::VsgConfig;
use semgraph::dataset::SequenceDir;
use std::path::PathBuf;
use xtask::pipeline::{Detector, Evaluated, EvaluationJob, Target, evaluate, write_evaluation};

/// What scores the pairs.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Method {
    /// A network checkpoint (`--checkpoint`) on the graphs (`--graphs`).
    Network,
    /// Scan Context (max height per bin) on the scans (`--dataset`, `--sequence`).
    Sc,
    /// Intensity Scan Context (max remission per bin) on the scans.
    Isc,
    /// Semantic Scan Context on the scans and their labels (`--labels`).
    Ssc,
    /// VSG, the true-loop detector, on the graphs (`--graphs`) with the network of a record
    /// (`--checkpoint`, e.g. a run's `models/vsg-network/model.mpk`).
    Vsg,
}

/// What is measured.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Protocol {
    /// The pairs of `--pairs` (a published list, or one of `xtask pairs`, e.g. SSC's).
    Pairs,
    /// Every frame queries the frames stored at least `--min-frame-gap` before it; its
    /// best candidate is a true detection within 3 m (also reported at 5 m).
    Retrieval,
}

/// Flags of `cargo xtask evaluate`.
#[derive(clap::Args)]
pub struct Args {
    /// Pair list, `i j` a line (a published list, or one written by `xtask pairs`); each
    /// pair is labelled from the poses: revisit within 3 m, non-revisit beyond 20 m.
    #[arg(long, required_if_eq("protocol", "pairs"))]
    pairs: Option<PathBuf>,
    /// Output folder: `scores.csv` (`frame_i,frame_j,label,score`) or `retrieval.csv`
    /// (`query,rank,candidate,score`), and `metrics.json`.
    #[arg(long)]
    out: PathBuf,
    /// What scores the pairs.
    #[arg(long, value_enum, default_value = "network")]
    method: Method,
    /// What is measured: the pair list, or a retrieval run over every frame there is a
    /// graph (network) or a scan (descriptors) of.
    #[arg(long, value_enum, default_value = "pairs")]
    protocol: Protocol,
    /// The retrieval protocol's gap: frame `i` searches the frames at most `i - gap`.
    #[arg(long, default_value_t = 50)]
    min_frame_gap: usize,
    /// The retrieval protocol's candidates kept per query (recall@k up to this k).
    #[arg(long, default_value_t = 5)]
    top_k: usize,
    /// The sequence's graph folder, `NNNNNN.json` a frame (e.g. `data/graphs/08` as written
    /// by `xtask graphs --out data/graphs`).
    #[arg(long)]
    graphs: Option<PathBuf>,
    /// The project's own record (`model.mpk`, with its `model.json`) or a released `.pth`.
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// The published model a `.pth` holds (default: tried as slc, then sgpr); with a
    /// record, checks that the record holds that model.
    #[arg(long, value_enum)]
    model: Option<ModelArg>,
    /// Dataset root (the folder holding `sequences/`): the scans for `sc` / `isc` / `ssc`,
    /// the `poses.txt` that labels the pairs (a network uses the graphs' own poses without
    /// it), and for `vsg` the `calib.txt` whose camera the distances are measured at.
    #[arg(long)]
    dataset: Option<PathBuf>,
    /// Sequence of `--dataset`, e.g. `08`.
    #[arg(long)]
    sequence: Option<String>,
    /// The label folder `ssc` reads beside `velodyne/` (`predictions` for a segmentation
    /// network's labels: SSC-RN).
    #[arg(long, default_value = "labels")]
    labels: String,
    /// Seed of the node sampling of graphs larger than the model's input.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads for the descriptors (0: all cores).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Where a network (`--checkpoint`) runs.
    #[command(flatten)]
    device: DeviceArg,
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let sequence = match (&args.dataset, &args.sequence) {
        (Some(dataset), Some(sequence)) => {
            Some(SequenceDir::new(dataset, sequence).with_labels_dir(&args.labels))
        }
        (None, None) => None,
        _ => bail!("--dataset and --sequence go together"),
    };
    let (name, detector) = match args.method {
        Method::Network => {
            let (Some(checkpoint), Some(graphs)) = (args.checkpoint, args.graphs) else {
                bail!("--method network needs --checkpoint and --graphs");
            };
            let name = match args.model {
                Some(ModelArg::Slc) => "slc".to_string(),
                Some(ModelArg::Sgpr) => "sgpr".to_string(),
                None => checkpoint
                    .file_stem()
                    .map_or("network".into(), |s| s.to_string_lossy().into_owned()),
            };
            let detector = Detector::Network {
                checkpoint,
                kind: args.model.map(ModelArg::kind),
                graphs,
                seed: args.seed,
            };
            (name, detector)
        }
        Method::Vsg => {
            let (Some(checkpoint), Some(graphs)) = (args.checkpoint, args.graphs) else {
                bail!("--method vsg needs --checkpoint and --graphs");
            };
            // The reference point: the camera of --dataset's calibration, else KITTI's.
            let config = match &sequence {
                Some(sequence) => VsgConfig::semantic_kitti()
                    .with_camera(&semgraph::calib::read_calib(&sequence.calib())?),
                None => VsgConfig::semantic_kitti(),
            };
            let detector = Detector::Vsg {
                checkpoint,
                graphs,
                seed: args.seed,
                config,
            };
            ("vsg".to_string(), detector)
        }
        Method::Sc | Method::Isc | Method::Ssc => {
            let Some(sequence) = sequence.clone() else {
                bail!("--method sc|isc|ssc needs --dataset and --sequence");
            };
            let (name, config) = match args.method {
                Method::Sc => ("sc", ScanContextConfig::scan_context().into()),
                Method::Isc => ("isc", ScanContextConfig::intensity().into()),
                _ => ("ssc", DescriptorConfig::semantic_kitti_ssc()),
            };
            let options = DescribeOptions {
                jobs: args.jobs,
                ..DescribeOptions::new(config)
            };
            let detector = Detector::Descriptor { options, sequence };
            (name.to_string(), detector)
        }
    };
    let target = match (args.protocol, &args.pairs) {
        (Protocol::Pairs, Some(pairs)) => Target::Pairs(pairs.clone()),
        (Protocol::Pairs, None) => bail!("--protocol pairs needs --pairs"),
        (Protocol::Retrieval, _) => Target::Retrieval(RetrievalProtocol {
            min_frame_gap: args.min_frame_gap,
            top_k: args.top_k,
            ..RetrievalProtocol::default()
        }),
    };
    let what = match &target {
        Target::Pairs(pairs) => pairs.display().to_string(),
        Target::Retrieval(_) => "the retrieval run".to_string(),
    };
    let job = EvaluationJob {
        name,
        target,
        detector,
        poses: sequence.map(|s| s.with_labels_dir("labels")),
        device: args.device.checked()?,
    };
    let bars = StageBars::default();
    let evaluated = evaluate(&job, &|s, d, t| bars.update(s, d, t));
    bars.finish();
    let evaluated = evaluated.with_context(|| format!("evaluating {what}"))?;
    semgraph::write_folder_atomic(&args.out, |dir| write_evaluation(dir, &evaluated))?;
    match &evaluated {
        Evaluated::Pairs { metrics: m, .. } => {
            let e = &m.evaluation;
            println!(
                "{}: {} revisits, {} non-revisits ({} ambiguous left out)",
                m.method, e.positives, e.negatives, m.ambiguous
            );
            println!(
                "max F1 {:.3} at threshold {:.4} (precision {:.3}, recall {:.3}), EP {:.3}, AP \
                 {:.3}, ROC AUC {:.3}",
                e.max_f1,
                e.threshold,
                e.precision,
                e.recall,
                e.extended_precision,
                e.average_precision,
                e.roc_auc
            );
            println!(
                "chance (a constant score): max F1 {:.3}, AP {:.3} -> {}",
                e.chance.max_f1,
                e.chance.average_precision,
                args.out.display()
            );
        }
        Evaluated::Retrieval { metrics: m, .. } => {
            for e in [&m.evaluation, &m.loose] {
                println!(
                    "{} within {} m: {} queries, {} revisit queries; max F1 {:.3}, recall at \
                     precision 1 {:.3}, EP {:.3}, recall@1 {:.3}, recall@5 {:.3} (a random \
                     candidate: max F1 {:.3}, recall@1 {:.3})",
                    m.method,
                    e.protocol.radius,
                    e.queries,
                    e.revisit_queries,
                    e.max_f1,
                    e.recall_at_full_precision,
                    e.extended_precision,
                    e.recall_at(1),
                    e.recall_at(5),
                    e.chance.max_f1,
                    e.chance.recall_at_k.first().copied().unwrap_or(0.0),
                );
            }
            println!("-> {}", args.out.display());
        }
    }
    Ok(())
}
