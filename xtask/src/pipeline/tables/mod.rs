//! The paper's place-recognition tables, each from the measurements beside the paper's
//! numbers, one module per table: max F1 per sequence (the paper's, revisits-only and SSC's
//! protocols), the retrieval protocol's ([`retrieval`]), robustness, the module ablation,
//! the geometry feature, the node count, model size and speed; and the odometry and
//! loop-closure ATE tables ([`ate`]).

pub mod ablation;
pub mod ate;
pub mod geometry;
pub mod max_f1;
pub mod node_count;
pub mod retrieval;
pub mod robustness;
pub mod size_speed;
pub mod vsg;

use super::measured::{Measured, Protocol};
use semeval::table::{Column, Table};

/// The column of a mean max F1 under the standard protocol.
pub const MEAN: &str = "mean max F1";
/// The column of a mean max F1 under the revisits-only protocol.
pub const MEAN_REVISITS: &str = "mean max F1, revisits only";

/// A table of one mean max F1 per row (a model) under each protocol.
pub fn mean_table(title: &str, row_header: &str) -> Table {
    let mut t = Table::new(title, row_header);
    t.push_column(Column::compared(MEAN));
    t.push_column(Column::plain(MEAN_REVISITS));
    t
}

/// Sets row `row` of a [`mean_table`] to the means of `method`.
pub fn set_means(t: &mut Table, row: &str, method: &str, measured: &Measured) {
    t.row_mut(row);
    if let Some(v) = measured.mean_max_f1(method, Protocol::Standard) {
        t.set_ours(row, MEAN, v);
    }
    if let Some(v) = measured.mean_max_f1(method, Protocol::RevisitsOnly) {
        t.set_ours(row, MEAN_REVISITS, v);
    }
}
