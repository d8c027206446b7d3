//! KITTI pose files: one pose a line, the row-major 3x4 matrix `[R | t]` as 12 numbers.

use crate::io::{read_text, write_atomic};
use crate::math::Iso3;
use crate::{Error, Result};
use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion};
use std::path::Path;

/// How far a pose row's rotation block may be from a rotation: the largest element of
/// `R^T R - I`. KITTI's pose and calibration files (printed to 6 to 12 digits) are within
/// 3e-7 of the identity; a block off by more is not a rotation that lost digits.
pub const ROTATION_TOLERANCE: f64 = 1e-4;

/// Builds a pose from the 12 numbers of a KITTI pose row (row-major `[R | t]`): the one
/// place where a pose is read, by every reader of poses (`poses.txt`, `calib.txt`, graph
/// files).
///
/// # Errors
/// The reason, when the rotation block is not a rotation: `R^T R` is off the identity by
/// more than [`ROTATION_TOLERANCE`] (a zero block, a scaled one), or `det R < 0` (a
/// reflection). A block within the tolerance is taken as its nearest rotation.
///
/// ```
/// use semgraph::poses::pose_from_row;
/// let identity = [1.0, 0.0, 0.0, 4.0, 0.0, 1.0, 0.0, 5.0, 0.0, 0.0, 1.0, 6.0];
/// assert_eq!(pose_from_row(&identity).unwrap().translation.vector.z, 6.0);
/// let scaled = identity.map(|v| 5.0 * v);
/// assert!(pose_from_row(&scaled).unwrap_err().contains("not a rotation"));
/// ```
pub fn pose_from_row(row: &[f64; 12]) -> Result<Iso3, String> {
    let r = Matrix3::new(
        row[0], row[1], row[2], row[4], row[5], row[6], row[8], row[9], row[10],
    );
    let deviation = (r.transpose() * r - Matrix3::identity()).abs().max();
    if deviation.is_nan() || deviation > ROTATION_TOLERANCE {
        return Err(format!(
            "the rotation block is not a rotation: R^T R is {deviation:.1e} off the identity \
             (at most {ROTATION_TOLERANCE:e} is accepted)"
        ));
    }
    if r.determinant() < 0.0 {
        return Err("the rotation block is not a rotation: it is a reflection (det R < 0)".into());
    }
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Ok(Iso3::from_parts(
        Translation3::new(row[3], row[7], row[11]),
        rotation,
    ))
}

/// The 12 numbers of a pose as a KITTI pose row.
pub fn pose_to_row(pose: &Iso3) -> [f64; 12] {
    let m = pose.to_homogeneous();
    std::array::from_fn(|i| m[(i / 4, i % 4)])
}

/// The numbers of one line of a pose or calibration file, to 12 significant digits (more
/// than an `f64` pose row needs to come back within [`ROTATION_TOLERANCE`] of itself).
pub(crate) fn format_numbers(values: &[f64]) -> String {
    let numbers: Vec<String> = values.iter().map(|v| format!("{v:.12e}")).collect();
    numbers.join(" ")
}

/// Parses `n` whitespace-separated numbers from one line of `path`.
pub(crate) fn parse_numbers<const N: usize>(
    path: &Path,
    line_no: usize,
    text: &str,
) -> Result<[f64; N]> {
    let values: Vec<&str> = text.split_whitespace().collect();
    if values.len() != N {
        return Err(Error::parse(
            path,
            line_no,
            format!("expected {N} numbers, found {}", values.len()),
        ));
    }
    let mut out = [0.0; N];
    for (slot, v) in out.iter_mut().zip(values) {
        *slot = v
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| Error::parse(path, line_no, format!("`{v}` is not a finite number")))?;
    }
    Ok(out)
}

/// Parses one line of `path` as a pose row (12 finite numbers whose rotation block is a
/// rotation, see [`pose_from_row`]).
pub(crate) fn parse_pose(path: &Path, line_no: usize, text: &str) -> Result<Iso3> {
    pose_from_row(&parse_numbers::<12>(path, line_no, text)?)
        .map_err(|reason| Error::parse(path, line_no, reason))
}

/// Parses the text of a pose file; `path` only names the source in errors. Blank lines are
/// skipped.
///
/// # Errors
/// [`Error::Parse`] with the line number when a line does not hold 12 finite numbers, or
/// its rotation block is not a rotation.
pub fn poses_from_str(path: &Path, text: &str) -> Result<Vec<Iso3>> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| parse_pose(path, i + 1, l))
        .collect()
}

/// Reads a KITTI pose file (`poses.txt` or the odometry ground truth `NN.txt`).
///
/// # Errors
/// [`Error::Io`] or [`Error::Parse`], naming the file.
pub fn read_poses(path: &Path) -> Result<Vec<Iso3>> {
    poses_from_str(path, &read_text(path)?)
}

/// Formats poses as a KITTI pose file.
pub fn poses_to_string(poses: &[Iso3]) -> String {
    let mut text = String::new();
    for pose in poses {
        let row = pose_to_row(pose);
        let line: Vec<String> = row.iter().map(|v| format!("{v:.9e}")).collect();
        text.push_str(&line.join(" "));
        text.push('\n');
    }
    text
}

/// Writes a KITTI pose file (atomically).
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_poses(path: &Path, poses: &[Iso3]) -> Result<()> {
    write_atomic(path, poses_to_string(poses).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_rows_round_trip() {
        let pose = Iso3::new(
            nalgebra::Vector3::new(1.0, -2.0, 30.5),
            nalgebra::Vector3::new(0.1, -0.7, 0.3),
        );
        let text = poses_to_string(&[pose, Iso3::identity()]);
        let back = poses_from_str(Path::new("p"), &text).unwrap();
        assert_eq!(back.len(), 2);
        assert!(
            (back[0].to_homogeneous() - pose.to_homogeneous())
                .abs()
                .max()
                < 1e-9
        );
    }

    #[test]
    fn a_block_that_is_not_a_rotation_names_file_and_line() {
        let good = "1 0 0 0 0 1 0 0 0 0 1 0";
        for (bad, needle) in [
            ("0 0 0 1 0 0 0 2 0 0 0 3", "off the identity"),
            ("5 0 0 0 0 5 0 0 0 0 5 0", "off the identity"),
            ("-1 0 0 0 0 1 0 0 0 0 1 0", "reflection"),
        ] {
            let text = format!("{good}\n{bad}\n");
            let err = poses_from_str(Path::new("poses.txt"), &text).unwrap_err();
            let message = err.to_string();
            assert!(matches!(err, Error::Parse { line: 2, .. }), "{message}");
            assert!(
                message.contains("not a rotation") && message.contains(needle),
                "{message}"
            );
        }
        // A rotation printed to 7 significant digits, as KITTI prints its poses: accepted.
        let pose = Iso3::new(
            nalgebra::Vector3::new(1.0, 2.0, 3.0),
            nalgebra::Vector3::new(0.3, -1.2, 0.05),
        );
        let rounded: Vec<String> = pose_to_row(&pose)
            .iter()
            .map(|v| format!("{v:.6e}"))
            .collect();
        let rounded = rounded.join(" ");
        assert!(poses_from_str(Path::new("poses.txt"), &rounded).is_ok());
    }

    #[test]
    fn wrong_column_count_names_file_and_line() {
        let err =
            poses_from_str(Path::new("poses.txt"), "1 0 0 0 0 1 0 0 0 0 1 0\n1 2 3\n").unwrap_err();
        assert!(matches!(err, Error::Parse { line: 2, .. }), "{err}");
        assert!(err.to_string().starts_with("poses.txt:2:"), "{err}");
    }
}
