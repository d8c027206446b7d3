//! Loop-closure evaluation, light enough to score your own detector: precision-recall
//! curves with tied scores handled exactly, max F1 with its operating point, average
//! precision, ROC AUC, SSC's extended precision and the chance level of a pair set
//! ([`Evaluation`]); the online retrieval protocol, each query's best candidate among the
//! scans at least 50 frames back, with a random candidate's chance ([`retrieval`]); Scan
//! Context and Intensity Scan Context ([`ScanContext`]) and Semantic Scan Context
//! ([`SemanticScanContext`]) computed from scans; precision-recall figures ([`PrFigure`]);
//! and result tables beside the published numbers ([`table::Table`],
//! [`paper::PaperTables`], [`ssc_paper::SscTables`]).
//!
//! It depends on `semgraph` (scans, pairs) and plotters, not on the networks or the
//! simulator.
//!
//! # Example
//!
//! Your detector's scores on labelled pairs, beside the chance level of the pair set
//! (`examples/score_your_detector.rs` runs every protocol and draws the PR curves):
//!
//! ```
//! use semeval::{Evaluation, ScoredPair};
//!
//! let pair = |j, positive, score| ScoredPair { i: 0, j, positive, score };
//! let scored = [
//!     pair(80, true, 0.9),
//!     pair(90, true, 0.6),
//!     pair(300, false, 0.7),
//!     pair(400, false, 0.1),
//! ];
//! let e = Evaluation::new("my detector", &scored)?;
//! assert_eq!(e.chance.positive_share, 0.5);
//! let (f1, chance, ep) = (e.max_f1, e.chance.max_f1, e.extended_precision);
//! println!("max F1 {f1:.3} (chance {chance:.3}), EP {ep:.3}");
//! # Ok::<(), semeval::Error>(())
//! ```

pub mod ate;
mod descriptor_scoring;
mod error;
mod evaluation;
mod pair_frames;
pub mod paper;
mod plot;
mod precision_recall;
pub mod retrieval;
mod scan_context;
mod scores_file;
mod semantic_scan_context;
pub mod ssc_paper;
pub mod table;

pub use descriptor_scoring::{
    DescribeOptions, DescriptorConfig, Descriptors, PlaceDescriptor, describe_frames,
    describe_pair_frames, frame_seed, retrieve_descriptors, score_descriptor_pairs,
};
pub use error::{Error, Result};
pub use evaluation::{Chance, Evaluation, ScoredPair, check_classes, revisits_only};
pub use pair_frames::{FramePair, check_pair_frames, missing_frame, pair_frames};
pub use plot::{PrFigure, PrSeries};
pub use precision_recall::{PrCurve, PrPoint};
pub use scan_context::{Alignment, Channel, ScanContext, ScanContextConfig};
pub use scores_file::{SCORES_HEADER, read_scores, scores_from_csv, scores_to_csv, write_scores};
pub use semantic_scan_context::{PlanarPose, SemanticScanContext, SscConfig, SscGrid, SscMatch};
