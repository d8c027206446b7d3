//! A synthetic SemanticKITTI benchmark: a procedural semantic world along a trajectory, a
//! LiDAR model ray-cast against it, and sequences written in exactly the SemanticKITTI layout.
//!
//! The pipeline of the paper (graphs, networks, evaluation protocol) runs on the simulated
//! sequences unchanged; a user with the real dataset only points `--dataset` elsewhere.
//!
//! - [`Trajectory`]: the real KITTI ground-truth poses (with their calibration) or a built-in
//!   generated loop;
//! - [`World`]: roads, sidewalks, buildings, fences, vegetation, poles, signs, parked and
//!   moving vehicles and people, generated deterministically from the trajectory's geometry
//!   and a seed, so that a place looks the same whenever and from whichever direction it is
//!   revisited;
//! - [`LidarConfig`]: the sensor (HDL-64E by default, presets, or a JSON file);
//! - [`simulate_scan`]: ray casts one scan (parry3d BVH, analytic ground);
//! - [`predict_labels`]: corrupts labels the way a segmentation network does;
//! - [`simulate_sequence`]: writes a whole sequence, in parallel and resumably;
//! - [`render_bev`]: a bird's-eye PNG coloured by the SemanticKITTI colour map.
#![warn(missing_docs)]

mod error;
mod ground;
mod labels_noise;
mod lidar;
mod noise;
mod raycast;
mod render;
mod road;
mod scan;
mod sequence;
mod shapes;
mod trajectory;
mod world;

pub use error::{Error, Result};
pub use labels_noise::{PredictionConfig, predict_labels};
pub use lidar::LidarConfig;
pub use raycast::Scene;
pub use render::{BevOptions, render_bev, semantic_kitti_colour};
pub use scan::{SimulatedScan, simulate_scan};
pub use sequence::{SequenceOptions, SequenceReport, simulate_frame_scan, simulate_sequence};
pub use shapes::{Primitive, Shape};
pub use trajectory::{Trajectory, TrajectorySource};
pub use world::{World, WorldConfig};
