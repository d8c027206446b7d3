//! KITTI-360 calibration: `calibration/calib_cam_to_velo.txt` (camera 0 to Velodyne) and
//! `calibration/calib_cam_to_pose.txt` (each camera to the GPS/IMU pose frame), and the
//! LiDAR-to-IMU transform they give.

use crate::io::{read_text, write_atomic};
use crate::math::Iso3;
use crate::poses::{format_numbers, parse_pose, pose_to_row};
use crate::{Error, Result};
use std::collections::BTreeMap;
use std::path::Path;

/// The name of camera 0 in `calib_cam_to_pose.txt`.
pub const CAMERA_0: &str = "image_00";

/// The rigid transforms between a KITTI-360 car's sensors.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// Camera 0 to Velodyne (`calib_cam_to_velo.txt`).
    pub cam0_to_velo: Iso3,
    /// Camera 0 to the IMU pose frame (the `image_00:` line of `calib_cam_to_pose.txt`).
    pub cam0_to_pose: Iso3,
    /// Every camera of `calib_cam_to_pose.txt` to the IMU pose frame, by name (`image_00`,
    /// `image_01`, ...).
    pub cam_to_pose: BTreeMap<String, Iso3>,
}

impl Calibration {
    /// Reads both calibration files.
    ///
    /// # Errors
    /// [`Error::Io`] or [`Error::Parse`] naming the file (see [`cam_to_velo_from_str`] and
    /// [`cam_to_pose_from_str`]).
    pub fn read(cam_to_velo: &Path, cam_to_pose: &Path) -> Result<Calibration> {
        let cam0_to_velo = cam_to_velo_from_str(cam_to_velo, &read_text(cam_to_velo)?)?;
        let cam_to_pose_map = cam_to_pose_from_str(cam_to_pose, &read_text(cam_to_pose)?)?;
        let cam0_to_pose = *cam_to_pose_map
            .get(CAMERA_0)
            .ok_or_else(|| Error::parse(cam_to_pose, 0, format!("no `{CAMERA_0}:` line")))?;
        Ok(Calibration {
            cam0_to_velo,
            cam0_to_pose,
            cam_to_pose: cam_to_pose_map,
        })
    }

    /// The calibration of a car with camera 0 only: `cam_to_pose` holds `image_00` alone.
    pub fn with_camera_0(cam0_to_velo: Iso3, cam0_to_pose: Iso3) -> Calibration {
        Calibration {
            cam0_to_velo,
            cam0_to_pose,
            cam_to_pose: BTreeMap::from([(CAMERA_0.to_string(), cam0_to_pose)]),
        }
    }

    /// Writes both calibration files (atomically) in the form [`Calibration::read`] reads:
    /// `cam_to_velo` one line of 12 numbers, `cam_to_pose` one `NAME: 12 numbers` line per
    /// camera of [`Calibration::cam_to_pose`], `image_00` first and from
    /// [`Calibration::cam0_to_pose`].
    ///
    /// # Errors
    /// [`Error::Io`] naming the file.
    pub fn write(&self, cam_to_velo: &Path, cam_to_pose: &Path) -> Result<()> {
        let line =
            |name: &str, pose: &Iso3| format!("{name}: {}\n", format_numbers(&pose_to_row(pose)));
        let mut cameras = line(CAMERA_0, &self.cam0_to_pose);
        for (name, pose) in self.cam_to_pose.iter().filter(|(n, _)| *n != CAMERA_0) {
            cameras.push_str(&line(name, pose));
        }
        let velo = format!("{}\n", format_numbers(&pose_to_row(&self.cam0_to_velo)));
        write_atomic(cam_to_velo, velo.as_bytes())?;
        write_atomic(cam_to_pose, cameras.as_bytes())
    }

    /// The Velodyne to IMU transform: `cam0_to_pose * cam0_to_velo^-1`, so that a LiDAR pose
    /// in the world is `imu_pose * lidar_to_pose()`.
    pub fn lidar_to_pose(&self) -> Iso3 {
        self.cam0_to_pose * self.cam0_to_velo.inverse()
    }
}

/// Parses `calib_cam_to_velo.txt`: one line of 12 numbers, the 3x4 row-major transform from
/// camera 0 to the Velodyne. Blank lines are skipped.
///
/// # Errors
/// [`Error::Parse`] when there is no line, more than one, or the line is not a pose row.
pub fn cam_to_velo_from_str(path: &Path, text: &str) -> Result<Iso3> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((i, line)) = lines.next() else {
        return Err(Error::parse(path, 0, "no transform line"));
    };
    if let Some((j, _)) = lines.next() {
        return Err(Error::parse(
            path,
            j + 1,
            "a second line (one transform expected)",
        ));
    }
    parse_pose(path, i + 1, line)
}

/// Parses `calib_cam_to_pose.txt`: lines `NAME: 12 numbers` (`image_00: ...`), each camera
/// to the IMU pose frame. Blank lines are skipped.
///
/// # Errors
/// [`Error::Parse`] with the line number when a line has no `NAME:`, a name appears twice, or
/// its numbers are not a pose row.
pub fn cam_to_pose_from_str(path: &Path, text: &str) -> Result<BTreeMap<String, Iso3>> {
    let mut cameras = BTreeMap::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let Some((name, row)) = line.split_once(':') else {
            return Err(Error::parse(path, i + 1, "expected `NAME: 12 numbers`"));
        };
        let name = name.trim();
        if cameras
            .insert(name.to_string(), parse_pose(path, i + 1, row)?)
            .is_some()
        {
            return Err(Error::parse(path, i + 1, format!("`{name}` appears twice")));
        }
    }
    Ok(cameras)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cam_to_pose_reads_every_camera_and_refuses_a_line_without_a_name() {
        let text = "image_00: 1 0 0 1 0 1 0 2 0 0 1 3\nimage_01: 1 0 0 4 0 1 0 5 0 0 1 6\n";
        let cameras = cam_to_pose_from_str(Path::new("calib_cam_to_pose.txt"), text).unwrap();
        assert_eq!(cameras.len(), 2);
        assert_eq!(cameras["image_01"].translation.vector.x, 4.0);
        let err =
            cam_to_pose_from_str(Path::new("c.txt"), "1 0 0 1 0 1 0 2 0 0 1 3\n").unwrap_err();
        assert!(err.to_string().starts_with("c.txt:1:"), "{err}");
    }

    #[test]
    fn written_calibration_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let pose = |x: f64, yaw: f64| {
            Iso3::new(
                nalgebra::Vector3::new(x, 0.5, -0.7),
                nalgebra::Vector3::z() * yaw,
            )
        };
        let mut calibration = Calibration::with_camera_0(pose(0.3, 0.2), pose(1.5, -1.1));
        calibration
            .cam_to_pose
            .insert("image_01".into(), pose(1.0, 0.4));
        let (velo, cams) = (dir.path().join("v.txt"), dir.path().join("p.txt"));
        calibration.write(&velo, &cams).unwrap();
        let back = Calibration::read(&velo, &cams).unwrap();
        assert_eq!(back.cam_to_pose.len(), 2);
        for (a, b) in [
            (back.cam0_to_velo, calibration.cam0_to_velo),
            (back.cam0_to_pose, calibration.cam0_to_pose),
            (
                back.cam_to_pose["image_01"],
                calibration.cam_to_pose["image_01"],
            ),
        ] {
            assert!((a.to_homogeneous() - b.to_homogeneous()).abs().max() < 1e-11);
        }
    }

    #[test]
    fn cam_to_velo_is_exactly_one_line() {
        let row = "1 0 0 1 0 1 0 2 0 0 1 3";
        assert!(cam_to_velo_from_str(Path::new("v.txt"), &format!("\n{row}\n")).is_ok());
        let err = cam_to_velo_from_str(Path::new("v.txt"), &format!("{row}\n{row}\n")).unwrap_err();
        assert!(matches!(err, Error::Parse { line: 2, .. }), "{err}");
        assert!(cam_to_velo_from_str(Path::new("v.txt"), "").is_err());
    }
}
