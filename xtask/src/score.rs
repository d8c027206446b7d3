//! `cargo xtask score`: score graph pairs with a checkpoint of a published model.

use crate::device_arg::DeviceArg;
use crate::model_arg::ModelArg;
use anyhow::Context;
use std::path::PathBuf;

/// Flags of `cargo xtask score`.
#[derive(clap::Args)]
pub struct Args {
    /// Which model the checkpoint holds.
    #[arg(long, value_enum)]
    model: ModelArg,
    /// A released PyTorch checkpoint (`.pth`) or the project's own record (`.mpk`).
    #[arg(long)]
    checkpoint: PathBuf,
    /// Pairs in the format of `shared/reference/vectors/*.json`.
    #[arg(long)]
    pairs: PathBuf,
    /// Output JSON: `{"scores", "graph_vectors_1", "graph_vectors_2"}` in pair order.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    device: DeviceArg,
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let device = args.device.checked()?;
    let (kind, checkpoint) = (args.model.kind(), &args.checkpoint);
    let scores = semgat::score_pairs_file(kind, checkpoint, &args.pairs, &args.out, device)
        .with_context(|| format!("scoring {}", args.pairs.display()))?;
    eprintln!(
        "scored {} pairs -> {}",
        scores.scores.len(),
        args.out.display()
    );
    Ok(())
}
