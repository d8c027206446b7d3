//! Loop-closure evaluation: precision-recall curves, maximum F1 and average precision over
//! scored revisit / non-revisit pairs, and the paper's protocol on whole sequences.
#![warn(missing_docs)]

pub mod ate;
mod error;
mod precision_recall;
pub mod protocol;
pub mod reproduce;

pub use error::{Error, Result};
pub use precision_recall::{PrCurve, PrPoint};
pub use protocol::PairEvaluation;
