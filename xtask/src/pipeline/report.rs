//! The report of a reproduction run: measured results per test sequence, as JSON and
//! Markdown.

use anyhow::Context;
use semeval::Evaluation;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Measured results of one test sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SequenceResult {
    /// The sequence.
    pub sequence: String,
    /// Scans (graphs) evaluated.
    pub scans: usize,
    /// Mean nodes per graph.
    pub mean_nodes: f64,
    /// The paper's model, trained here.
    pub ours: Evaluation,
}

/// The report of a reproduction run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// One entry per test sequence.
    pub sequences: Vec<SequenceResult>,
    /// Training pairs used.
    pub training_pairs: usize,
    /// Final training loss (mean binary cross-entropy of the last epoch).
    pub final_loss: f64,
    /// Parameters of the trained model.
    pub parameters: usize,
    /// Wall-clock seconds per stage.
    pub seconds: BTreeMap<String, f64>,
}

impl Report {
    /// The report as a Markdown table.
    pub fn to_markdown(&self) -> String {
        let mut md = String::from(
            "| sequence | scans | mean nodes | positives | negatives | max F1 | AP | chance max F1 |\n",
        );
        md.push_str("| --- | --- | --- | --- | --- | --- | --- | --- |\n");
        for s in &self.sequences {
            md.push_str(&format!(
                "| {} | {} | {:.1} | {} | {} | {:.3} | {:.3} | {:.3} |\n",
                s.sequence,
                s.scans,
                s.mean_nodes,
                s.ours.positives,
                s.ours.negatives,
                s.ours.max_f1,
                s.ours.average_precision,
                s.ours.chance.max_f1,
            ));
        }
        md.push_str(&format!(
            "\nTrained on {} pairs, final loss {:.4}, {} parameters.\n",
            self.training_pairs, self.final_loss, self.parameters
        ));
        md
    }

    /// Writes `report.json` and `report.md` into `out`, atomically.
    ///
    /// # Errors
    /// Serialisation or I/O errors naming the file.
    pub fn write(&self, out: &Path) -> anyhow::Result<()> {
        let json = serde_json::to_string_pretty(self).context("serialising the report")?;
        semgraph::write_atomic(&out.join("report.json"), json.as_bytes())?;
        semgraph::write_atomic(&out.join("report.md"), self.to_markdown().as_bytes())?;
        Ok(())
    }
}
