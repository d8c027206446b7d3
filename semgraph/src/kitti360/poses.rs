//! KITTI-360 pose files, keyed by frame: `data_poses/<drive>/poses.txt` (a frame index, then
//! the 3x4 row-major IMU-to-world transform) and `cam0_to_world.txt` (a frame index, then the
//! 4x4 row-major camera-0-to-world matrix). Frames where the car stood still have no line, so
//! the frame numbers are sparse.

use crate::io::{read_text, write_atomic};
use crate::math::Iso3;
use crate::poses::{format_numbers, parse_numbers, parse_pose, pose_from_row, pose_to_row};
use crate::{Error, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// How far the last row of a 4x4 pose matrix may be from `0 0 0 1`.
const LAST_ROW_TOLERANCE: f64 = 1e-6;

/// Poses of the frames of a drive that have one, with the file they came from.
#[derive(Clone, Debug, PartialEq)]
pub struct FramePoses {
    path: PathBuf,
    poses: BTreeMap<usize, Iso3>,
}

impl FramePoses {
    /// Poses by frame; `path` names them in errors (see [`FramePoses::get`]).
    pub fn new(path: impl Into<PathBuf>, poses: BTreeMap<usize, Iso3>) -> FramePoses {
        FramePoses {
            path: path.into(),
            poses,
        }
    }

    /// The pose of `frame`.
    ///
    /// # Errors
    /// [`Error::NoPose`] naming the pose file and the frame when the file has no line for it.
    pub fn get(&self, frame: usize) -> Result<&Iso3> {
        self.poses.get(&frame).ok_or_else(|| Error::NoPose {
            path: self.path.clone(),
            frame,
        })
    }

    /// The frames with a pose and their poses, in ascending frame order.
    pub fn iter(&self) -> impl Iterator<Item = (usize, &Iso3)> {
        self.poses.iter().map(|(&f, p)| (f, p))
    }

    /// The number of frames with a pose.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// Whether no frame has a pose.
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// The poses of another frame rigidly attached to this one: `pose * offset` for every
    /// frame (e.g. the IMU poses times the LiDAR-to-IMU transform give the LiDAR poses).
    pub fn then(&self, offset: &Iso3) -> FramePoses {
        FramePoses {
            path: self.path.clone(),
            poses: self.poses.iter().map(|(&f, p)| (f, p * offset)).collect(),
        }
    }
}

/// Parses `poses.txt`: lines of a frame index and the 12 numbers of a 3x4 row-major pose.
/// Blank lines are skipped; `path` only names the source in errors.
///
/// # Errors
/// [`Error::Parse`] with the line number when a line has no frame index, a frame index
/// appears twice, or the pose is not 12 finite numbers of a rotation and a translation.
pub fn imu_poses_from_str(path: &Path, text: &str) -> Result<FramePoses> {
    frame_lines(path, text, |line_no, rest| parse_pose(path, line_no, rest))
}

/// Parses `cam0_to_world.txt`: lines of a frame index and the 16 numbers of a 4x4 row-major
/// matrix whose last row is `0 0 0 1`.
///
/// # Errors
/// As [`imu_poses_from_str`], and [`Error::Parse`] when the last row is not `0 0 0 1`.
pub fn camera_poses_from_str(path: &Path, text: &str) -> Result<FramePoses> {
    frame_lines(path, text, |line_no, rest| {
        let m = parse_numbers::<16>(path, line_no, rest)?;
        let off = (0..4)
            .map(|k| (m[12 + k] - if k == 3 { 1.0 } else { 0.0 }).abs())
            .fold(0.0, f64::max);
        if off > LAST_ROW_TOLERANCE {
            return Err(Error::parse(
                path,
                line_no,
                "the last row of the 4x4 matrix is not `0 0 0 1`",
            ));
        }
        let row: [f64; 12] = std::array::from_fn(|i| m[i]);
        pose_from_row(&row).map_err(|reason| Error::parse(path, line_no, reason))
    })
}

/// Reads `poses.txt` (IMU to world), see [`imu_poses_from_str`].
///
/// # Errors
/// [`Error::Io`] or [`Error::Parse`], naming the file.
pub fn read_imu_poses(path: &Path) -> Result<FramePoses> {
    imu_poses_from_str(path, &read_text(path)?)
}

/// Reads `cam0_to_world.txt`, see [`camera_poses_from_str`].
///
/// # Errors
/// [`Error::Io`] or [`Error::Parse`], naming the file.
pub fn read_camera_poses(path: &Path) -> Result<FramePoses> {
    camera_poses_from_str(path, &read_text(path)?)
}

/// Writes `poses.txt` (atomically): a line per frame of `poses`, its index and the 12
/// numbers of the 3x4 row-major pose, as [`read_imu_poses`] reads them.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_imu_poses(path: &Path, poses: &FramePoses) -> Result<()> {
    write_frame_lines(path, poses, |pose| pose_to_row(pose).to_vec())
}

/// Writes `cam0_to_world.txt` (atomically): a line per frame of `poses`, its index and the
/// 16 numbers of the 4x4 row-major matrix, as [`read_camera_poses`] reads them.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_camera_poses(path: &Path, poses: &FramePoses) -> Result<()> {
    write_frame_lines(path, poses, |pose| {
        let m = pose.to_homogeneous();
        (0..16).map(|i| m[(i / 4, i % 4)]).collect()
    })
}

/// Writes a line per frame: its index and the numbers `numbers` gives for its pose.
fn write_frame_lines(
    path: &Path,
    poses: &FramePoses,
    numbers: impl Fn(&Iso3) -> Vec<f64>,
) -> Result<()> {
    let text: String = poses
        .iter()
        .map(|(frame, pose)| format!("{frame} {}\n", format_numbers(&numbers(pose))))
        .collect();
    write_atomic(path, text.as_bytes())
}

/// Splits each non-blank line into its frame index and the rest, which `pose` parses.
fn frame_lines(
    path: &Path,
    text: &str,
    pose: impl Fn(usize, &str) -> Result<Iso3>,
) -> Result<FramePoses> {
    let mut poses = BTreeMap::new();
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        let Some((frame, rest)) = line.trim().split_once(char::is_whitespace) else {
            if line.trim().is_empty() {
                continue;
            }
            return Err(Error::parse(path, line_no, "a frame index without a pose"));
        };
        let frame: usize = frame
            .parse()
            .map_err(|_| Error::parse(path, line_no, format!("`{frame}` is not a frame index")))?;
        if poses.insert(frame, pose(line_no, rest)?).is_some() {
            return Err(Error::parse(
                path,
                line_no,
                format!("frame {frame} has a second pose"),
            ));
        }
    }
    Ok(FramePoses::new(path, poses))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sparse_frames_are_kept_and_a_missing_one_is_a_typed_error() {
        let text = "3 1 0 0 1 0 1 0 2 0 0 1 3\n\n7 1 0 0 4 0 1 0 5 0 0 1 6\n";
        let poses = imu_poses_from_str(Path::new("poses.txt"), text).unwrap();
        assert_eq!(poses.iter().map(|(f, _)| f).collect::<Vec<_>>(), [3, 7]);
        assert_eq!(poses.get(7).unwrap().translation.vector.z, 6.0);
        let err = poses.get(5).unwrap_err();
        assert!(matches!(err, Error::NoPose { frame: 5, .. }), "{err}");
        assert_eq!(err.to_string(), "poses.txt: no pose for frame 5");
    }

    #[test]
    fn bad_lines_name_file_and_line() {
        for (text, needle) in [
            (
                "1 1 0 0 0 0 1 0 0 0 0 1 0\n1 1 0 0 0 0 1 0 0 0 0 1 0\n",
                "second pose",
            ),
            (
                "1 1 0 0 0 0 1 0 0 0 0 1 0\nx 1 0 0 0 0 1 0 0 0 0 1 0\n",
                "frame index",
            ),
            ("1 1 0 0 0 0 1 0 0 0 0 1 0\n4\n", "without a pose"),
            ("1 1 0 0 0 0 1 0 0 0 0 1 0\n4 1 2 3\n", "expected 12"),
        ] {
            let err = imu_poses_from_str(Path::new("poses.txt"), text).unwrap_err();
            assert!(matches!(err, Error::Parse { line: 2, .. }), "{err}");
            assert!(err.to_string().contains(needle), "{err}");
        }
    }

    #[test]
    fn written_pose_files_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let pose = |k: f64| {
            Iso3::new(
                nalgebra::Vector3::new(k, -2.0 * k, 0.3),
                nalgebra::Vector3::new(0.1, -0.2, k),
            )
        };
        let poses = FramePoses::new("p", BTreeMap::from([(4, pose(1.0)), (9, pose(-2.5))]));
        let (imu, cam) = (
            dir.path().join("poses.txt"),
            dir.path().join("cam0_to_world.txt"),
        );
        write_imu_poses(&imu, &poses).unwrap();
        write_camera_poses(&cam, &poses).unwrap();
        for back in [
            read_imu_poses(&imu).unwrap(),
            read_camera_poses(&cam).unwrap(),
        ] {
            assert_eq!(back.len(), 2);
            for ((f, a), (g, b)) in back.iter().zip(poses.iter()) {
                assert_eq!(f, g);
                assert!((a.to_homogeneous() - b.to_homogeneous()).abs().max() < 1e-11);
            }
        }
    }

    #[test]
    fn camera_poses_are_4x4_with_a_last_row_of_0_0_0_1() {
        let good = "12 0 -1 0 1 1 0 0 2 0 0 1 3 0 0 0 1\n";
        let poses = camera_poses_from_str(Path::new("cam0_to_world.txt"), good).unwrap();
        let p = poses.get(12).unwrap();
        assert!(
            (p * nalgebra::Point3::new(1.0, 0.0, 0.0) - nalgebra::Point3::new(1.0, 3.0, 3.0))
                .norm()
                < 1e-12
        );
        let bad = "12 0 -1 0 1 1 0 0 2 0 0 1 3 0 0 1 1\n";
        let err = camera_poses_from_str(Path::new("cam0_to_world.txt"), bad).unwrap_err();
        assert!(err.to_string().contains("last row"), "{err}");
    }
}
