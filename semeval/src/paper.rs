//! The paper's published numbers (`data/paper_tables.json`, a copy of
//! `shared/paper/tables.json`), embedded as data, with typed access to each table.

use crate::table::{Grid, Value};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The embedded JSON.
pub const PAPER_TABLES_JSON: &str = include_str!("../data/paper_tables.json");

/// Every table of the paper that the project reproduces.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperTables {
    /// Where the numbers come from.
    pub source: String,
    /// Max F1 per SemanticKITTI test sequence and mean, per method.
    pub max_f1_semantickitti: PaperTable,
    /// Max F1 per KITTI-360 sequence and mean.
    pub max_f1_kitti360: PaperTable,
    /// Max F1 under a random yaw in +-30 degrees, with CMP.
    pub robustness_rotation: PaperTable,
    /// Max F1 with a 30 degree sector of every scan removed, with CMP.
    pub robustness_occlusion: PaperTable,
    /// Model sizes as printed (`426KB`), by model.
    pub model_size: BTreeMap<String, String>,
    /// The paper's statement on encoding speed.
    pub inference_speed: String,
    /// Geometry feature of the nodes: dimension and mean max F1.
    pub geometry_feature_ablation: PaperTable,
    /// Which modules are on, and the mean max F1.
    pub module_ablation: ModuleAblation,
    /// The paper's statement on the node count (it gives no numbers).
    pub node_count_ablation: String,
    /// Odometry absolute trajectory error, metres.
    pub odometry_ate_m: PaperTable,
    /// Absolute trajectory error with loop closure, metres.
    pub loop_closure_ate_m: PaperTable,
    /// Training settings.
    pub training: PaperTraining,
    /// Semantic registration settings.
    pub semantic_registration: PaperRegistration,
}

/// A table of numbers: one list per row (method), one value per column (sequence).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperTable {
    /// Column names (`sequences` in the file for per-sequence tables).
    #[serde(alias = "sequences")]
    pub columns: Vec<String>,
    /// How the table was measured, where the paper says.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub protocol: Option<String>,
    /// The paper's speed statement, where the table has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<String>,
    /// Values by row name, in column order.
    #[serde(flatten)]
    pub rows: BTreeMap<String, Vec<f64>>,
}

impl PaperTable {
    /// The value of `row` in `column`.
    pub fn value(&self, row: &str, column: &str) -> Option<f64> {
        let k = self.columns.iter().position(|c| c == column)?;
        self.rows.get(row)?.get(k).copied()
    }

    /// The table as a [`Grid`] for [`crate::table::Table::fill_paper`].
    pub fn grid(&self) -> Grid {
        self.rows
            .iter()
            .map(|(row, values)| {
                let cells = self
                    .columns
                    .iter()
                    .zip(values)
                    .map(|(c, v)| (c.clone(), Value::Number(*v)))
                    .collect();
                (row.clone(), cells)
            })
            .collect()
    }

    /// Checks that every row has one value per column.
    fn validate(&self, name: &str) -> Result<()> {
        match self
            .rows
            .iter()
            .find(|(_, v)| v.len() != self.columns.len())
        {
            Some((row, v)) => Err(embedded_error(format!(
                "{name}.{row}: {} values for {} columns",
                v.len(),
                self.columns.len()
            ))),
            None => Ok(()),
        }
    }
}

/// The module ablation: on/off flags per module and the mean max F1, one list per row.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModuleAblation {
    /// The module names, then the value column's name.
    pub columns: Vec<String>,
    /// One row per setting: a 0/1 flag per module, then the value.
    pub rows: Vec<Vec<f64>>,
}

/// One row of the module ablation.
#[derive(Clone, Debug, PartialEq)]
pub struct AblationRow {
    /// The modules that are on, in column order.
    pub modules: Vec<String>,
    /// The mean max F1 the paper reports.
    pub value: f64,
}

impl AblationRow {
    /// The row's name: its modules joined by `+` (e.g. `SGPR+DIFF+GAT`).
    pub fn name(&self) -> String {
        self.modules.join("+")
    }
}

impl ModuleAblation {
    /// The name of the value column (`mean max F1`).
    pub fn value_column(&self) -> &str {
        self.columns.last().map_or("", String::as_str)
    }

    /// The rows, in the paper's order.
    pub fn rows(&self) -> Vec<AblationRow> {
        let modules = &self.columns[..self.columns.len().saturating_sub(1)];
        self.rows
            .iter()
            .map(|row| AblationRow {
                modules: modules
                    .iter()
                    .zip(row)
                    .filter(|(_, flag)| **flag != 0.0)
                    .map(|(m, _)| m.clone())
                    .collect(),
                value: row.last().copied().unwrap_or(f64::NAN),
            })
            .collect()
    }

    /// The table as a [`Grid`]: rows named by [`AblationRow::name`], the value column.
    pub fn grid(&self) -> Grid {
        let column = self.value_column().to_string();
        self.rows()
            .into_iter()
            .map(|r| {
                let cells = [(column.clone(), Value::Number(r.value))].into();
                (r.name(), cells)
            })
            .collect()
    }
}

/// The paper's training settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperTraining {
    /// Optimiser name.
    pub optimizer: String,
    /// Learning rate.
    pub learning_rate: f64,
    /// Pairs per batch.
    pub batch_size: usize,
    /// Epochs.
    pub epochs: usize,
    /// Nodes per graph.
    pub node_num: usize,
    /// Neighbours of the graph layers.
    pub knn_k: usize,
    /// Graph vector size.
    pub graph_vector_dim: usize,
    /// Revisit distance, metres.
    pub positive_m: f64,
    /// Non-revisit distance, metres.
    pub negative_m: f64,
    /// Training sequences.
    pub train_sequences: Vec<String>,
    /// Test sequences.
    pub test_sequences: Vec<String>,
}

/// The paper's semantic registration settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperRegistration {
    /// Classes removed before registration.
    pub dynamic_classes_removed: Vec<String>,
    /// Same-label neighbours per point.
    pub neighbours_same_label: usize,
    /// Weight of traffic signs, poles and buildings.
    pub weight_traffic_sign_pole_building: f64,
    /// Weight of the other classes.
    pub weight_other: f64,
}

impl PaperTables {
    /// The embedded tables, parsed and checked.
    ///
    /// # Errors
    /// [`Error::Json`] if the embedded data does not parse or a row does not have one value
    /// per column (a test guards this).
    pub fn embedded() -> Result<PaperTables> {
        let tables: PaperTables =
            serde_json::from_str(PAPER_TABLES_JSON).map_err(|e| embedded_error(e.to_string()))?;
        for (name, table) in [
            ("max_f1_semantickitti", &tables.max_f1_semantickitti),
            ("max_f1_kitti360", &tables.max_f1_kitti360),
            ("robustness_rotation", &tables.robustness_rotation),
            ("robustness_occlusion", &tables.robustness_occlusion),
            (
                "geometry_feature_ablation",
                &tables.geometry_feature_ablation,
            ),
            ("odometry_ate_m", &tables.odometry_ate_m),
            ("loop_closure_ate_m", &tables.loop_closure_ate_m),
        ] {
            table.validate(name)?;
        }
        let width = tables.module_ablation.columns.len();
        if let Some(row) = tables
            .module_ablation
            .rows
            .iter()
            .find(|r| r.len() != width)
        {
            return Err(embedded_error(format!(
                "module_ablation: a row of {} values for {width} columns",
                row.len()
            )));
        }
        Ok(tables)
    }

    /// The model sizes as a [`Grid`] with one text column, `column`.
    pub fn model_size_grid(&self, column: &str) -> Grid {
        self.model_size
            .iter()
            .map(|(model, size)| {
                let cells = [(column.to_string(), Value::Text(size.clone()))].into();
                (model.clone(), cells)
            })
            .collect()
    }
}

/// An error in the embedded data.
fn embedded_error(reason: String) -> Error {
    Error::Json {
        context: "embedded paper tables (semeval/data/paper_tables.json)".into(),
        reason,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tables() -> PaperTables {
        PaperTables::embedded().unwrap()
    }

    #[test]
    fn per_sequence_tables_read_by_row_and_column() {
        let t = tables();
        let kitti = &t.max_f1_semantickitti;
        assert_eq!(kitti.columns, ["00", "02", "05", "06", "07", "08", "mean"]);
        assert_eq!(kitti.value("Ours", "08"), Some(0.923));
        assert_eq!(kitti.value("SC", "mean"), Some(0.546));
        assert_eq!(kitti.value("Ours", "09"), None);
        assert_eq!(kitti.rows.len(), 6);
        assert_eq!(kitti.grid()["ISC"]["00"], Value::Number(0.860));
        assert_eq!(t.robustness_rotation.value("SGPR", "CMP"), Some(-0.070));
        assert!(
            t.robustness_occlusion
                .protocol
                .as_deref()
                .unwrap()
                .contains("30 degree")
        );
        assert_eq!(t.odometry_ate_m.value("F-LOAM", "09"), Some(1.806));
        assert_eq!(t.loop_closure_ate_m.value("ISC-LOAM", "02"), Some(39.114));
        assert_eq!(
            t.geometry_feature_ablation.value("FPFH", "dimension"),
            Some(33.0)
        );
        assert_eq!(t.training.train_sequences, ["01", "03", "04", "09", "10"]);
        assert_eq!(
            t.model_size_grid("size")["Ours"]["size"],
            Value::from("426KB")
        );
    }

    #[test]
    fn published_means_and_cmp_agree_with_the_published_values() {
        // An independent check of the data: each mean is the mean of its row (to the
        // paper's rounding) and CMP is the perturbed mean minus the unperturbed one.
        let t = tables();
        let seqs = ["00", "02", "05", "06", "07", "08"];
        let mean = |table: &PaperTable, row: &str| {
            seqs.iter()
                .map(|s| table.value(row, s).unwrap())
                .sum::<f64>()
                / 6.0
        };
        let base = &t.max_f1_semantickitti;
        for row in base.rows.keys() {
            assert!(
                (mean(base, row) - base.value(row, "mean").unwrap()).abs() < 0.0011,
                "{row}"
            );
        }
        for table in [&t.robustness_rotation, &t.robustness_occlusion] {
            for row in table.rows.keys() {
                let cmp = table.value(row, "mean").unwrap() - base.value(row, "mean").unwrap();
                assert!(
                    (cmp - table.value(row, "CMP").unwrap()).abs() < 0.0011,
                    "{row}"
                );
            }
        }
    }

    #[test]
    fn module_ablation_rows_are_named_by_their_modules() {
        let ablation = tables().module_ablation;
        let rows = ablation.rows();
        assert_eq!(rows.len(), 8);
        assert_eq!(rows[0].name(), "SGPR");
        assert_eq!(rows[4].name(), "SGPR+DIFF+GAT+GEO+ATT");
        assert_eq!(rows[4].value, 0.921);
        assert_eq!(rows[7].name(), "SGPR+ATT");
        assert_eq!(ablation.value_column(), "mean max F1");
        assert_eq!(
            ablation.grid()["SGPR+DIFF"]["mean max F1"],
            Value::Number(0.876)
        );
    }

    #[test]
    fn the_embedded_copy_matches_the_shared_file() {
        let Some(path) = semgraph::shared::shared_path_for_test("paper/tables.json") else {
            return;
        };
        let shared = std::fs::read_to_string(path).unwrap();
        assert_eq!(
            shared, PAPER_TABLES_JSON,
            "copy shared/paper/tables.json to semeval/data/paper_tables.json"
        );
    }
}
