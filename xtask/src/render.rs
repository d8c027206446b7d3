//! `cargo xtask render`: a bird's-eye PNG of one labelled scan.

use crate::flag_values::{one_to, positive_f32};
use crate::sequence_args::SequenceArgs;
use anyhow::Context;
use semsim::{BevOptions, render_bev};
use std::path::PathBuf;

/// Flags of `cargo xtask render`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    input: SequenceArgs,
    /// Frame number.
    #[arg(long)]
    frame: usize,
    /// PNG file to write.
    #[arg(long)]
    out: PathBuf,
    /// Label folder inside the sequence (`labels`, or e.g. `predictions`).
    #[arg(long, default_value = "labels")]
    labels_dir: String,
    /// Image side in pixels, 1 to 16384.
    #[arg(long, default_value_t = 800, value_parser = one_to(semsim::MAX_BEV_SIDE))]
    size: usize,
    /// Metres shown on each side of the sensor (above 0).
    #[arg(long, default_value_t = 50.0, value_parser = positive_f32)]
    extent: f32,
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let sequence = args.input.dir().with_labels_dir(&args.labels_dir);
    let scan = sequence.read_frame(args.frame).with_context(|| {
        format!(
            "reading frame {} of {}",
            args.frame,
            sequence.root.display()
        )
    })?;
    let options = BevOptions {
        size: args.size,
        half_extent: args.extent,
    };
    let png = render_bev(&scan.scan.xyz, &scan.labels, &options)?;
    semgraph::write_atomic(&args.out, &png)?;
    println!(
        "{} points -> {} ({} px, +-{} m)",
        scan.scan.len(),
        args.out.display(),
        args.size,
        args.extent
    );
    Ok(())
}
