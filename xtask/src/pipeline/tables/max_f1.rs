//! Table 1: max F1 per test sequence and the mean, per method, with the chance level of
//! each sequence's pairs; once under the paper's protocol and once revisits only.

use super::super::measured::{Measured, Protocol};
use semeval::table::{CHANCE, Column, Grid, Table};

/// A table of max F1 per sequence and mean for `rows` (row name, method id): methods with
/// no scores are left out; a chance row closes it; `paper` fills the paper's values.
pub fn per_sequence_table(
    title: &str,
    measured: &Measured,
    rows: &[(String, String)],
    protocol: Protocol,
    paper: Option<&Grid>,
) -> Table {
    let mut t = Table::new(title, "method");
    for s in &measured.sequences {
        t.push_column(Column::compared(s));
    }
    for (row, method) in rows {
        for s in &measured.sequences {
            if let Some(v) = measured.max_f1(method, s, protocol) {
                t.set_ours(row, s, v);
            }
        }
    }
    for s in &measured.sequences {
        if let Some(v) = measured.chance(s, protocol) {
            t.set_ours(CHANCE, s, v);
        }
    }
    if let Some(paper) = paper {
        t.fill_paper(paper);
    }
    let over: Vec<&str> = measured.sequences.iter().map(String::as_str).collect();
    t.push_mean_column("mean", &over);
    t
}

/// The rows of table 1 (row name, method id) that have scores.
pub fn rows(measured: &Measured, methods: &[(&str, &str)]) -> Vec<(String, String)> {
    methods
        .iter()
        .filter(|(_, id)| measured.cells.keys().any(|(m, _, _)| m == id))
        .map(|(row, id)| (row.to_string(), id.to_string()))
        .collect()
}
