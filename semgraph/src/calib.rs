//! KITTI `calib.txt`: the `Tr:` line, the LiDAR-to-camera transform, and the LiDAR poses it
//! gives.

use crate::io::{read_text, write_atomic};
use crate::math::Iso3;
use crate::poses::{format_numbers, parse_pose, pose_to_row};
use crate::{Error, Result};
use std::path::Path;

/// Parses the `Tr:` line (LiDAR to camera) of a calib file's text; other lines are ignored.
///
/// # Errors
/// [`Error::Parse`] when there is no `Tr:` line, it does not hold 12 numbers, or its
/// rotation block is not a rotation.
pub fn calib_from_str(path: &Path, text: &str) -> Result<Iso3> {
    for (i, line) in text.lines().enumerate() {
        if let Some(rest) = line.trim_start().strip_prefix("Tr:") {
            return parse_pose(path, i + 1, rest);
        }
    }
    Err(Error::parse(path, 0, "no `Tr:` line"))
}

/// Reads the LiDAR-to-camera transform `Tr` of a `calib.txt`.
///
/// # Errors
/// [`Error::Io`] or [`Error::Parse`], naming the file.
pub fn read_calib(path: &Path) -> Result<Iso3> {
    calib_from_str(path, &read_text(path)?)
}

/// Writes a `calib.txt` holding the `Tr:` line (atomically).
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_calib(path: &Path, tr: &Iso3) -> Result<()> {
    let row = format_numbers(&pose_to_row(tr));
    write_atomic(path, format!("Tr: {row}\n").as_bytes())
}

/// Converts camera-frame poses to LiDAR poses: `Tr^-1 * P * Tr`.
pub fn lidar_poses(camera_poses: &[Iso3], tr: &Iso3) -> Vec<Iso3> {
    let tr_inv = tr.inverse();
    camera_poses.iter().map(|p| tr_inv * p * tr).collect()
}

/// Converts LiDAR poses back to camera-frame poses: `Tr * P * Tr^-1`.
pub fn camera_poses(lidar_poses: &[Iso3], tr: &Iso3) -> Vec<Iso3> {
    let tr_inv = tr.inverse();
    lidar_poses.iter().map(|p| tr * p * tr_inv).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_tr_line_among_others() {
        let text = "P0: 1 2 3 4 5 6 7 8 9 10 11 12\nTr: 0 -1 0 0.1 0 0 -1 0.2 1 0 0 0.3\n";
        let tr = calib_from_str(Path::new("calib.txt"), text).unwrap();
        assert!((tr.translation.vector - nalgebra::Vector3::new(0.1, 0.2, 0.3)).norm() < 1e-12);
        let poses = [Iso3::translation(1.0, 2.0, 3.0)];
        let back = camera_poses(&lidar_poses(&poses, &tr), &tr);
        assert!(
            (back[0].to_homogeneous() - poses[0].to_homogeneous())
                .abs()
                .max()
                < 1e-12
        );
    }

    #[test]
    fn missing_tr_is_an_error() {
        assert!(calib_from_str(Path::new("calib.txt"), "P0: 1 2\n").is_err());
    }
}
