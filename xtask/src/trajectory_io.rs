//! Reading a sequence's scans for the odometry and SLAM commands, and writing trajectories in
//! the dataset's camera frame with their ATE against the ground truth.

use anyhow::{Context, bail};
use semeval::ate::{Alignment, AteReport, ate};
use semgraph::calib::{camera_poses, read_calib};
use semgraph::dataset::SequenceDir;
use semgraph::labels::read_labels;
use semgraph::math::Iso3;
use semgraph::poses::{read_poses, write_poses};
use semgraph::{Label, LabelledScan, Scan};
use std::ops::Range;
use std::path::Path;

/// The frames to process: those with a `.bin`, within `range` when given.
pub fn frames(sequence: &SequenceDir, range: Option<&Range<usize>>) -> anyhow::Result<Vec<usize>> {
    let frames: Vec<usize> = sequence
        .frames()
        .with_context(|| format!("listing the scans of {}", sequence.root.display()))?
        .into_iter()
        .filter(|f| range.is_none_or(|r| r.contains(f)))
        .collect();
    if frames.is_empty() {
        bail!(
            "no scans to process in {}",
            sequence.root.join("velodyne").display()
        );
    }
    Ok(frames)
}

/// Reads a frame's scan and labels; without `need_labels` a missing label file gives every
/// point label 0 (the geometric variant ignores labels).
pub fn read_frame(
    sequence: &SequenceDir,
    frame: usize,
    need_labels: bool,
) -> anyhow::Result<LabelledScan> {
    let (bin, label) = (sequence.velodyne(frame), sequence.labels(frame));
    if need_labels || label.is_file() {
        return Ok(LabelledScan::read(&bin, &label)?);
    }
    let scan = Scan::read(&bin)?;
    let labels = vec![Label::default(); scan.len()];
    Ok(LabelledScan::new(scan, labels, &label)?)
}

/// Checks that the label files exist when they are needed (before a long run starts).
pub fn check_labels(sequence: &SequenceDir, frames: &[usize]) -> anyhow::Result<()> {
    if let Some(&missing) = frames.iter().find(|&&f| !sequence.labels(f).is_file()) {
        bail!(
            "{}: label file missing (semantic registration needs labels; use --no-semantics without them)",
            sequence.labels(missing).display()
        );
    }
    read_labels(&sequence.labels(frames[0]))?;
    Ok(())
}

/// The dataset's ground truth for `frames` as LiDAR poses, with the calibration `Tr`; `None`
/// when the sequence has no `poses.txt`.
pub struct GroundTruth {
    /// `Tr` (LiDAR to camera).
    pub tr: Iso3,
    /// Camera-frame poses of the processed frames.
    pub camera: Option<Vec<Iso3>>,
}

/// Reads `calib.txt` (needed to write camera-frame poses) and, when present, `poses.txt`.
pub fn ground_truth(sequence: &SequenceDir, frames: &[usize]) -> anyhow::Result<GroundTruth> {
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

impl GroundTruth {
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
