//! Integration tests of semsim, one binary: files and resuming, the acceptance figures on
//! KITTI 00, revisits, predicted labels, the KITTI-360 layout.

mod acceptance;
mod files;
mod kitti360;
mod levelling;
mod predictions;
mod revisit;

use semsim::{
    LidarConfig, SensorPath, SequenceOptions, SimulatedScan, Trajectory, TrajectorySource, World,
    simulate_sweep,
};
use std::path::PathBuf;

/// `../shared` (or `$SEMLOOP_SHARED`), when it holds the KITTI poses.
pub fn shared_kitti() -> Option<PathBuf> {
    semgraph::shared::shared_path_for_test("kitti/poses/00.txt")
        .map(|_| semgraph::shared::shared_dir().join("kitti"))
}

/// KITTI 00 when `../shared` is there, else the generated loop "00".
pub fn sequence_00() -> Trajectory {
    kitti_00().unwrap_or_else(|| Trajectory::generated("00"))
}

/// The KITTI 00 ground truth, on which the acceptance figures are defined; `None` (with a
/// message) when `../shared` is absent. The generated loops are not held to those figures.
pub fn kitti_00() -> Option<Trajectory> {
    let kitti = shared_kitti()?;
    Some(Trajectory::load(&TrajectorySource::Kitti(kitti), "00").expect("trajectory 00"))
}

/// A cheap sensor for tests: HDL-64E beams at a quarter of the azimuth resolution.
pub fn coarse_lidar() -> LidarConfig {
    LidarConfig {
        name: "hdl64-coarse".into(),
        azimuth_steps: 520,
        ..LidarConfig::hdl64()
    }
}

/// A trajectory's world and sensor path with the default options (every phenomenon on), as
/// `simulate_sequence` sets them up.
pub struct Simulation {
    /// The world.
    pub world: World,
    /// The sensor.
    pub lidar: LidarConfig,
    /// The sensor's path.
    pub path: SensorPath,
}

impl Simulation {
    /// The simulation of `trajectory` with `lidar` and the default options otherwise.
    pub fn new(trajectory: &Trajectory, lidar: LidarConfig) -> Simulation {
        let options = SequenceOptions::new("unused", "00");
        let poses = trajectory.lidar_poses();
        Simulation {
            world: World::new(&poses, lidar.mount_height, options.world.clone()),
            path: SensorPath::new(trajectory, &options.body_motion, 0),
            lidar,
        }
    }

    /// The scan of `frame`.
    pub fn scan(&self, frame: usize) -> SimulatedScan {
        simulate_sweep(&self.world, &self.lidar, &self.path, frame, frame as u64)
    }
}
