//! `cargo xtask scan-stats`: [`xtask::pipeline::scan_stats::ScanStats`] of a sequence's
//! labelled scans, frame by frame, as JSON.

use crate::sequence_args::SequenceArgs;
use anyhow::Context;
use semgraph::ClassMap;
use std::ops::Range;
use std::path::PathBuf;
use xtask::pipeline::scan_stats::ScanStats;

/// Flags of `cargo xtask scan-stats`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    input: SequenceArgs,
    /// Frames, `A..B` (end exclusive); default every frame with a scan.
    #[arg(long, value_parser = crate::flag_values::frame_range)]
    frames: Option<Range<usize>>,
    /// JSON file to write: one record per frame.
    #[arg(long)]
    out: PathBuf,
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let sequence = args.input.dir();
    let map = ClassMap::semantic_kitti();
    let frames: Vec<usize> = match args.frames {
        Some(range) => range.collect(),
        None => sequence.frames()?,
    };
    let stats = frames
        .iter()
        .map(|&frame| {
            let scan = sequence
                .read_frame(frame)
                .with_context(|| format!("reading frame {frame} of {}", sequence.root.display()))?;
            ScanStats::of(frame, &scan, &map)
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let json = serde_json::to_string_pretty(&stats)?;
    semgraph::write_atomic(&args.out, json.as_bytes())?;
    println!("{} frames -> {}", stats.len(), args.out.display());
    Ok(())
}
