//! `cargo xtask score`: score graph pairs with a checkpoint of a published model.

use anyhow::Context;
use semgat::ModelKind;
use std::path::PathBuf;

/// The published models.
#[derive(Clone, Copy, clap::ValueEnum)]
enum Model {
    /// The paper's model (SemanticLoopClosure).
    Slc,
    /// The SGPR baseline.
    Sgpr,
}

/// Flags of `cargo xtask score`.
#[derive(clap::Args)]
pub struct Args {
    /// Which model the checkpoint holds.
    #[arg(long, value_enum)]
    model: Model,
    /// A released PyTorch checkpoint (`.pth`) or the project's own record (`.mpk`).
    #[arg(long)]
    checkpoint: PathBuf,
    /// Pairs in the format of `shared/reference/vectors/*.json`.
    #[arg(long)]
    pairs: PathBuf,
    /// Output JSON: `{"scores", "graph_vectors_1", "graph_vectors_2"}` in pair order.
    #[arg(long)]
    out: PathBuf,
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let kind = match args.model {
        Model::Slc => ModelKind::Slc,
        Model::Sgpr => ModelKind::Sgpr,
    };
    let scores = semgat::score_pairs_file(kind, &args.checkpoint, &args.pairs, &args.out)
        .with_context(|| format!("scoring {}", args.pairs.display()))?;
    eprintln!(
        "scored {} pairs -> {}",
        scores.scores.len(),
        args.out.display()
    );
    Ok(())
}
