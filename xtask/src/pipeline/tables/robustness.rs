//! Table 2: max F1 with every test scan rotated by a random yaw in +-30 degrees, and with a
//! random 30 degree sector removed, per sequence and mean, with the CMP column (the
//! perturbed mean minus the unperturbed one).

use super::super::measured::{Measured, Protocol};
use super::max_f1::{Metric, per_sequence_table};
use semeval::table::{Grid, Table};

/// The robustness table of one perturbation: `rows` are (row name, method id of the
/// perturbed scores), `base` is table 1 (for CMP).
pub fn robustness_table(
    title: &str,
    measured: &Measured,
    rows: &[(String, String)],
    paper: &Grid,
    base: &Table,
) -> Table {
    let mut t = per_sequence_table(
        title,
        measured,
        rows,
        Protocol::Standard,
        Metric::MaxF1,
        Some(paper),
    );
    t.push_difference_column("CMP", "mean", base);
    t
}
