//! Table 3: the paper's module ablation, one model per row, the mean max F1 over the test
//! sequences beside the paper's.

use super::super::measured::Measured;
use super::super::models::ablation_model;
use super::{MEAN, mean_table, set_means};
use semeval::paper::ModuleAblation;
use semeval::table::{Grid, Table};

/// The module-ablation table.
pub fn ablation_table(measured: &Measured, paper: &ModuleAblation) -> Table {
    let mut t = mean_table(
        "Module ablation (mean max F1 over the test sequences)",
        "modules",
    );
    for row in paper.rows() {
        set_means(&mut t, &row.name(), &ablation_model(&row), measured);
    }
    // The paper's value column is named differently: rename it onto ours.
    let grid: Grid = paper
        .grid()
        .into_iter()
        .map(|(row, cells)| {
            (
                row,
                cells.into_values().map(|v| (MEAN.to_string(), v)).collect(),
            )
        })
        .collect();
    t.fill_paper(&grid);
    t.push_note(
        "A row's modules are on; every other module is SGPR's (EdgeConv, no geometry branch, \
         convolution fusion and SimGNN pooling, the plain tensor comparator), all at the \
         paper's 50 nodes and k = 10. The full row is the paper's model.",
    );
    t
}
