//! Trajectories to simulate along: the real KITTI ground truth, or built-in generated loops.

use crate::noise::mix;
use crate::{Error, Result};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};
use semgraph::calib::{camera_poses, lidar_poses, read_calib};
use semgraph::math::Iso3;
use semgraph::poses::read_poses;
use std::path::{Path, PathBuf};

/// Where a sequence's poses come from.
#[derive(Clone, Debug, PartialEq)]
pub enum TrajectorySource {
    /// The KITTI odometry ground truth: `DIR/poses/NN.txt` and `DIR/calib/NN.txt` (a
    /// `calib.txt` with a `Tr:` line), e.g. `../shared/kitti`.
    Kitti(PathBuf),
    /// A built-in generated loop (two laps and a reverse lap of a city block), needing no
    /// files.
    Generated,
}

/// The camera-frame poses of a sequence and its LiDAR-to-camera calibration.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Where the poses came from, for messages.
    pub name: String,
    /// One camera-frame pose per frame (what `poses.txt` holds).
    pub camera_poses: Vec<Iso3>,
    /// LiDAR to camera (`Tr` of `calib.txt`).
    pub tr: Iso3,
}

/// A KITTI-like LiDAR-to-camera transform (x forward, y left, z up to the camera's x right,
/// y down, z forward; the camera 27 cm behind and 8 cm below the Velodyne).
pub fn default_tr() -> Iso3 {
    let r = Matrix3::new(0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0);
    Isometry3::from_parts(
        Translation3::new(0.0, -0.08, -0.27),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    )
}

impl Trajectory {
    /// Loads the poses of `sequence` (e.g. `"00"`) from `source`.
    ///
    /// # Errors
    /// For [`TrajectorySource::Kitti`]: [`Error::Data`] when a file is missing or malformed,
    /// [`Error::Trajectory`] when it holds no poses.
    pub fn load(source: &TrajectorySource, sequence: &str) -> Result<Trajectory> {
        match source {
            TrajectorySource::Kitti(dir) => Self::kitti(dir, sequence),
            TrajectorySource::Generated => Ok(Self::generated(sequence)),
        }
    }

    /// The KITTI ground truth of `sequence` from `dir/poses/NN.txt` and `dir/calib/NN.txt`.
    ///
    /// # Errors
    /// As [`Trajectory::load`].
    pub fn kitti(dir: &Path, sequence: &str) -> Result<Trajectory> {
        let poses_path = dir.join("poses").join(format!("{sequence}.txt"));
        let calib_path = dir.join("calib").join(format!("{sequence}.txt"));
        let camera_poses = read_poses(&poses_path)?;
        let tr = read_calib(&calib_path)?;
        if camera_poses.is_empty() {
            return Err(Error::trajectory(
                poses_path.display().to_string(),
                "no poses",
            ));
        }
        Ok(Trajectory {
            name: poses_path.display().to_string(),
            camera_poses,
            tr,
        })
    }

    /// A generated loop for `sequence`: a rounded-rectangle block (size varying with the
    /// sequence name) driven twice counter-clockwise at 8 m/s, then once clockwise in the
    /// opposite lane (a reverse loop, as in KITTI 08), with gentle hills. 10 poses a second.
    pub fn generated(sequence: &str) -> Trajectory {
        let h = sequence
            .bytes()
            .fold(0x5eed_u64, |acc, b| mix(acc ^ u64::from(b)));
        let a = 90.0 + (h % 61) as f64; // half length, metres
        let b = 60.0 + ((h >> 8) % 41) as f64; // half width
        let lidar = generated_lidar_poses(a, b, 0.8, 3.2);
        let tr = default_tr();
        Trajectory {
            name: format!(
                "generated loop {sequence} ({:.0} x {:.0} m)",
                2.0 * a,
                2.0 * b
            ),
            camera_poses: camera_poses(&lidar, &tr),
            tr,
        }
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.camera_poses.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.camera_poses.is_empty()
    }

    /// The LiDAR poses (`Tr^-1 * P * Tr`), in the world of the first LiDAR frame (z up).
    pub fn lidar_poses(&self) -> Vec<Iso3> {
        lidar_poses(&self.camera_poses, &self.tr)
    }
}

/// LiDAR poses of two laps and a reverse lap of the superellipse `|x/a|^4 + |y/b|^4 = 1`,
/// one pose every `step` metres, the reverse lap shifted `lane` metres outwards; expressed
/// relative to the first pose.
fn generated_lidar_poses(a: f64, b: f64, step: f64, lane: f64) -> Vec<Iso3> {
    let n = 20_000;
    let curve = |scale: f64| -> Vec<[f64; 2]> {
        (0..=n)
            .map(|i| {
                let th = std::f64::consts::TAU * i as f64 / n as f64;
                let (s, c) = th.sin_cos();
                let f = |v: f64| v.signum() * v.abs().sqrt();
                [(a + scale) * f(c), (b + scale) * f(s)]
            })
            .collect()
    };
    let resample = |pts: &[[f64; 2]]| -> Vec<[f64; 2]> {
        let mut out = vec![pts[0]];
        let mut carry = 0.0;
        for w in pts.windows(2) {
            let seg = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
            let mut s = step - carry;
            while s <= seg {
                let t = s / seg;
                out.push([
                    w[0][0] + t * (w[1][0] - w[0][0]),
                    w[0][1] + t * (w[1][1] - w[0][1]),
                ]);
                s += step;
            }
            carry = seg - (s - step);
        }
        out.pop(); // the closing point repeats the first
        out
    };
    let lap = resample(&curve(0.0));
    let mut reverse = resample(&curve(lane));
    reverse.reverse();
    let mut path: Vec<[f64; 2]> = lap.iter().chain(&lap).copied().collect();
    path.extend(reverse);
    let m = path.len();
    let hill = |p: [f64; 2]| 1.5 * (p[0] / 70.0).sin() + 1.0 * (p[1] / 45.0).cos();
    let poses: Vec<Iso3> = (0..m)
        .map(|i| {
            let (p, q) = (path[i], path[(i + 1) % m]);
            let yaw = (q[1] - p[1]).atan2(q[0] - p[0]);
            let pitch = -(hill(q) - hill(p)).atan2(step);
            Isometry3::from_parts(
                Translation3::new(p[0], p[1], hill(p)),
                UnitQuaternion::from_euler_angles(0.0, pitch, yaw),
            )
        })
        .collect();
    let first_inv = poses[0].inverse();
    poses.iter().map(|p| first_inv * p).collect()
}

/// Position of a pose.
#[cfg(test)]
fn position(p: &Iso3) -> nalgebra::Vector3<f64> {
    p.translation.vector
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_loop_revisits_in_both_directions() {
        let t = Trajectory::generated("00");
        assert!(t.len() > 1500, "{}", t.len());
        assert!(
            (t.camera_poses[0].to_homogeneous() - Iso3::identity().to_homogeneous())
                .abs()
                .max()
                < 1e-9
        );
        let lidar = t.lidar_poses();
        let heading = |p: &Iso3| p.rotation * nalgebra::Vector3::x();
        // A later lap passes the first lap's poses in the same direction.
        let same = lidar[200..].iter().any(|p| {
            (position(p) - position(&lidar[10])).norm() < 0.5
                && heading(p).dot(&heading(&lidar[10])) > 0.99
        });
        assert!(same);
        // Steps of 0.8 m.
        let step = (position(&lidar[1]) - position(&lidar[0])).norm();
        assert!((step - 0.8).abs() < 0.05, "{step}");
        // The last lap runs the other way: some pose near frame 10 heads opposite.
        let opposite = lidar[200..].iter().any(|p| {
            (position(p) - position(&lidar[10])).norm() < 5.0
                && heading(p).dot(&heading(&lidar[10])) < -0.9
        });
        assert!(opposite);
        assert_ne!(Trajectory::generated("05").len(), t.len());
    }
}
