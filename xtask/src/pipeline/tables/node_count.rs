//! Table 5: the paper's model with at most 10 to 90 nodes per graph. The paper gives no
//! numbers, only a statement, printed under the table.

use super::super::measured::Measured;
use super::super::models::node_count_model;
use super::{mean_table, set_means};
use semeval::table::Table;

/// The node-count table over `counts`; `statement` is the paper's.
pub fn node_count_table(measured: &Measured, counts: &[usize], statement: &str) -> Table {
    let mut t = mean_table(
        "Node count (mean max F1 over the test sequences)",
        "max nodes",
    );
    for &n in counts {
        set_means(&mut t, &n.to_string(), &node_count_model(n), measured);
    }
    set_means(
        &mut t,
        "SGPR (100 nodes)",
        super::super::models::SGPR,
        measured,
    );
    t.push_note(format!("The paper: {statement}."));
    t
}
