//! Integration tests of semsim, one binary: files and resuming, the acceptance figures on
//! KITTI 00, revisits, predicted labels.

mod acceptance;
mod files;
mod predictions;
mod revisit;

use semsim::{LidarConfig, Trajectory, TrajectorySource};
use std::path::PathBuf;

/// `../shared` (or `$SEMLOOP_SHARED`), when it holds the KITTI poses.
pub fn shared_kitti() -> Option<PathBuf> {
    let root = std::env::var_os("SEMLOOP_SHARED").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"),
        PathBuf::from,
    );
    let kitti = root.join("kitti");
    if kitti.join("poses/00.txt").is_file() {
        Some(kitti)
    } else {
        eprintln!(
            "skipping the KITTI part: no {} (set SEMLOOP_SHARED)",
            kitti.display()
        );
        None
    }
}

/// KITTI 00 when `../shared` is there, else the generated loop "00".
pub fn sequence_00() -> Trajectory {
    let source = shared_kitti().map_or(TrajectorySource::Generated, TrajectorySource::Kitti);
    Trajectory::load(&source, "00").expect("trajectory 00")
}

/// A cheap sensor for tests: HDL-64E beams at a quarter of the azimuth resolution.
pub fn coarse_lidar() -> LidarConfig {
    LidarConfig {
        name: "hdl64-coarse".into(),
        azimuth_steps: 520,
        ..LidarConfig::hdl64()
    }
}
