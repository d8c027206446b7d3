//! Semantic registration (F-LOAM-style edge and plane features, dynamic classes removed,
//! same-label correspondences, class-weighted residuals), LiDAR odometry and pose-graph
//! optimisation.
//!
//! Not implemented yet: this crate only reserves its place in the workspace.
