//! A simulated sequence frame by frame, without writing it: for pipelines that consume
//! scans as they come (a KITTI-length HDL-64E sequence is over 10 GB on disk).

use crate::body::SensorPath;
use crate::noise::mix;
use crate::scan::{SimulatedScan, simulate_scan, simulate_sweep};
use crate::sequence::SequenceOptions;
use crate::trajectory::Trajectory;
use crate::world::World;
use crate::{Error, Result};
use semgraph::math::Iso3;

/// The world, sensor path and sensor of a sequence: each frame's scan exactly as
/// [`simulate_sequence`](crate::simulate_sequence) writes it, on demand.
pub struct FrameSimulator {
    world: World,
    path: SensorPath,
    options: SequenceOptions,
}

impl FrameSimulator {
    /// Builds the world along `trajectory` with `options` (the world, sensor, body motion
    /// and phenomena; the output folder, stride and frame range are not used).
    ///
    /// # Errors
    /// [`Error::Config`] when the sensor or world options are invalid; [`Error::Trajectory`]
    /// when the trajectory has no poses.
    pub fn new(trajectory: &Trajectory, options: &SequenceOptions) -> Result<FrameSimulator> {
        options
            .lidar
            .validate()
            .map_err(|reason| Error::config("lidar", reason))?;
        options
            .world
            .validate()
            .map_err(|reason| Error::config("world", reason))?;
        if trajectory.is_empty() {
            return Err(Error::trajectory(&trajectory.name, "no poses"));
        }
        let path = SensorPath::new(
            trajectory,
            &options.body_motion,
            mix(options.world.seed ^ 0xb0d1),
        );
        let world = World::new(
            &trajectory.lidar_poses(),
            options.lidar.mount_height,
            options.world.clone(),
        );
        Ok(FrameSimulator {
            world,
            path,
            options: options.clone(),
        })
    }

    /// Number of frames (poses of the trajectory).
    pub fn len(&self) -> usize {
        self.path.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.path.is_empty()
    }

    /// The LiDAR pose at frame `frame`'s timestamp (the ground truth of `poses.txt`, in
    /// the LiDAR frame).
    pub fn sensor_pose(&self, frame: usize) -> Iso3 {
        self.path.frame_pose(frame)
    }

    /// The scan of frame `frame`, not deskewed (as KITTI's).
    pub fn scan(&self, frame: usize) -> SimulatedScan {
        let seed = self.options.world.seed;
        simulate_sweep(
            &self.world,
            &self.options.lidar,
            &self.path,
            frame,
            mix(seed ^ 0x5ca9) ^ frame as u64,
        )
    }

    /// The scan of frame `frame` as a sensor standing still at [`FrameSimulator::sensor_pose`]
    /// would take it, every column from that pose at the frame's time: the points of a map
    /// built from scans (KITTI-360's annotated windows), free of motion distortion. Its
    /// noise has a seed of its own, apart from [`FrameSimulator::scan`]'s.
    pub fn scan_at_rest(&self, frame: usize) -> SimulatedScan {
        simulate_scan(
            &self.world,
            &self.options.lidar,
            &self.sensor_pose(frame),
            SensorPath::frame_time(frame) as f32,
            mix(self.options.world.seed ^ 0x7e57) ^ frame as u64,
        )
    }
}
