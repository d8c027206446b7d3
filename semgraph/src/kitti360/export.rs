//! A KITTI-360 drive written as a SemanticKITTI-layout sequence, with per-scan labels
//! recovered from the annotated windows.

use super::Drive;
use super::labels::{AnnotatedWindow, RecoveryConfig, ScanPose, recover_labels};
use super::windows::WindowKind;
use crate::Result;
use crate::calib::{camera_poses, write_calib};
use crate::dataset::SequenceDir;
use crate::io::write_atomic;
use crate::labels::write_labels;
use crate::math::Iso3;
use crate::poses::write_poses;

/// The file of [`export_sequence`]'s output that maps its frames back to KITTI-360's.
pub const FRAMES_FILE: &str = "kitti360_frames.txt";

/// What [`export_sequence`] wrote.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ExportSummary {
    /// The KITTI-360 frame of each frame written: SemanticKITTI frame `i` is KITTI-360
    /// frame `frames[i]`.
    pub frames: Vec<usize>,
    /// Scans left out because `poses.txt` has no pose for their frame.
    pub without_pose: usize,
    /// Scans left out because no static window covers their frame.
    pub without_window: usize,
    /// Points written.
    pub points: usize,
    /// Points written with label 0 (no annotated point near them).
    pub unlabelled: usize,
}

/// Writes `drive` as the SemanticKITTI-layout sequence `sequence`: each scan that has a
/// LiDAR pose and a static window covering its frame, renumbered from 0 in frame order, as
/// `velodyne/NNNNNN.bin` and `labels/NNNNNN.label` (see [`recover_labels`], each point from
/// the pose of its time in the sweep when `config.compensate_motion`); `calib.txt`
/// with `Tr` = `cam0_to_velo^-1` (LiDAR to camera 0); `poses.txt`, the camera-0 poses
/// relative to the first frame written (`Tr * L0^-1 * Li * Tr^-1` for LiDAR poses `Li`), so
/// that [`SequenceDir::lidar_poses`] gives back the LiDAR poses relative to the first; and
/// [`FRAMES_FILE`], the KITTI-360 frame of each line. Windows are read when the first frame
/// they cover comes, and dropped after their last. Every file is written atomically, the
/// pose files last; the folder as a whole is not. `progress` is called once per scan file
/// of the drive.
///
/// # Errors
/// Those of the drive's readers ([`Drive::lidar_poses`], [`Drive::windows`],
/// [`AnnotatedWindow::read`], [`Drive::read_scan`]) and [`crate::Error::Io`] for a file that
/// cannot be written.
pub fn export_sequence(
    drive: &Drive,
    sequence: &SequenceDir,
    config: &RecoveryConfig,
    progress: &dyn Fn(usize),
) -> Result<ExportSummary> {
    let lidar = drive.lidar_poses()?;
    let tr = drive.calibration()?.cam0_to_velo.inverse();
    let windows = drive.windows()?;
    let mut summary = ExportSummary::default();
    let mut loaded: Vec<AnnotatedWindow> = Vec::new();
    let mut next_window = 0;
    let mut lidar_poses: Vec<Iso3> = Vec::new();
    for frame in drive.frames()? {
        progress(frame);
        let Ok(&pose) = lidar.get(frame) else {
            summary.without_pose += 1;
            continue;
        };
        // Frames ascend: a window that ended is never needed again.
        loaded.retain(|w| w.file().last >= frame);
        while let Some(file) = windows.get(next_window).filter(|w| w.first <= frame) {
            if file.covers(frame) {
                loaded.push(AnnotatedWindow::read(file.clone())?);
            }
            next_window += 1;
        }
        if !loaded
            .iter()
            .any(|w| w.file().kind == WindowKind::Static && w.file().covers(frame))
        {
            summary.without_window += 1;
            continue;
        }
        let scan = drive.read_scan(frame)?;
        let scan_pose = if config.compensate_motion {
            ScanPose::sweep(&lidar, frame)?
        } else {
            ScanPose::Fixed(pose)
        };
        let labels = recover_labels(&scan, &scan_pose, frame, &loaded, config)?;
        let index = summary.frames.len();
        scan.write(&sequence.velodyne(index))?;
        write_labels(&sequence.labels(index), &labels)?;
        summary.points += labels.len();
        summary.unlabelled += labels.iter().filter(|l| l.semantic() == 0).count();
        summary.frames.push(frame);
        lidar_poses.push(pose);
    }
    let first = lidar_poses.first().map_or(Iso3::identity(), Iso3::inverse);
    let relative: Vec<Iso3> = lidar_poses.iter().map(|p| first * p).collect();
    let frames: String = summary.frames.iter().map(|f| format!("{f}\n")).collect();
    write_atomic(&sequence.root.join(FRAMES_FILE), frames.as_bytes())?;
    write_calib(&sequence.calib(), &tr)?;
    write_poses(&sequence.poses(), &camera_poses(&relative, &tr))?;
    Ok(summary)
}
