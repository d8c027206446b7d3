//! `OUT/results.json`: every measured number of the tables under a stable key.
//!
//! Keys: `max_f1.<method>.<sequence|mean>` (table 1), `max_f1_revisits.<method>.<sequence|
//! mean>` (every scored method, and `chance`, revisits only), `robustness.<rotation|
//! occlusion>.<method>.<sequence|mean|CMP>`, `ablation.<row>`, `node_count.<n>`,
//! `geometry.<bbox|fpfh>`, `model_size_bytes`, `graphs_per_second`, `chance.<sequence>`;
//! of the trajectory runs `odometry_ate.<system>.<sequence>`,
//! `loop_closure_ate.<system>.<sequence>`, `loops.<system>.<sequence>` and
//! `scans_per_second.<system>.<sequence>` (systems `isc-loam`, `ours`).
//! Methods are named by their score folders (`ours`, `ours-rn`, `sgpr`, `sc`, `isc`, ...).

use super::measured::{Measured, Protocol};
use super::models::{ablation_model, node_count_model};
use super::tables::geometry;
use super::tables::size_speed::SizeSpeed;
use super::trajectories::TrajectoryMeasurement;
use semeval::paper::AblationRow;
use std::collections::BTreeMap;

/// The results file's content.
pub type Results = BTreeMap<String, f64>;

/// Per-sequence values and the mean of `method` under `protocol`, as `prefix.<seq>`.
fn per_sequence(
    results: &mut Results,
    prefix: &str,
    measured: &Measured,
    method: &str,
    protocol: Protocol,
) {
    for s in &measured.sequences {
        if let Some(v) = measured.max_f1(method, s, protocol) {
            results.insert(format!("{prefix}.{s}"), v);
        }
    }
    if let Some(v) = measured.mean_max_f1(method, protocol) {
        results.insert(format!("{prefix}.mean"), v);
    }
}

/// Everything the results file holds.
pub struct ResultInputs<'a> {
    /// The measurements.
    pub measured: &'a Measured,
    /// Method ids of table 1.
    pub table_1: &'a [String],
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
    for s in &m.sequences {
        if let Some(v) = m.chance(s, Protocol::Standard) {
            r.insert(format!("chance.{s}"), v);
        }
        if let Some(v) = m.chance(s, Protocol::RevisitsOnly) {
            r.insert(format!("max_f1_revisits.chance.{s}"), v);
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
        r.insert(key("scans_per_second"), t.scans_per_second);
    }
    r
}
