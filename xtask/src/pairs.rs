//! `cargo xtask pairs`: labelled evaluation pairs of a sequence.

use crate::sequence_args::SequenceArgs;
use anyhow::Context;
use semgraph::pairs::{
    PairGeneration, PairThresholds, generate_pairs, label_pairs, read_pair_list,
    write_labelled_pairs,
};
use std::path::PathBuf;

/// Flags of `cargo xtask pairs`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    input: SequenceArgs,
    /// A published pair list (`i j` a line) to label; without it a list is generated.
    #[arg(long)]
    list: Option<PathBuf>,
    /// Output file (`i j label distance` a line); counts go to `FILE.counts.json`.
    #[arg(long)]
    out: PathBuf,
    /// Seed of a generated list.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Negatives per positive in a generated list.
    #[arg(long, default_value_t = 1.0)]
    negatives_per_positive: f64,
    /// In a generated list, leave out pairs of frames fewer than this apart (0: keep all, as
    /// SG_PR's lists, which pair each frame with itself).
    #[arg(long, default_value_t = 0)]
    min_frame_gap: usize,
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let sequence = args.input.dir();
    let poses = sequence.camera_poses()?;
    let thresholds = PairThresholds::default();
    let (set, seed) = match &args.list {
        Some(list) => {
            let pairs = read_pair_list(list)?;
            (
                label_pairs(&list.display().to_string(), &pairs, &poses, thresholds)?,
                None,
            )
        }
        None => {
            let config = PairGeneration {
                thresholds,
                negatives_per_positive: args.negatives_per_positive,
                seed: args.seed,
                min_frame_gap: args.min_frame_gap,
            };
            (generate_pairs(&poses, &config), Some(args.seed))
        }
    };
    let counts = set.counts(thresholds, seed);
    write_labelled_pairs(&args.out, &set, &counts)
        .with_context(|| format!("writing {}", args.out.display()))?;
    println!(
        "{} positives, {} negatives, {} ambiguous left out -> {}",
        counts.positives,
        counts.negatives,
        counts.ambiguous,
        args.out.display()
    );
    Ok(())
}
