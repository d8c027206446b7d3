//! The retrieval protocol's tables: max F1 of the top candidates per test sequence, and
//! the means over the test sequences of every retrieval figure, each with a random
//! candidate's chance level.

use super::super::measured_retrieval::{RetrievalCell, RetrievalMeasured};
use semeval::table::{CHANCE, Column, Table};

/// A column of the means table: its header, the figure of a run, and its chance level
/// (`None`: a random candidate's is 0 or not defined).
type Figure = (
    &'static str,
    fn(&RetrievalCell) -> f64,
    Option<fn(&RetrievalCell) -> f64>,
);

/// The columns of the means table.
const FIGURES: [Figure; 7] = [
    (
        "max F1",
        |c| c.strict.max_f1,
        Some(|c| c.strict.chance.max_f1),
    ),
    (
        "recall at precision 1",
        |c| c.strict.recall_at_full_precision,
        None,
    ),
    ("EP", |c| c.strict.extended_precision, None),
    (
        "recall@1",
        |c| c.strict.recall_at(1),
        Some(|c| c.strict.chance.recall_at_k[0]),
    ),
    (
        "recall@5",
        |c| c.strict.recall_at(5),
        Some(|c| c.strict.chance.recall_at_k[4]),
    ),
    (
        "max F1, 5 m",
        |c| c.loose.max_f1,
        Some(|c| c.loose.chance.max_f1),
    ),
    (
        "recall@1, 5 m",
        |c| c.loose.recall_at(1),
        Some(|c| c.loose.chance.recall_at_k[0]),
    ),
];

/// Max F1 per test sequence and mean of the retrieval runs of `rows` (row name, method id),
/// with a random candidate's row.
pub fn retrieval_max_f1_table(measured: &RetrievalMeasured, rows: &[(String, String)]) -> Table {
    let mut t = Table::new(
        "Retrieval: max F1 of the top candidate per test sequence (true within 3 m)",
        "method",
    );
    for s in &measured.sequences {
        t.push_column(Column::compared(s));
    }
    for (row, method) in rows {
        for s in &measured.sequences {
            if let Some(cell) = measured.get(method, s) {
                t.set_ours(row, s, cell.strict.max_f1);
            }
        }
    }
    for s in &measured.sequences {
        if let Some(cell) = measured.any(s) {
            t.set_ours(CHANCE, s, cell.strict.chance.max_f1);
        }
    }
    let over: Vec<&str> = measured.sequences.iter().map(String::as_str).collect();
    t.push_mean_column("mean", &over);
    t.push_note(note());
    t
}

/// Every retrieval figure of `rows`, each the mean over the test sequences, with a random
/// candidate's row.
pub fn retrieval_means_table(measured: &RetrievalMeasured, rows: &[(String, String)]) -> Table {
    let mut t = Table::new("Retrieval: means over the test sequences", "method");
    for (name, _, _) in FIGURES {
        t.push_column(Column::plain(name));
    }
    for (row, method) in rows {
        for (name, figure, _) in FIGURES {
            if let Some(v) = measured.mean(method, figure) {
                t.set_ours(row, name, v);
            }
        }
    }
    for (name, _, chance) in FIGURES {
        let Some(chance) = chance else { continue };
        let values: Option<Vec<f64>> = measured
            .sequences
            .iter()
            .map(|s| measured.any(s).map(chance))
            .collect();
        if let Some(v) = values.filter(|v| !v.is_empty()) {
            t.set_ours(CHANCE, name, v.iter().sum::<f64>() / v.len() as f64);
        }
    }
    t.push_note(note());
    t
}

/// How the retrieval protocol is measured.
fn note() -> String {
    "Retrieval: every scan queries the scans at least 50 frames before it (in the sequence's \
     own frame numbers: a run on every 5th frame searches 10 or more scans back); its best \
     candidate is a true detection within 3 m (5 m where said), and a query with a stored scan \
     that close is a revisit query. Thresholding the best candidates' scores gives the \
     precision-recall curve (recall over the revisit queries); recall@k is over the revisit \
     queries with no threshold. The chance row: a random stored scan for every query."
        .to_string()
}
