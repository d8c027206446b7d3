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
#![warn(missing_docs)]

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
