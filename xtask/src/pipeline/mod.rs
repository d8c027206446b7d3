//! The paper's pipeline, one module per stage or table: check the input ([`validate`]),
//! prepare each sequence ([`prepare`]: simulate, pairs, [`graph_sets`], [`descriptors`]),
//! train every model ([`models`], [`train`]), score the networks ([`network_scores`]),
//! drive the odometry and loop-closure runs ([`trajectories`]), measure ([`measured`]) and
//! write the tables ([`tables`]), `results.json` ([`results`]),
//! the plots ([`plots`]) and the log ([`log`]); [`reproduce()`] runs them in order. The
//! single-list evaluation of `cargo xtask evaluate` is [`evaluate()`], and what a labelled
//! scan is made of, to compare simulated scans with real ones, is [`scan_stats`].

pub mod budget;
pub mod config;
pub mod descriptor_scorer;
pub mod descriptors;
pub mod evaluate;
pub mod graph_scorer;
pub mod graph_sets;
pub mod ground_truth;
mod keyframes;
pub mod log;
pub mod measured;
pub mod measured_retrieval;
pub mod models;
pub mod network;
pub mod network_scores;
pub mod plots;
pub mod prepare;
pub mod reproduce;
pub mod results;
pub mod scan_stats;
pub mod scores;
pub mod simulated_scans;
pub mod slam_output;
pub mod tables;
pub mod train;
pub mod trajectories;
pub mod validate;
pub mod vsg_scorer;
pub mod vsg_scores;

pub use budget::{Budget, TrajectoryBudget};
pub use config::{DataSource, ReleasedCheckpoint, ReproduceConfig, Split};
pub use descriptor_scorer::DescriptorScorer;
pub use evaluate::{
    Detector, Evaluated, EvaluationJob, Metrics, RetrievalMetrics, Target, evaluate,
    write_evaluation,
};
pub use graph_scorer::GraphScorer;
pub use ground_truth::{GroundTruth, write_trajectory};
pub use network::{NetworkScorer, frame_input, load_model};
pub use reproduce::{Reproduction, reproduce, shared_released};
pub use simulated_scans::SimulatedScans;
pub use train::validation_metric;
pub use vsg_scorer::{VSG_SCORE_THRESHOLD, VsgScorer, vsg_loop_search, vsg_slam_config};

/// Progress of a stage: `(stage, done, total)`.
pub type Progress<'a> = &'a (dyn Fn(&str, usize, usize) + Sync);
