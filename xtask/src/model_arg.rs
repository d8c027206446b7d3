//! The `--model slc|sgpr` flag, shared by the subcommands that load a published checkpoint.

use semgat::ModelKind;

/// The published models.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum ModelArg {
    /// The paper's model (SemanticLoopClosure).
    Slc,
    /// The SGPR baseline.
    Sgpr,
}

impl ModelArg {
    /// The model's kind.
    pub fn kind(self) -> ModelKind {
        match self {
            ModelArg::Slc => ModelKind::Slc,
            ModelArg::Sgpr => ModelKind::Sgpr,
        }
    }
}
