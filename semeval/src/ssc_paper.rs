//! SSC's published numbers (Li et al., IROS 2021, Table I; `data/ssc_tables.json`): max F1
//! and extended precision of nine methods on real SemanticKITTI under SSC's pair protocol,
//! embedded as data, the facts the true-loop tables are set beside.

use crate::paper::PaperTable;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// The embedded JSON.
pub const SSC_TABLES_JSON: &str = include_str!("../data/ssc_tables.json");

/// Table I of the SSC paper.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SscTables {
    /// Where the numbers come from, and how the rows are named here.
    pub source: String,
    /// Max F1 per sequence and mean, per method.
    pub max_f1: PaperTable,
    /// Extended precision per sequence and mean, per method.
    pub extended_precision: PaperTable,
}

impl SscTables {
    /// The embedded tables, parsed and checked.
    ///
    /// # Errors
    /// [`Error::Json`] if the embedded data does not parse or a row does not have one value
    /// per column.
    pub fn embedded() -> Result<SscTables> {
        let error = |reason: String| Error::Json {
            context: "embedded SSC tables (semeval/data/ssc_tables.json)".into(),
            reason,
        };
        let tables: SscTables =
            serde_json::from_str(SSC_TABLES_JSON).map_err(|e| error(e.to_string()))?;
        for (name, table) in [
            ("max_f1", &tables.max_f1),
            ("extended_precision", &tables.extended_precision),
        ] {
            if let Some((row, v)) = table
                .rows
                .iter()
                .find(|(_, v)| v.len() != table.columns.len())
            {
                return Err(error(format!(
                    "{name}.{row}: {} values for {} columns",
                    v.len(),
                    table.columns.len()
                )));
            }
        }
        Ok(tables)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_published_means_are_the_means_of_the_sequences() {
        let tables = SscTables::embedded().unwrap();
        assert_eq!(tables.max_f1.value("SSC", "mean"), Some(0.932));
        assert_eq!(tables.extended_precision.value("SC", "08"), Some(0.569));
        for table in [&tables.max_f1, &tables.extended_precision] {
            for (row, values) in &table.rows {
                let (mean, sequences) = values.split_last().unwrap();
                let computed = sequences.iter().sum::<f64>() / sequences.len() as f64;
                // Published to three decimals.
                assert!(
                    (computed - mean).abs() <= 0.0011,
                    "{row}: {computed} against {mean}"
                );
            }
        }
    }
}
