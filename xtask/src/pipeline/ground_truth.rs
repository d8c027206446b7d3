//! The ground truth of the odometry and SLAM commands, and writing trajectories in the
//! dataset's camera frame with their ATE against it.

use anyhow::Context;
use semeval::ate::{Alignment, AteReport, ate};
use semgraph::calib::{camera_poses, read_calib};
use semgraph::dataset::SequenceDir;
use semgraph::math::Iso3;
use semgraph::poses::{read_poses, write_poses};
use std::path::Path;

/// The calibration `Tr` and, when known, the ground-truth poses of the processed frames.
#[derive(Clone, Debug)]
pub struct GroundTruth {
    /// `Tr` (LiDAR to camera).
    pub tr: Iso3,
    /// Camera-frame poses of the processed frames.
    pub camera: Option<Vec<Iso3>>,
}

impl GroundTruth {
    /// Reads `calib.txt` (needed to write camera-frame poses) and, when present,
    /// `poses.txt` of a dataset sequence.
    pub fn of_dataset(sequence: &SequenceDir, frames: &[usize]) -> anyhow::Result<GroundTruth> {
        let tr = read_calib(&sequence.calib())?;
        let poses_path = sequence.poses();
        if !poses_path.is_file() {
            eprintln!("no {}: the ATE is not computed", poses_path.display());
            return Ok(GroundTruth { tr, camera: None });
        }
        let all = read_poses(&poses_path)?;
        let camera = frames
            .iter()
            .map(|&f| {
                all.get(f).copied().with_context(|| {
                    format!(
                        "{}: no pose for frame {f} ({} poses)",
                        poses_path.display(),
                        all.len()
                    )
                })
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        Ok(GroundTruth {
            tr,
            camera: Some(camera),
        })
    }

    /// Ground truth from LiDAR-frame poses (one per processed frame) and `Tr`.
    pub fn of_lidar_poses(lidar: &[Iso3], tr: Iso3) -> GroundTruth {
        GroundTruth {
            tr,
            camera: Some(camera_poses(lidar, &tr)),
        }
    }

    /// LiDAR poses relative to the first processed scan, in the dataset's camera frame:
    /// `P = P₀ Tr L Tr⁻¹` with `P₀` the first frame's ground-truth pose (identity without
    /// ground truth).
    pub fn to_camera_frame(&self, lidar: &[Iso3]) -> Vec<Iso3> {
        let start = self
            .camera
            .as_ref()
            .and_then(|c| c.first().copied())
            .unwrap_or_else(Iso3::identity);
        camera_poses(lidar, &self.tr)
            .into_iter()
            .map(|p| start * p)
            .collect()
    }

    /// The ATE of camera-frame `poses`, when there is ground truth.
    pub fn ate(&self, poses: &[Iso3]) -> anyhow::Result<Option<AteReport>> {
        self.camera
            .as_ref()
            .map(|truth| Ok(ate(poses, truth, Alignment::Se3)?))
            .transpose()
    }
}

/// Writes camera-frame poses in the KITTI format (atomically).
pub fn write_trajectory(path: &Path, poses: &[Iso3]) -> anyhow::Result<()> {
    write_poses(path, poses).with_context(|| format!("writing {}", path.display()))
}
