//! Table 4: the geometry feature of the nodes, bounding box (the paper's model) against a
//! 33-d FPFH at the node's centroid.

use super::super::measured::Measured;
use super::super::models::{FPFH, OURS};
use super::{MEAN, mean_table, set_means};
use semeval::paper::PaperTable;
use semeval::table::{Column, Table};

/// The paper's rows and our models: (row, results key, model, dimension).
pub const ROWS: [(&str, &str, &str, usize); 2] = [
    ("Bounding box", "bbox", OURS, semgraph::BBOX_CHANNELS),
    ("FPFH", "fpfh", FPFH, semgraph::FPFH_LEN),
];

/// The geometry-feature table.
pub fn geometry_table(measured: &Measured, paper: &PaperTable) -> Table {
    let mut t = mean_table(
        "Geometry feature (mean max F1 over the test sequences)",
        "feature",
    );
    t.push_column(Column::plain("dimension").with_decimals(0));
    for (row, _, model, dimension) in ROWS {
        set_means(&mut t, row, model, measured);
        t.set_ours(row, "dimension", dimension);
        if let Some(v) = paper.value(row, "mean max F1 on SemanticKITTI") {
            t.set_paper(row, MEAN, v);
        }
    }
    t
}
