//! Table 1: max F1 per test sequence and the mean, per method, with the chance level of
//! each sequence's pairs; under the paper's protocol, revisits only, and SSC's protocol
//! (with its extended precision too).

use super::super::measured::{Measured, Protocol};
use semeval::table::{CHANCE, Column, Grid, Table};
use semeval::{Chance, Evaluation};

/// What a per-sequence table shows of each evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    /// The best F1.
    MaxF1,
    /// SSC's extended precision.
    ExtendedPrecision,
}

impl Metric {
    /// The metric of an evaluation.
    pub fn of(self, e: &Evaluation) -> f64 {
        match self {
            Metric::MaxF1 => e.max_f1,
            Metric::ExtendedPrecision => e.extended_precision,
        }
    }

    /// What a constant score gets: max F1 `2p / (1 + p)`; EP `p / 2` (precision `p` at the
    /// one threshold there is, never precision 1).
    pub fn of_chance(self, c: &Chance) -> f64 {
        match self {
            Metric::MaxF1 => c.max_f1,
            Metric::ExtendedPrecision => c.positive_share / 2.0,
        }
    }
}

/// A table of `metric` per sequence and mean for `rows` (row name, method id): methods with
/// no scores are left out; a chance row closes it; `paper` fills the published values.
pub fn per_sequence_table(
    title: &str,
    measured: &Measured,
    rows: &[(String, String)],
    protocol: Protocol,
    metric: Metric,
    paper: Option<&Grid>,
) -> Table {
    let mut t = Table::new(title, "method");
    for s in &measured.sequences {
        t.push_column(Column::compared(s));
    }
    for (row, method) in rows {
        for s in &measured.sequences {
            if let Some(e) = measured.evaluation(method, s, protocol) {
                t.set_ours(row, s, metric.of(e));
            }
        }
    }
    for s in &measured.sequences {
        if let Some(c) = measured.chance(s, protocol) {
            t.set_ours(CHANCE, s, metric.of_chance(&c));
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
