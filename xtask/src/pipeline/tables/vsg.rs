//! The true-loop detector's ablation: from the paper's network to VSG, each ingredient's
//! effect under SSC's protocol and the retrieval protocol (means over the test sequences).

use super::super::measured::{Measured, Protocol};
use super::super::measured_retrieval::RetrievalMeasured;
use semeval::table::{Column, Table};

/// The rows: (row name, method id).
pub const VSG_ABLATION: [(&str, &str); 7] = [
    ("paper's network, trained on the lists (Ours)", "ours"),
    ("the same network trained on true revisits", "vsg-network"),
    ("the landmark-distance signature alone", "signature-only"),
    (
        "graph verification alone (every pair, every stored scan)",
        "verify-only",
    ),
    (
        "the paper's network's best 25 verified",
        "vsg-network-ranking",
    ),
    (
        "the signature's best 25 verified, the paper's network fused",
        "vsg-lists",
    ),
    (
        "VSG: the signature's best 25 verified, the true-revisit network fused",
        "vsg",
    ),
];

/// The ablation table of the rows that were measured.
pub fn vsg_ablation_table(measured: &Measured, retrieval: &RetrievalMeasured) -> Table {
    let mut t = Table::new(
        "True-loop detector (VSG): ablation, means over the test sequences",
        "ingredients",
    );
    let columns = [
        "SSC max F1",
        "SSC EP",
        "retrieval max F1",
        "retrieval recall at precision 1",
        "retrieval recall@1",
    ];
    for c in columns {
        t.push_column(Column::plain(c));
    }
    for (row, method) in VSG_ABLATION {
        let values = [
            measured.mean(method, Protocol::Ssc, |e| e.max_f1),
            measured.mean(method, Protocol::Ssc, |e| e.extended_precision),
            retrieval.mean(method, |c| c.strict.max_f1),
            retrieval.mean(method, |c| c.strict.recall_at_full_precision),
            retrieval.mean(method, |c| c.strict.recall_at(1)),
        ];
        if values.iter().all(Option::is_none) {
            continue;
        }
        for (c, v) in columns.iter().zip(values) {
            if let Some(v) = v {
                t.set_ours(row, c, v);
            }
        }
    }
    t.push_note(
        "VSG ranks the stored scans by the landmark-distance signature of their semantic \
         graphs (per class pair, the histogram of distances between landmarks), verifies the \
         best 25 by matching the semantic graphs (the planar motion that lays the most \
         landmarks of one on landmarks of the same class of the other), and scores each \
         verified candidate by the share of landmarks matched times the chance that the two \
         scans' cameras are within 3 m given the distance the match measures (to a few \
         centimetres: its second fit weighs trunks, poles and signs most), plus 0.05 of its \
         graph-attention network's score.",
    );
    t
}
