//! Scans straight from the simulator, frame by frame, for `odometry` and `slam --simulate`:
//! a KITTI-length sequence needs no disk (a stride-1 HDL-64E scan is about 2.5 MB).

use semgraph::LabelledScan;
use semgraph::math::Iso3;
use semreg::ScanSource;
use semsim::{LidarConfig, Trajectory, World, WorldConfig, simulate_frame_scan};

/// The scans `cargo xtask simulate` would write for a trajectory, produced on demand.
pub struct SimulatedScans {
    world: World,
    lidar: LidarConfig,
    lidar_poses: Vec<Iso3>,
    frames: Vec<usize>,
}

impl SimulatedScans {
    /// The world of `trajectory` (built once; seeded by `world.seed`) seen by `lidar` at
    /// each of `frames` (each must be a frame of the trajectory).
    pub fn new(
        trajectory: &Trajectory,
        lidar: LidarConfig,
        world: WorldConfig,
        frames: Vec<usize>,
    ) -> SimulatedScans {
        let lidar_poses = trajectory.lidar_poses();
        SimulatedScans {
            world: World::new(&lidar_poses, lidar.mount_height, world),
            lidar,
            lidar_poses,
            frames,
        }
    }
}

impl ScanSource for SimulatedScans {
    fn frames(&self) -> &[usize] {
        &self.frames
    }

    fn scan(&self, frame: usize) -> semreg::Result<LabelledScan> {
        let pose = self.lidar_poses.get(frame).ok_or_else(|| semreg::Error::Invalid {
            context: "simulated scans".into(),
            reason: format!("frame {frame} of {} poses", self.lidar_poses.len()),
        })?;
        let sim = simulate_frame_scan(&self.world, &self.lidar, pose, frame);
        Ok(LabelledScan {
            scan: sim.scan,
            labels: sim.labels,
            dropped_non_finite: 0,
        })
    }
}
