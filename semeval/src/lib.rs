//! Loop-closure evaluation: precision-recall curves, maximum F1 and average precision over
//! scored revisit / non-revisit pairs, as in the paper's tables.
#![warn(missing_docs)]

mod precision_recall;

pub use precision_recall::{PrCurve, PrPoint};
