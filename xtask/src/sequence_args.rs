//! The flags that name a sequence of a dataset, shared by the subcommands.

use semgraph::dataset::SequenceDir;
use std::path::PathBuf;

/// `--dataset DIR --sequence NN`.
#[derive(clap::Args)]
pub struct SequenceArgs {
    /// Dataset root (the folder holding `sequences/`).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Sequence, e.g. `08`.
    #[arg(long, value_parser = crate::flag_values::sequence_name)]
    pub sequence: String,
}

impl SequenceArgs {
    /// The sequence's folder.
    pub fn dir(&self) -> SequenceDir {
        SequenceDir::new(&self.dataset, &self.sequence)
    }
}
