//! `cargo xtask evaluate`: score a pair list with a network checkpoint (on graphs) or with
//! Scan Context / ISC (on scans), and write `scores.csv` and `metrics.json`.

use crate::model_arg::ModelArg;
use crate::progress::StageBars;
use anyhow::{Context, bail};
use semeval::{DescribeOptions, ScanContextConfig};
use semgraph::dataset::SequenceDir;
use std::path::PathBuf;
use xtask::pipeline::{Detector, EvaluationJob, evaluate_pairs, write_evaluation};

/// What scores the pairs.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Method {
    /// A network checkpoint (`--checkpoint`) on the graphs (`--graphs`).
    Network,
    /// Scan Context (max height per bin) on the scans (`--dataset`, `--sequence`).
    Sc,
    /// Intensity Scan Context (max remission per bin) on the scans.
    Isc,
}

/// Flags of `cargo xtask evaluate`.
#[derive(clap::Args)]
pub struct Args {
    /// Pair list, `i j` a line (a published list, or one written by `xtask pairs`); each
    /// pair is labelled from the poses: revisit within 3 m, non-revisit beyond 20 m.
    #[arg(long)]
    pairs: PathBuf,
    /// Output folder: `scores.csv` (`frame_i,frame_j,label,score`) and `metrics.json`.
    #[arg(long)]
    out: PathBuf,
    /// What scores the pairs.
    #[arg(long, value_enum, default_value = "network")]
    method: Method,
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
    /// Dataset root (the folder holding `sequences/`): the scans for `sc` / `isc`, and the
    /// `poses.txt` that labels the pairs (a network uses the graphs' own poses without it).
    #[arg(long)]
    dataset: Option<PathBuf>,
    /// Sequence of `--dataset`, e.g. `08`.
    #[arg(long)]
    sequence: Option<String>,
    /// Seed of the node sampling of graphs larger than the model's input.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads for the descriptors (0: all cores).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let sequence = match (&args.dataset, &args.sequence) {
        (Some(dataset), Some(sequence)) => Some(SequenceDir::new(dataset, sequence)),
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
        Method::Sc | Method::Isc => {
            let Some(sequence) = sequence.clone() else {
                bail!("--method sc|isc needs --dataset and --sequence");
            };
            let (name, config) = if args.method == Method::Sc {
                ("sc", ScanContextConfig::scan_context())
            } else {
                ("isc", ScanContextConfig::intensity())
            };
            let options = DescribeOptions {
                jobs: args.jobs,
                ..DescribeOptions::new(config)
            };
            let detector = Detector::Descriptor { options, sequence };
            (name.to_string(), detector)
        }
    };
    let job = EvaluationJob {
        name,
        pairs: args.pairs.clone(),
        detector,
        poses: sequence,
    };
    let bars = StageBars::default();
    let evaluated = evaluate_pairs(&job, &|s, d, t| bars.update(s, d, t));
    bars.finish();
    let evaluated = evaluated.with_context(|| format!("evaluating {}", args.pairs.display()))?;
    write_evaluation(&args.out, &evaluated)?;
    let m = &evaluated.metrics;
    let e = &m.evaluation;
    println!(
        "{}: {} revisits, {} non-revisits ({} ambiguous left out)",
        m.method, e.positives, e.negatives, m.ambiguous
    );
    println!(
        "max F1 {:.3} at threshold {:.4} (precision {:.3}, recall {:.3}), AP {:.3}, ROC AUC {:.3}",
        e.max_f1, e.threshold, e.precision, e.recall, e.average_precision, e.roc_auc
    );
    println!(
        "chance (a constant score): max F1 {:.3}, AP {:.3} -> {}",
        e.chance.max_f1,
        e.chance.average_precision,
        args.out.display()
    );
    Ok(())
}
