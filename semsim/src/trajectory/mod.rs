//! Trajectories to simulate along: the real KITTI ground truth, or built-in generated loops.

mod level;
mod route;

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
    /// `calib.txt` with a `Tr:` line), e.g. `../shared/kitti`, its heights levelled where
    /// the drive passes a place twice ([`Trajectory::levelled`]).
    Kitti(PathBuf),
    /// A built-in generated drive through a street grid (see [`Trajectory::generated`]),
    /// needing no files.
    Generated,
}

/// The camera-frame poses of a sequence and its LiDAR-to-camera calibration.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Where the poses came from (a poses file's canonical path), for messages and records.
    pub name: String,
    /// One camera-frame pose per frame (what `poses.txt` holds).
    pub camera_poses: Vec<Iso3>,
    /// LiDAR to camera (`Tr` of `calib.txt`).
    pub tr: Iso3,
    /// Whether the poses carry the car's measured attitude (KITTI's GPS/IMU), so that body
    /// pitch and roll are not derived again from the accelerations.
    pub measured_attitude: bool,
}

/// The shortest block side of a generated drive scaled down to a short drive (metres).
const MIN_BLOCK: f64 = 40.0;

/// A KITTI-like LiDAR-to-camera transform (x forward, y left, z up to the camera's x right,
/// y down, z forward; the camera 27 cm ahead of and 8 cm below the Velodyne).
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
            TrajectorySource::Kitti(dir) => Ok(Self::kitti(dir, sequence)?.levelled()),
            TrajectorySource::Generated => Ok(Self::generated(sequence)),
        }
    }

    /// The KITTI ground truth of `sequence` from `dir/poses/NN.txt` and `dir/calib/NN.txt`,
    /// as recorded ([`Trajectory::load`] levels it).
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
        // The file's canonical path, so that a folder's settings record names the same
        // poses however the dataset folder was given (relative, absolute, through a link).
        let name = std::fs::canonicalize(&poses_path).unwrap_or(poses_path);
        Ok(Trajectory {
            name: name.display().to_string(),
            camera_poses,
            tr,
            measured_attitude: true,
        })
    }

    /// A generated drive for `sequence` through a grid of 3 x 3 junctions (block sizes
    /// varying with the sequence name): once round the outside, then through the middle
    /// streets, partly in the same direction as before and partly in the opposite one, and
    /// back round part of the outside the other way. Straight streets run through
    /// junctions; corners are 10 m arcs; the car keeps 1.25 m right of a street's centre
    /// line (so opposite-direction revisits are 2.5 m apart, inside the protocol's 3 m),
    /// cruises at 8 m/s, slows to take corners at 2 m/s^2 of lateral acceleration, and
    /// brakes and accelerates at 1.5 m/s^2, over gentle hills. 10 poses a second.
    pub fn generated(sequence: &str) -> Trajectory {
        Self::generated_scaled(sequence, 1.0)
    }

    /// A generated drive for `sequence` of exactly `frames` poses: the route of
    /// [`Trajectory::generated`] through blocks scaled until the drive is at least that
    /// long (never below 40 m a block), then cut. Simulates a dataset's drives at their
    /// lengths, as KITTI-360's 1,031 to 19,240 frames.
    pub fn generated_frames(sequence: &str, frames: usize) -> Trajectory {
        let natural = Self::generated(sequence);
        let [a, b] = Self::blocks(sequence);
        let mut scale = (frames as f64 / natural.len() as f64).max(MIN_BLOCK / a.min(b));
        let mut trajectory = Self::generated_scaled(sequence, scale);
        // Corners take the same time at any scale, so a few steps settle the length.
        while trajectory.len() < frames {
            scale *= 1.01 * frames as f64 / trajectory.len() as f64;
            trajectory = Self::generated_scaled(sequence, scale);
        }
        trajectory.camera_poses.truncate(frames);
        trajectory
    }

    /// The block length and width of `sequence`'s grid (metres).
    fn blocks(sequence: &str) -> [f64; 2] {
        let h = sequence
            .bytes()
            .fold(0x5eed_u64, |acc, b| mix(acc ^ u64::from(b)));
        [90.0 + (h % 61) as f64, 70.0 + ((h >> 8) % 41) as f64]
    }

    /// The generated drive of `sequence` through its blocks scaled by `scale`.
    fn generated_scaled(sequence: &str, scale: f64) -> Trajectory {
        let [a, b] = Self::blocks(sequence).map(|side| side * scale);
        let lidar = route::drive(&route::GRID_ROUTE, [a, b]);
        let tr = default_tr();
        Trajectory {
            name: format!("generated drive {sequence} ({:.0} x {:.0} m blocks)", a, b),
            camera_poses: camera_poses(&lidar, &tr),
            tr,
            measured_attitude: false,
        }
    }

    /// The trajectory with its heights levelled where the drive passes a place twice, what
    /// a measured trajectory needs before a world is laid along it: GPS/INS height drifts
    /// by metres between two visits of one place (a median 2.6 m on KITTI 08, 3.2 m on
    /// 09), and one ground cannot be at two heights. Each frame within 6 m in the plane of
    /// the path driven 50 m or more before it is tied to that path's height there, and the
    /// least-squares heights keep every step's recorded climb as far as the ties allow.
    /// Unchanged (name included) when the drive never comes back; otherwise its name says
    /// how many frames were tied.
    pub fn levelled(self) -> Trajectory {
        let (lidar, ties) = level::level(&self.lidar_poses());
        if ties == 0 {
            return self;
        }
        Trajectory {
            name: format!(
                "{} (heights levelled at {ties} revisited frames)",
                self.name
            ),
            camera_poses: camera_poses(&lidar, &self.tr),
            ..self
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

    /// A straight drive along x at `speed(t)` m/s, `frames` poses at 10 Hz (test scenes).
    #[cfg(test)]
    pub(crate) fn straight(frames: usize, speed: impl Fn(f64) -> f64) -> Trajectory {
        let mut x = 0.0;
        let lidar: Vec<Iso3> = (0..frames)
            .map(|k| {
                let p = Isometry3::translation(x, 0.0, 0.0);
                x += speed(k as f64 / 10.0) / 10.0;
                p
            })
            .collect();
        let tr = default_tr();
        Trajectory {
            name: "straight".into(),
            camera_poses: camera_poses(&lidar, &tr),
            tr,
            measured_attitude: false,
        }
    }

    /// The LiDAR poses (`Tr^-1 * P * Tr`), in the world of the first LiDAR frame (z up).
    pub fn lidar_poses(&self) -> Vec<Iso3> {
        lidar_poses(&self.camera_poses, &self.tr)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use semgraph::pairs::protocol_distance;

    /// Pairs of frames at least 100 apart within the protocol's 3 m, with the cosine of
    /// their heading difference.
    fn revisits(t: &Trajectory) -> Vec<(usize, usize, f64)> {
        let heading = |p: &Iso3| p.rotation * nalgebra::Vector3::x();
        let lidar = t.lidar_poses();
        let mut out = Vec::new();
        for i in (0..t.len()).step_by(5) {
            for j in (i + 100..t.len()).step_by(5) {
                if protocol_distance(&t.camera_poses[i], &t.camera_poses[j]) <= 3.0 {
                    out.push((i, j, heading(&lidar[i]).dot(&heading(&lidar[j]))));
                }
            }
        }
        out
    }

    #[test]
    fn generated_drives_revisit_in_both_directions_and_cross_at_junctions() {
        let t = Trajectory::generated("00");
        assert!(t.len() > 1500, "{}", t.len());
        assert!(
            (t.camera_poses[0].to_homogeneous() - Iso3::identity().to_homogeneous())
                .abs()
                .max()
                < 1e-9
        );
        let pairs = revisits(&t);
        let same = pairs.iter().filter(|p| p.2 > 0.95).count();
        let opposite = pairs.iter().filter(|p| p.2 < -0.95).count();
        let crossing = pairs.iter().filter(|p| p.2.abs() < 0.3).count();
        eprintln!("revisits: {same} same direction, {opposite} opposite, {crossing} crossing");
        assert!(
            same >= 50 && opposite >= 20 && crossing >= 2,
            "{same} {opposite} {crossing}"
        );
        // Straight streets at cruising speed: 0.8 m a frame.
        let lidar = t.lidar_poses();
        let step = (lidar[20].translation.vector - lidar[19].translation.vector).norm();
        assert!((step - 0.8).abs() < 0.01, "{step}");
        assert_ne!(Trajectory::generated("05").len(), t.len());
    }

    #[test]
    fn a_generated_drive_can_have_any_length() {
        for frames in [600, 1031, 6743] {
            let t = Trajectory::generated_frames("07", frames);
            assert_eq!(t.len(), frames);
            // Still a loop through the grid: it comes back near its start.
            assert!(revisits(&t).len() >= 10, "{frames} frames");
        }
        let long = Trajectory::generated_frames("07", 6743);
        assert_ne!(long.name, Trajectory::generated("07").name);
    }

    #[test]
    fn a_kitti_trajectory_is_named_the_same_however_its_folder_is_given() {
        let dir = tempfile::tempdir().unwrap();
        let kitti = dir.path().join("kitti");
        std::fs::create_dir_all(kitti.join("poses")).unwrap();
        std::fs::create_dir_all(kitti.join("calib")).unwrap();
        let identity = "1 0 0 0 0 1 0 0 0 0 1 0\n";
        std::fs::write(kitti.join("poses/00.txt"), identity.repeat(2)).unwrap();
        std::fs::write(kitti.join("calib/00.txt"), format!("Tr: {identity}")).unwrap();
        let direct = Trajectory::kitti(&kitti, "00").unwrap();
        let roundabout = Trajectory::kitti(&kitti.join("poses/../."), "00").unwrap();
        assert_eq!(direct.name, roundabout.name);
        assert!(!direct.name.contains(".."), "{}", direct.name);
    }
}
