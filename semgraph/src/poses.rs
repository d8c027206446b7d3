//! KITTI pose files: one pose a line, the row-major 3x4 matrix `[R | t]` as 12 numbers.

use crate::io::{read_text, write_atomic};
use crate::math::Iso3;
use crate::{Error, Result};
use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion};
use std::path::Path;

/// Builds a pose from the 12 numbers of a KITTI pose row (row-major `[R | t]`).
pub fn pose_from_row(row: &[f64; 12]) -> Iso3 {
    let r = Matrix3::new(
        row[0], row[1], row[2], row[4], row[5], row[6], row[8], row[9], row[10],
    );
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Iso3::from_parts(Translation3::new(row[3], row[7], row[11]), rotation)
}

/// The 12 numbers of a pose as a KITTI pose row.
pub fn pose_to_row(pose: &Iso3) -> [f64; 12] {
    let m = pose.to_homogeneous();
    std::array::from_fn(|i| m[(i / 4, i % 4)])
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

/// Parses the text of a pose file; `path` only names the source in errors. Blank lines are
/// skipped.
///
/// # Errors
/// [`Error::Parse`] with the line number when a line does not hold 12 finite numbers.
pub fn poses_from_str(path: &Path, text: &str) -> Result<Vec<Iso3>> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| parse_numbers::<12>(path, i + 1, l).map(|row| pose_from_row(&row)))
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
    fn wrong_column_count_names_file_and_line() {
        let err =
            poses_from_str(Path::new("poses.txt"), "1 0 0 0 0 1 0 0 0 0 1 0\n1 2 3\n").unwrap_err();
        assert!(matches!(err, Error::Parse { line: 2, .. }), "{err}");
        assert!(err.to_string().starts_with("poses.txt:2:"), "{err}");
    }
}
