//! Scans straight from the simulator, frame by frame, for odometry and SLAM: a KITTI-length
//! sequence needs no disk (a stride-1 HDL-64E scan is about 2.5 MB).

use super::ground_truth::GroundTruth;
use semgraph::LabelledScan;
use semreg::ScanSource;
use semsim::{FrameSimulator, SequenceOptions, Trajectory};

/// The scans `cargo xtask simulate` would write for a trajectory, produced on demand.
pub struct SimulatedScans {
    simulator: FrameSimulator,
    frames: Vec<usize>,
    truth: GroundTruth,
}

impl SimulatedScans {
    /// The frames of `trajectory` chosen by `options` (its frame range and stride; the
    /// world, sensor, body motion and phenomena as `simulate_sequence` takes them).
    ///
    /// # Errors
    /// Invalid options, an empty trajectory, or no frame in the range.
    pub fn new(trajectory: &Trajectory, options: &SequenceOptions) -> anyhow::Result<Self> {
        let simulator = FrameSimulator::new(trajectory, options)?;
        let frames = options.frame_list(trajectory.len());
        if frames.is_empty() {
            anyhow::bail!(
                "frames {:?}: {} has {} poses",
                options.frames,
                trajectory.name,
                trajectory.len()
            );
        }
        let sensor: Vec<_> = frames.iter().map(|&f| simulator.sensor_pose(f)).collect();
        let truth = GroundTruth::of_lidar_poses(&sensor, trajectory.tr);
        Ok(SimulatedScans {
            simulator,
            frames,
            truth,
        })
    }

    /// The ground truth of the frames: the sensor's pose at each scan's timestamp, as
    /// `poses.txt` of the simulated sequence holds it.
    pub fn ground_truth(&self) -> &GroundTruth {
        &self.truth
    }
}

impl ScanSource for SimulatedScans {
    fn frames(&self) -> &[usize] {
        &self.frames
    }

    fn scan(&self, frame: usize) -> semreg::Result<LabelledScan> {
        if frame >= self.simulator.len() {
            return Err(semreg::Error::Invalid {
                context: "simulated scans".into(),
                reason: format!("frame {frame} of {} poses", self.simulator.len()),
            });
        }
        let sim = self.simulator.scan(frame);
        Ok(LabelledScan {
            scan: sim.scan,
            labels: sim.labels,
            dropped_non_finite: 0,
        })
    }
}
