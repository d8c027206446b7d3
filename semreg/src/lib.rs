//! Semantic registration, LiDAR odometry, pose-graph optimisation and the loop-closing run of
//! Yang et al., "LiDAR Loop Closure Detection using Semantic Graphs with Graph Attention
//! Networks" (its enhanced F-LOAM front-end and ISC-LOAM-style back-end).
//!
//! The pipeline, in the order a scan meets it:
//! - [`ClassPolicy`]: drop moving and dynamic classes, give each point a matching label and
//!   each label a residual weight (or, for the F-LOAM-like variant, none of that);
//! - [`split_rings`] and [`extract_features`]: rings from vertical angles, F-LOAM edge and
//!   surface features;
//! - [`deskewed`]: the features moved to the scan's timestamp under constant velocity;
//! - [`register`]: same-label point-to-line / point-to-plane Gauss-Newton over SE(3) with a
//!   Huber kernel, and its [`Fitness`];
//! - [`Odometry`]: scan-to-map odometry on a [`LocalMap`];
//! - [`PoseGraph`] and [`optimize`]: sparse Levenberg-Marquardt with robust loop edges;
//!   [`g2o`] files;
//! - [`Slam`]: keyframes, loop candidates scored by a [`LoopScorer`], verified and closed;
//! - [`ScanSource`]: where the scans come from ([`DatasetScans`] for a folder);
//! - [`run_odometry`], [`run_slam`], [`run_slam_on`]: whole runs over a source (or scans as
//!   they come), timed.
//!
//! # Example
//!
//! Semantic odometry over a SemanticKITTI sequence folder (`examples/odometry_and_slam.rs`
//! adds loop-closing SLAM with a detector of your own):
//!
//! ```no_run
//! use semgraph::ClassMap;
//! use semgraph::dataset::SequenceDir;
//! use semreg::{ClassPolicy, DatasetScans, OdometryConfig, SemanticConfig, run_odometry};
//!
//! let scans = DatasetScans::new(SequenceDir::new("dataset".as_ref(), "00"), None, true)?;
//! let policy = ClassPolicy::semantic(&ClassMap::semantic_kitti(), &SemanticConfig::default())?;
//! let run = run_odometry(&scans, OdometryConfig::default(), policy, &mut |_frame| {})?;
//! println!("{} poses at {:.1} scans/s", run.poses.len(), run.scans_per_second());
//! # Ok::<(), semreg::Error>(())
//! ```

mod cloud;
mod correspondence;
mod deskew;
mod eigen3;
mod error;
mod features;
mod fitness;
pub mod g2o;
mod local_map;
mod loop_closure;
pub mod math;
mod odometry;
mod optimizer;
mod pose_graph;
mod registration;
mod rings;
mod robust;
mod run;
mod semantics;
mod slam;
mod source;
mod uncertainty;

pub use cloud::LabelledCloud;
pub use correspondence::{LabelIndex, Line, Plane, fit_line, fit_plane};
pub use deskew::{Deskew, deskewed};
pub use error::{Error, Result};
pub use features::{FeatureConfig, Features, extract_features};
pub use fitness::{Fitness, FitnessThresholds};
pub use local_map::{LocalMap, LocalMapConfig};
pub use loop_closure::{
    LoopClosureConfig, LoopConstraint, LoopScorer, best_candidates, loop_candidates,
};
pub use odometry::{Odometry, OdometryConfig, OdometryStep, scan_features};
pub use optimizer::{OptimizationReport, OptimizerConfig, optimize};
pub use pose_graph::{EdgeKind, PoseEdge, PoseGraph, information};
pub use registration::{Registration, RegistrationConfig, Target, register};
pub use rings::{BeamLayout, RangeLimits, Rings, split_rings};
pub use robust::RobustKernel;
pub use run::{OdometryRun, SlamRun, run_odometry, run_slam, run_slam_on};
pub use semantics::{ClassPolicy, SemanticConfig};
pub use slam::{Slam, SlamConfig, SlamResult, SlamStep};
pub use source::{DatasetScans, ScanSource};
pub use uncertainty::PoseUncertainty;
