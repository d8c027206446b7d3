//! `cargo xtask graphs`: one JSON semantic graph per scan of a sequence.

use crate::progress::bar;
use crate::sequence_args::SequenceArgs;
use anyhow::Context;
use semgraph::batch::build_sequence_graphs;
use semgraph::{ClassMap, Descriptor, GraphConfig};
use std::path::PathBuf;

/// Flags of `cargo xtask graphs`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    input: SequenceArgs,
    /// Output folder; graphs go to `OUT/NN/NNNNNN.json`.
    #[arg(long)]
    out: PathBuf,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Label folder inside the sequence (`labels`, or e.g. `predictions`).
    #[arg(long, default_value = "labels")]
    labels_dir: String,
    /// Class map: `semantickitti`, `kitti360`, or a JSON file of the same shape.
    #[arg(long, default_value = "semantickitti")]
    class_map: String,
    /// Also compute a 33-d FPFH per node (the geometry ablation).
    #[arg(long)]
    fpfh: bool,
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let class_map = match ClassMap::by_name(&args.class_map) {
        Some(map) => map,
        None => ClassMap::from_file(args.class_map.as_ref())?,
    };
    let descriptor = if args.fpfh {
        Descriptor::Fpfh
    } else {
        Descriptor::BoundingBox
    };
    let config = GraphConfig {
        class_map,
        descriptor,
        ..GraphConfig::default()
    };
    let sequence = args.input.dir().with_labels_dir(&args.labels_dir);
    let frames = sequence
        .frames()
        .with_context(|| format!("listing the scans of {}", sequence.root.display()))?;
    let progress = bar(frames.len(), &format!("graphs {}", args.input.sequence));
    let report = build_sequence_graphs(
        &sequence,
        &args.input.sequence,
        &args.out,
        &config,
        args.jobs,
        &|_| progress.inc(1),
    )?;
    progress.finish_and_clear();
    if let Some(&first) = report.unknown_label_frames.first() {
        eprintln!(
            "warning: {} of the frames written have no label of a raw class of the class map \
             `{}`, so their graphs are empty (first: {}); is --class-map or --labels-dir the \
             right one?",
            report.unknown_label_frames.len(),
            config.class_map.name(),
            sequence.labels(first).display()
        );
    }
    println!(
        "{} graphs written, {} already present, {} non-finite points dropped -> {}",
        report.written,
        report.skipped,
        report.dropped_non_finite,
        args.out.join(&args.input.sequence).display()
    );
    Ok(())
}
