//! `OUT/results.json`: every measured number of the tables under a stable key.
//!
//! Keys: `max_f1.<method>.<sequence|mean>` (table 1), `max_f1_revisits.<method>.<sequence|
//! mean>` (every scored method, and `chance`, revisits only), under SSC's protocol
//! `max_f1_ssc.<method>.<sequence|mean>` and `ep_ssc.<method>.<sequence|mean>` (table 1's
//! methods and the true-loop detector's ablation: `vsg`, `vsg-network`, `signature-only`,
//! `verify-only`, `vsg-network-ranking`, `vsg-lists`; and `chance`), under the retrieval protocol
//! `retrieval.<method>.<sequence|mean>.<max_f1|recall_at_p100|ep|recall_at_1|recall_at_5|
//! max_f1_5m|recall_at_1_5m>` (and `retrieval.chance.<sequence|mean>.<max_f1|recall_at_1|
//! recall_at_5|max_f1_5m|recall_at_1_5m>`, a random candidate), `robustness.<rotation|
//! occlusion>.<method>.<sequence|mean|CMP>`, `ablation.<row>`, `node_count.<n>`,
//! `geometry.<bbox|fpfh>`, `model_size_bytes`, `graphs_per_second`, `chance.<sequence>`;
//! of the trajectory runs `odometry_ate.<system>.<sequence>`,
//! `loop_closure_ate.<system>.<sequence>`, `loops.<system>.<sequence>`,
//! `false_loops.<system>.<sequence>` and `scans_per_second.<system>.<sequence>` (systems
//! `isc-loam`, `ours`, `vsg`).
//! Methods are named by their score folders (`ours`, `ours-rn`, `sgpr`, `sc`, `isc`, ...).

use super::measured::{Measured, Protocol};
use super::measured_retrieval::{RetrievalCell, RetrievalMeasured};
use super::models::{ablation_model, node_count_model};
use super::tables::geometry;
use super::tables::max_f1::Metric;
use super::tables::size_speed::SizeSpeed;
use super::trajectories::TrajectoryMeasurement;
use semeval::paper::AblationRow;
use std::collections::BTreeMap;

/// The results file's content.
pub type Results = BTreeMap<String, f64>;

/// Per-sequence values and the mean of `method`'s max F1 under `protocol`, as
/// `prefix.<seq>` and `prefix.mean`.
fn per_sequence(
    results: &mut Results,
    prefix: &str,
    measured: &Measured,
    method: &str,
    protocol: Protocol,
) {
    per_sequence_metric(results, prefix, measured, method, protocol, Metric::MaxF1);
}

/// [`per_sequence`] of any metric.
fn per_sequence_metric(
    results: &mut Results,
    prefix: &str,
    measured: &Measured,
    method: &str,
    protocol: Protocol,
    metric: Metric,
) {
    for s in &measured.sequences {
        if let Some(e) = measured.evaluation(method, s, protocol) {
            results.insert(format!("{prefix}.{s}"), metric.of(e));
        }
    }
    if let Some(v) = measured.mean(method, protocol, |e| metric.of(e)) {
        results.insert(format!("{prefix}.mean"), v);
    }
}

/// A figure of a retrieval run, by its key.
type RetrievalFigure = (&'static str, fn(&RetrievalCell) -> f64);

/// The retrieval figures of a run, by key.
const RETRIEVAL_FIGURES: [RetrievalFigure; 7] = [
    ("max_f1", |c| c.strict.max_f1),
    ("recall_at_p100", |c| c.strict.recall_at_full_precision),
    ("ep", |c| c.strict.extended_precision),
    ("recall_at_1", |c| c.strict.recall_at(1)),
    ("recall_at_5", |c| c.strict.recall_at(5)),
    ("max_f1_5m", |c| c.loose.max_f1),
    ("recall_at_1_5m", |c| c.loose.recall_at(1)),
];

/// A random candidate's retrieval figures, by key.
const RETRIEVAL_CHANCE: [RetrievalFigure; 5] = [
    ("max_f1", |c| c.strict.chance.max_f1),
    ("recall_at_1", |c| c.strict.chance.recall_at_k[0]),
    ("recall_at_5", |c| c.strict.chance.recall_at_k[4]),
    ("max_f1_5m", |c| c.loose.chance.max_f1),
    ("recall_at_1_5m", |c| c.loose.chance.recall_at_k[0]),
];

/// The `retrieval.*` keys (see the module documentation).
fn retrieval_results(r: &mut Results, measured: &RetrievalMeasured, methods: &[String]) {
    for method in methods {
        for (key, figure) in RETRIEVAL_FIGURES {
            for s in &measured.sequences {
                if let Some(cell) = measured.get(method, s) {
                    r.insert(format!("retrieval.{method}.{s}.{key}"), figure(cell));
                }
            }
            if let Some(v) = measured.mean(method, figure) {
                r.insert(format!("retrieval.{method}.mean.{key}"), v);
            }
        }
    }
    for (key, figure) in RETRIEVAL_CHANCE {
        let mut values = Vec::new();
        for s in &measured.sequences {
            if let Some(cell) = measured.any(s) {
                r.insert(format!("retrieval.chance.{s}.{key}"), figure(cell));
                values.push(figure(cell));
            }
        }
        if !values.is_empty() && values.len() == measured.sequences.len() {
            let mean = values.iter().sum::<f64>() / values.len() as f64;
            r.insert(format!("retrieval.chance.mean.{key}"), mean);
        }
    }
}

/// Everything the results file holds.
pub struct ResultInputs<'a> {
    /// The measurements.
    pub measured: &'a Measured,
    /// Method ids of table 1.
    pub table_1: &'a [String],
    /// Method ids under the true-loop protocols: table 1's and the true-loop detector's
    /// ablation.
    pub true_loops: &'a [String],
    /// The retrieval runs (of those methods).
    pub retrieval: &'a RetrievalMeasured,
    /// Method bases of the robustness tables (`ours`, `sgpr`, `sc`, `isc`).
    pub robustness: &'a [&'a str],
    /// The ablation rows.
    pub ablation: &'a [AblationRow],
    /// The node counts.
    pub node_counts: &'a [usize],
    /// Size and speed of the paper's model.
    pub ours: &'a SizeSpeed,
    /// The odometry and loop-closure runs.
    pub trajectories: &'a [TrajectoryMeasurement],
}

/// Builds the results (see the module documentation).
pub fn results(inputs: &ResultInputs<'_>) -> Results {
    let m = inputs.measured;
    let mut r = Results::new();
    for method in inputs.table_1 {
        per_sequence(
            &mut r,
            &format!("max_f1.{method}"),
            m,
            method,
            Protocol::Standard,
        );
    }
    let methods: std::collections::BTreeSet<&String> = m.cells.keys().map(|(k, _, _)| k).collect();
    for method in methods {
        let prefix = format!("max_f1_revisits.{method}");
        per_sequence(&mut r, &prefix, m, method, Protocol::RevisitsOnly);
    }
    for method in inputs.true_loops {
        for (prefix, metric) in [
            ("max_f1_ssc", Metric::MaxF1),
            ("ep_ssc", Metric::ExtendedPrecision),
        ] {
            let prefix = format!("{prefix}.{method}");
            per_sequence_metric(&mut r, &prefix, m, method, Protocol::Ssc, metric);
        }
    }
    retrieval_results(&mut r, inputs.retrieval, inputs.true_loops);
    for s in &m.sequences {
        if let Some(c) = m.chance(s, Protocol::Ssc) {
            r.insert(
                format!("max_f1_ssc.chance.{s}"),
                Metric::MaxF1.of_chance(&c),
            );
            r.insert(
                format!("ep_ssc.chance.{s}"),
                Metric::ExtendedPrecision.of_chance(&c),
            );
        }
        if let Some(c) = m.chance(s, Protocol::Standard) {
            r.insert(format!("chance.{s}"), c.max_f1);
        }
        if let Some(c) = m.chance(s, Protocol::RevisitsOnly) {
            r.insert(format!("max_f1_revisits.chance.{s}"), c.max_f1);
        }
    }
    for perturbation in ["rotation", "occlusion"] {
        for base in inputs.robustness {
            let method = format!("{base}-{perturbation}");
            let prefix = format!("robustness.{perturbation}.{base}");
            per_sequence(&mut r, &prefix, m, &method, Protocol::Standard);
            let (Some(a), Some(b)) = (
                m.mean_max_f1(&method, Protocol::Standard),
                m.mean_max_f1(base, Protocol::Standard),
            ) else {
                continue;
            };
            r.insert(format!("{prefix}.CMP"), a - b);
        }
    }
    let mut mean = |key: String, method: &str| {
        if let Some(v) = m.mean_max_f1(method, Protocol::Standard) {
            r.insert(key, v);
        }
    };
    for row in inputs.ablation {
        mean(format!("ablation.{}", row.name()), &ablation_model(row));
    }
    for &n in inputs.node_counts {
        mean(format!("node_count.{n}"), &node_count_model(n));
    }
    for (_, key, model, _) in geometry::ROWS {
        mean(format!("geometry.{key}"), model);
    }
    r.insert("model_size_bytes".into(), inputs.ours.bytes as f64);
    r.insert("graphs_per_second".into(), inputs.ours.graphs_per_second);
    for t in inputs.trajectories {
        let key = |what: &str| format!("{what}.{}.{}", t.system, t.sequence);
        r.insert(key("odometry_ate"), t.ate_odometry);
        r.insert(key("loop_closure_ate"), t.ate_loop_closure);
        r.insert(key("loops"), t.loops as f64);
        r.insert(key("false_loops"), t.false_loops as f64);
        r.insert(key("scans_per_second"), t.scans_per_second);
    }
    r
}
