//! Table 6: model size and encoding speed. The size is the saved record's bytes (the paper
//! gives its `.pth` file's); the speed is graphs encoded per second from graphs already
//! built (as the paper measures it), on this machine's CPU in batches.

use super::super::network::frame_input;
use semeval::table::{Column, Grid, Table};
use semgat::{CpuBackend, Model, ModelConfig, checkpoint};
use semgraph::SemanticGraph;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// Graphs encoded per forward pass when measuring the speed.
const BATCH: usize = 64;

/// What was measured of one model.
#[derive(Clone, Debug, PartialEq)]
pub struct SizeSpeed {
    /// The row: `Ours`, `SGPR`.
    pub row: String,
    /// Bytes of the saved record.
    pub bytes: u64,
    /// Parameters.
    pub parameters: usize,
    /// Graphs encoded per second.
    pub graphs_per_second: f64,
}

impl SizeSpeed {
    /// Measures the model saved at `stem` on `graphs` (every graph encoded once, timed).
    ///
    /// # Errors
    /// The checkpoint's and the network's errors.
    pub fn measure(
        row: &str,
        stem: &Path,
        model: &Model<CpuBackend>,
        config: &ModelConfig,
        graphs: &BTreeMap<usize, SemanticGraph>,
    ) -> anyhow::Result<SizeSpeed> {
        let record = stem.with_extension("mpk");
        let bytes = std::fs::metadata(&record)
            .map_err(|e| anyhow::anyhow!("{}: {e}", record.display()))?
            .len();
        let inputs: Vec<_> = graphs
            .iter()
            .map(|(&f, g)| frame_input(g, &config.encoder, f, 0))
            .collect();
        let started = Instant::now();
        let vectors = model
            .encoder
            .encode(&inputs, &config.encoder, BATCH, &Default::default())?;
        let seconds = started.elapsed().as_secs_f64();
        Ok(SizeSpeed {
            row: row.to_string(),
            bytes,
            parameters: checkpoint::parameter_count(model),
            graphs_per_second: vectors.len() as f64 / seconds.max(1e-9),
        })
    }
}

/// The column of the sizes, ours beside the paper's.
pub const SIZE_COLUMN: &str = "size (bytes)";

/// The size-and-speed table; `paper_sizes` are the paper's printed sizes by row in
/// [`SIZE_COLUMN`] (`semeval::paper::PaperTables::model_size_grid`), `speed` its statement.
pub fn size_speed_table(measured: &[SizeSpeed], paper_sizes: &Grid, speed: &str) -> Table {
    let mut t = Table::new("Model size and encoding speed", "model");
    t.push_column(Column::compared(SIZE_COLUMN).with_decimals(0));
    t.push_column(Column::plain("parameters").with_decimals(0));
    t.push_column(Column::plain("graphs/s").with_decimals(1));
    for m in measured {
        t.set_ours(&m.row, SIZE_COLUMN, m.bytes as f64);
        t.set_ours(&m.row, "parameters", m.parameters);
        t.set_ours(&m.row, "graphs/s", m.graphs_per_second);
    }
    t.fill_paper(paper_sizes);
    t.push_note(format!(
        "Speed here: one CPU thread pool, batches of {BATCH} graphs, graphs already built. The \
         paper: {speed}."
    ));
    t
}
