//! Result tables with the measured value ("ours") beside the paper's, rendered as Markdown
//! and JSON. One type serves every table: max F1 per sequence, robustness with its CMP
//! column, ablations, model size and speed, trajectory errors.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write;

/// The conventional name of the chance-level row (or column): what a constant score gets.
pub const CHANCE: &str = "chance";

/// A table value: a number, or text (a check mark, a size such as `426KB`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Value {
    /// A number, printed with its column's decimals.
    Number(f64),
    /// Text, printed as it is.
    Text(String),
}

impl Value {
    /// The number, if this is one.
    pub fn number(&self) -> Option<f64> {
        match self {
            Value::Number(v) => Some(*v),
            Value::Text(_) => None,
        }
    }
}

impl From<f64> for Value {
    fn from(v: f64) -> Self {
        Value::Number(v)
    }
}

impl From<usize> for Value {
    fn from(v: usize) -> Self {
        Value::Number(v as f64)
    }
}

impl From<&str> for Value {
    fn from(v: &str) -> Self {
        Value::Text(v.to_string())
    }
}

impl From<String> for Value {
    fn from(v: String) -> Self {
        Value::Text(v)
    }
}

/// Values by row and column name: how the paper's tables are handed to [`Table::fill_paper`].
pub type Grid = BTreeMap<String, BTreeMap<String, Value>>;

/// One cell: the measured value and the paper's.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Measured here.
    pub ours: Option<Value>,
    /// Published in the paper.
    pub paper: Option<Value>,
}

/// A column of a table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Column {
    /// Header, e.g. a sequence `08`, `mean`, `CMP`.
    pub name: String,
    /// Whether the paper's values get a sub-column beside ours (when there are any).
    pub compared: bool,
    /// Decimals of the numbers.
    pub decimals: usize,
}

impl Column {
    /// A column of measured values beside the paper's, with 3 decimals.
    pub fn compared(name: &str) -> Column {
        Column {
            name: name.to_string(),
            compared: true,
            decimals: 3,
        }
    }

    /// A column of one value per row (a setting, a check mark), no paper sub-column.
    pub fn plain(name: &str) -> Column {
        Column {
            compared: false,
            ..Column::compared(name)
        }
    }

    /// The same column with `decimals` decimals.
    pub fn with_decimals(mut self, decimals: usize) -> Column {
        self.decimals = decimals;
        self
    }
}

/// A row: a method, an ablation setting, a node count.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Row header.
    pub name: String,
    /// Cells by column name.
    pub cells: BTreeMap<String, Cell>,
}

/// A result table: rows in the order they were first set, columns in the order pushed.
///
/// ```
/// use semeval::table::{Column, Table, CHANCE};
/// let mut t = Table::new("Max F1", "method");
/// t.push_column(Column::compared("08"));
/// t.set_ours("Ours", "08", 0.9);
/// t.set_paper("Ours", "08", 0.923);
/// t.set_ours(CHANCE, "08", 0.667);
/// t.push_mean_column("mean", &["08"]);
/// let md = t.to_markdown();
/// assert!(md.contains("| Ours | 0.900 | 0.923 | 0.900 | 0.923 |"), "{md}");
/// assert_eq!(t.measured_values("max_f1")["max_f1.chance.mean"], 0.667);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Caption.
    pub title: String,
    /// Header of the row-name column.
    pub row_header: String,
    /// Columns, left to right.
    pub columns: Vec<Column>,
    /// Rows, top to bottom.
    pub rows: Vec<Row>,
    /// Lines printed under the table (protocol, what is not measured, the paper's remarks).
    pub notes: Vec<String>,
}

impl Table {
    /// An empty table.
    pub fn new(title: &str, row_header: &str) -> Table {
        Table {
            title: title.to_string(),
            row_header: row_header.to_string(),
            columns: Vec::new(),
            rows: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// Appends a column (a column of that name already there is replaced in place).
    pub fn push_column(&mut self, column: Column) {
        match self.columns.iter_mut().find(|c| c.name == column.name) {
            Some(existing) => *existing = column,
            None => self.columns.push(column),
        }
    }

    /// Appends a note.
    pub fn push_note(&mut self, note: impl Into<String>) {
        self.notes.push(note.into());
    }

    /// The row `name`, appended (empty) when it is not there yet.
    pub fn row_mut(&mut self, name: &str) -> &mut Row {
        let index = match self.rows.iter().position(|r| r.name == name) {
            Some(index) => index,
            None => {
                self.rows.push(Row {
                    name: name.to_string(),
                    cells: BTreeMap::new(),
                });
                self.rows.len() - 1
            }
        };
        &mut self.rows[index]
    }

    /// The cell at `row`, `column`.
    pub fn cell(&self, row: &str, column: &str) -> Option<&Cell> {
        self.rows.iter().find(|r| r.name == row)?.cells.get(column)
    }

    /// Sets the measured value of a cell (creating the row).
    pub fn set_ours(&mut self, row: &str, column: &str, value: impl Into<Value>) {
        let cell = self
            .row_mut(row)
            .cells
            .entry(column.to_string())
            .or_default();
        cell.ours = Some(value.into());
    }

    /// Sets the paper's value of a cell (creating the row).
    pub fn set_paper(&mut self, row: &str, column: &str, value: impl Into<Value>) {
        let cell = self
            .row_mut(row)
            .cells
            .entry(column.to_string())
            .or_default();
        cell.paper = Some(value.into());
    }

    /// Copies the paper's values into every cell whose row and column the table already has.
    pub fn fill_paper(&mut self, paper: &Grid) {
        let columns: Vec<String> = self.columns.iter().map(|c| c.name.clone()).collect();
        for row in &mut self.rows {
            let Some(values) = paper.get(&row.name) else {
                continue;
            };
            for column in &columns {
                if let Some(value) = values.get(column) {
                    row.cells.entry(column.clone()).or_default().paper = Some(value.clone());
                }
            }
        }
    }

    /// Appends a compared column `name` holding, per row, the mean of the numbers of the
    /// columns `over`, for ours and for the paper separately; a mean is left out where one of
    /// those cells has no number, so both means always cover the same columns.
    pub fn push_mean_column(&mut self, name: &str, over: &[&str]) {
        self.push_column(Column::compared(name));
        for row in &mut self.rows {
            let mean_of = |pick: fn(&Cell) -> &Option<Value>| {
                let values: Option<Vec<f64>> = over
                    .iter()
                    .map(|c| {
                        row.cells
                            .get(*c)
                            .and_then(|cell| pick(cell).as_ref()?.number())
                    })
                    .collect();
                values
                    .filter(|v| !v.is_empty())
                    .map(|v| v.iter().sum::<f64>() / v.len() as f64)
            };
            let cell = Cell {
                ours: mean_of(|c| &c.ours).map(Value::Number),
                paper: mean_of(|c| &c.paper).map(Value::Number),
            };
            row.cells.insert(name.to_string(), cell);
        }
    }

    /// Appends a compared column `name` holding, per row, this table's `column` minus the
    /// same cell of `reference` (ours and paper separately): the paper's CMP column is the
    /// `mean` of a perturbed table minus the `mean` of the unperturbed one.
    pub fn push_difference_column(&mut self, name: &str, column: &str, reference: &Table) {
        self.push_column(Column::compared(name));
        for row in &mut self.rows {
            let theirs = reference.cell(&row.name, column);
            let ours = row.cells.get(column);
            let difference = |pick: fn(&Cell) -> &Option<Value>| {
                let a = pick(ours?).as_ref()?.number()?;
                let b = pick(theirs?).as_ref()?.number()?;
                Some(Value::Number(a - b))
            };
            let cell = Cell {
                ours: difference(|c| &c.ours),
                paper: difference(|c| &c.paper),
            };
            row.cells.insert(name.to_string(), cell);
        }
    }

    /// Every measured number as `prefix.row.column` (stable keys for a results file).
    pub fn measured_values(&self, prefix: &str) -> BTreeMap<String, f64> {
        let mut out = BTreeMap::new();
        for row in &self.rows {
            for (column, cell) in &row.cells {
                if let Some(v) = cell.ours.as_ref().and_then(Value::number) {
                    out.insert(format!("{prefix}.{}.{column}", row.name), v);
                }
            }
        }
        out
    }

    /// The table as pretty-printed JSON.
    ///
    /// # Errors
    /// [`Error::Json`] if serialisation fails (a non-finite number is written as `null`).
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self).map_err(|e| Error::Json {
            context: format!("table `{}`", self.title),
            reason: e.to_string(),
        })
    }

    /// The table as Markdown: a `###` caption, a header with `ours` / `paper` sub-columns for
    /// compared columns that have paper values, `-` for an empty cell, the notes below.
    pub fn to_markdown(&self) -> String {
        let layout: Vec<(&Column, bool)> = self
            .columns
            .iter()
            .map(|c| {
                let with_paper = c.compared
                    && self.rows.iter().any(|r| {
                        r.cells
                            .get(&c.name)
                            .is_some_and(|cell| cell.paper.is_some())
                    });
                (c, with_paper)
            })
            .collect();
        let mut header = vec![escape(&self.row_header)];
        for (c, with_paper) in &layout {
            if *with_paper {
                header.push(format!("{} ours", escape(&c.name)));
                header.push(format!("{} paper", escape(&c.name)));
            } else {
                header.push(escape(&c.name));
            }
        }
        let mut md = format!("### {}\n\n", self.title);
        let _ = writeln!(md, "| {} |", header.join(" | "));
        let rule: Vec<&str> = header.iter().map(|_| "---").collect();
        let _ = writeln!(md, "| {} |", rule.join(" | "));
        for row in &self.rows {
            let mut line = vec![escape(&row.name)];
            for (c, with_paper) in &layout {
                let cell = row.cells.get(&c.name);
                line.push(render(cell.and_then(|x| x.ours.as_ref()), c.decimals));
                if *with_paper {
                    line.push(render(cell.and_then(|x| x.paper.as_ref()), c.decimals));
                }
            }
            let _ = writeln!(md, "| {} |", line.join(" | "));
        }
        if !self.notes.is_empty() {
            md.push('\n');
            for note in &self.notes {
                let _ = writeln!(md, "{note}");
            }
        }
        md
    }
}

/// A cell's text: a number with `decimals`, text as it is, `-` for nothing.
fn render(value: Option<&Value>, decimals: usize) -> String {
    match value {
        Some(Value::Number(v)) => format!("{v:.decimals$}"),
        Some(Value::Text(t)) => escape(t),
        None => "-".to_string(),
    }
}

/// Escapes the Markdown cell separator.
fn escape(text: &str) -> String {
    text.replace('|', "\\|")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two sequences of two methods, a chance row, the mean, the paper beside.
    fn max_f1_table() -> Table {
        let mut t = Table::new("Max F1", "method");
        for s in ["00", "08"] {
            t.push_column(Column::compared(s));
        }
        t.set_ours("Ours", "00", 0.9);
        t.set_ours("Ours", "08", 0.8);
        t.set_ours("SC", "00", 0.5);
        t.set_ours(CHANCE, "00", 0.6);
        t.set_ours(CHANCE, "08", 0.7);
        let mut paper = Grid::new();
        paper
            .entry("Ours".into())
            .or_default()
            .insert("00".into(), 0.935.into());
        paper
            .entry("Ours".into())
            .or_default()
            .insert("08".into(), 0.923.into());
        paper
            .entry("SC".into())
            .or_default()
            .insert("08".into(), 0.171.into());
        paper
            .entry("SGPR".into())
            .or_default()
            .insert("08".into(), 0.731.into());
        t.fill_paper(&paper);
        t.push_mean_column("mean", &["00", "08"]);
        t
    }

    #[test]
    fn markdown_puts_ours_beside_the_paper_with_a_mean_and_chance() {
        let md = max_f1_table().to_markdown();
        let expected = "### Max F1\n\n\
            | method | 00 ours | 00 paper | 08 ours | 08 paper | mean ours | mean paper |\n\
            | --- | --- | --- | --- | --- | --- | --- |\n\
            | Ours | 0.900 | 0.935 | 0.800 | 0.923 | 0.850 | 0.929 |\n\
            | SC | 0.500 | - | - | 0.171 | - | - |\n\
            | chance | 0.600 | - | 0.700 | - | 0.650 | - |\n";
        assert_eq!(md, expected);
    }

    #[test]
    fn cmp_is_the_perturbed_mean_minus_the_unperturbed() {
        let base = max_f1_table();
        let mut rotated = Table::new("Rotation", "method");
        rotated.push_column(Column::compared("mean"));
        rotated.set_ours("Ours", "mean", 0.8);
        rotated.set_paper("Ours", "mean", 0.919);
        rotated.set_ours("SC", "mean", 0.3);
        rotated.push_difference_column("CMP", "mean", &base);
        let cmp = rotated.cell("Ours", "CMP").unwrap();
        assert!((cmp.ours.as_ref().unwrap().number().unwrap() - -0.05).abs() < 1e-12);
        assert!((cmp.paper.as_ref().unwrap().number().unwrap() - (0.919 - 0.929)).abs() < 1e-12);
        // SC has no unperturbed mean (08 missing): no CMP.
        assert_eq!(rotated.cell("SC", "CMP"), Some(&Cell::default()));
        assert!(
            rotated
                .to_markdown()
                .contains("| Ours | 0.800 | 0.919 | -0.050 | -0.010 |")
        );
    }

    #[test]
    fn plain_text_columns_decimals_notes_and_escapes() {
        let mut t = Table::new("Model size", "model");
        t.push_column(Column::plain("GAT"));
        t.push_column(Column::compared("size (bytes)").with_decimals(0));
        t.set_ours("Ours", "GAT", "yes");
        t.set_ours("Ours", "size (bytes)", 425_984usize);
        t.set_paper("Ours", "size (bytes)", "426KB");
        t.set_ours("a|b", "GAT", "no");
        t.push_note("Speed: about 73 Hz in the paper.");
        let md = t.to_markdown();
        assert!(
            md.contains("| model | GAT | size (bytes) ours | size (bytes) paper |"),
            "{md}"
        );
        assert!(md.contains("| Ours | yes | 425984 | 426KB |"), "{md}");
        assert!(md.contains("| a\\|b | no | - | - |"), "{md}");
        assert!(md.ends_with("\nSpeed: about 73 Hz in the paper.\n"), "{md}");
    }

    #[test]
    fn json_round_trips_and_measured_values_have_stable_keys() {
        let t = max_f1_table();
        let back: Table = serde_json::from_str(&t.to_json().unwrap()).unwrap();
        assert_eq!(back, t);
        let values = t.measured_values("max_f1");
        assert_eq!(values["max_f1.Ours.08"], 0.8);
        assert!((values["max_f1.chance.mean"] - 0.65).abs() < 1e-12);
        assert!(!values.contains_key("max_f1.SC.mean"));
        assert_eq!(values.len(), 7);
    }
}
