//! A synthetic SemanticKITTI benchmark: a procedural semantic world along a trajectory, a
//! LiDAR model ray-cast against it, and sequences written in exactly the SemanticKITTI layout.
//!
//! The pipeline of the paper (graphs, networks, evaluation protocol) runs on the simulated
//! sequences unchanged; a user with the real dataset only points `--dataset` elsewhere.
//!
//! - [`Trajectory`]: the real KITTI ground-truth poses (with their calibration, their heights
//!   levelled where the drive passes a place twice) or a built-in generated drive through a
//!   street grid;
//! - [`World`]: roads, sidewalks, buildings, fences, vegetation, poles, signs, parked and
//!   moving vehicles and people, generated deterministically from the trajectory's geometry
//!   and a seed, so that a place looks the same from whichever direction it is revisited,
//!   except for what changes with time (parked cars come and go, traffic moves);
//! - [`LidarConfig`]: the sensor (HDL-64E by default, presets, or a JSON file);
//! - [`SensorPath`]: the sensor's pose at any time, with the car's body motion;
//! - [`simulate_sweep`], [`simulate_scan`]: ray cast one scan (azimuth sectors, analytic
//!   shapes and ground);
//! - [`predict_labels`]: corrupts labels the way a segmentation network does;
//! - [`simulate_sequence`]: writes a whole sequence, in parallel and resumably;
//!   [`FrameSimulator`] gives its scans one by one without writing them;
//! - [`simulate_kitti360`]: writes a drive in the KITTI-360 layout, annotated windows
//!   included;
//! - [`render_bev`]: a bird's-eye PNG coloured by the SemanticKITTI colour map.
//!
//! The phenomena of real scans that make place recognition and odometry hard are modelled,
//! each with a switch ([`Phenomenon`]) and parameters whose doc comments give their source:
//! motion distortion ([`MotionDistortion`]), body motion ([`BodyMotion`]), signal-driven ray
//! drop and noise ([`RayDrop`]), physical remission ([`Remission`]), porous foliage
//! ([`PorousVegetation`]), parked cars that come and go ([`ParkedCars`]), repeated houses and
//! trees ([`Repetition`]) and terrain ([`Terrain`]).
//!
//! # Example
//!
//! One VLP-16 scan of the generated drive (`examples/vlp16_sequence.rs` writes a whole
//! sequence in the SemanticKITTI layout):
//!
//! ```
//! use semsim::{FrameSimulator, LidarConfig, SequenceOptions, Trajectory};
//!
//! let options = SequenceOptions {
//!     lidar: LidarConfig::vlp16(),
//!     ..SequenceOptions::new("unused", "00")
//! };
//! let simulator = FrameSimulator::new(&Trajectory::generated("00"), &options)?;
//! let scan = simulator.scan(0);
//! assert!(scan.scan.len() > 10_000);
//! assert_eq!(scan.labels.len(), scan.scan.len());
//! # Ok::<(), semsim::Error>(())
//! ```

mod body;
mod classes;
mod error;
mod frames;
mod ground;
mod kitti360;
mod labels_noise;
mod lidar;
mod noise;
mod phenomena;
mod raycast;
mod render;
mod returns;
mod road;
mod scan;
mod sectors;
mod sequence;
mod shapes;
mod sweep;
mod trajectory;
mod world;

pub use body::{BodyMotion, FRAME_RATE, SensorPath};
pub use error::{Error, Result};
pub use frames::FrameSimulator;
pub use kitti360::{
    Kitti360Options, Kitti360Report, kitti360_class, simulate_kitti360, simulator_calibration,
};
pub use labels_noise::{PredictionConfig, predict_labels};
pub use lidar::LidarConfig;
pub use phenomena::Phenomenon;
pub use raycast::{Hit, Scene};
pub use render::{BevOptions, MAX_BEV_SIDE, render_bev, semantic_kitti_colour};
pub use returns::{RayDrop, Remission};
pub use scan::{SimulatedScan, simulate_scan, simulate_sweep};
pub use sequence::{
    PREDICTIONS_DIR, SequenceOptions, SequenceReport, check_sequence_settings, simulate_sequence,
};
pub use shapes::{Primitive, Shape, Span, Surface};
pub use sweep::{MotionDistortion, SweepTimestamp};
pub use trajectory::{Trajectory, TrajectorySource};
pub use world::{ParkedCars, PorousVegetation, Repetition, Terrain, World, WorldConfig};
