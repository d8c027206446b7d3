//! Per-scan labels from KITTI-360's annotated windows: each scan point, moved into the world
//! by the LiDAR pose it was measured from ([`ScanPose`]), takes the label of the nearest
//! annotated point within a radius, among the windows that cover the frame; farther points
//! are unlabelled (0).

use super::FramePoses;
use super::ply::{PlyWindow, read_ply_window};
use super::windows::{WindowFile, WindowKind};
use crate::labels::Label;
use crate::math::{Iso3, sweep_fraction};
use crate::scan::Scan;
use crate::{Error, Result};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

/// A kd-tree over annotated points; item `i` is the `i`-th point.
type Tree = ImmutableKdTree<f32, 3>;

/// How scan points find their labels (see [`recover_labels`]).
#[derive(Clone, Debug, PartialEq)]
pub struct RecoveryConfig {
    /// A scan point takes the label of the nearest annotated point within this distance, in
    /// metres; 0.5.
    pub radius: f32,
    /// A dynamic point labels the frames within this many frames of its `timestamp`; 0, only
    /// the frame it was seen in (a moving car is somewhere else one frame later).
    pub dynamic_frames: usize,
    /// Move each point into the world from the pose of its own time in the sweep
    /// ([`ScanPose::sweep`]), not from the frame's pose: KITTI-360's raw scans are not
    /// motion-compensated, and its windows are. On by default.
    pub compensate_motion: bool,
}

impl Default for RecoveryConfig {
    fn default() -> Self {
        RecoveryConfig {
            radius: 0.5,
            dynamic_frames: 0,
            compensate_motion: true,
        }
    }
}

/// The LiDAR pose (LiDAR to world) a scan's points were measured from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ScanPose {
    /// Every point from one pose: a still sensor, or a scan already motion-compensated.
    Fixed(Iso3),
    /// A spinning sensor's sweep: the point at sweep fraction `u` ([`sweep_fraction`]) was
    /// measured from the pose at the frame's timestamp, `at`, interpolated towards the
    /// previous frame's (`u < 0`) or the next frame's (`u > 0`) by `|u|`, the rotation
    /// slerped and the translation lerped.
    Sweep {
        /// The previous frame's pose.
        previous: Iso3,
        /// The frame's pose, at the scan's timestamp.
        at: Iso3,
        /// The next frame's pose.
        next: Iso3,
    },
}

impl ScanPose {
    /// The sweep of `frame` from the frame poses: [`ScanPose::Sweep`] when the frames before
    /// and after have poses, else [`ScanPose::Fixed`] at the frame's pose (KITTI-360 has no
    /// pose where the car stood still, so a frame without neighbours barely moved).
    ///
    /// # Errors
    /// [`Error::NoPose`] when `frame` has no pose.
    pub fn sweep(poses: &FramePoses, frame: usize) -> Result<ScanPose> {
        let at = *poses.get(frame)?;
        let neighbour = |f: Option<usize>| f.and_then(|f| poses.get(f).ok()).copied();
        Ok(
            match (
                neighbour(frame.checked_sub(1)),
                neighbour(frame.checked_add(1)),
            ) {
                (Some(previous), Some(next)) => ScanPose::Sweep { previous, at, next },
                _ => ScanPose::Fixed(at),
            },
        )
    }

    /// The world position of the scan point `p`.
    pub fn to_world(&self, p: &[f32; 3]) -> nalgebra::Point3<f64> {
        let point = nalgebra::Point3::from(p.map(f64::from));
        match self {
            ScanPose::Fixed(pose) => pose * point,
            ScanPose::Sweep { previous, at, next } => {
                let u = f64::from(sweep_fraction(p));
                let pose = if u < 0.0 {
                    at.lerp_slerp(previous, -u)
                } else {
                    at.lerp_slerp(next, u)
                };
                pose * point
            }
        }
    }
}

/// A window's annotated points, ready for label look-ups: a static window with its kd-tree
/// (built once, used by every frame it covers), a dynamic one with its points in timestamp
/// order (a frame's few points get a tree of their own).
#[derive(Debug)]
pub struct AnnotatedWindow {
    file: WindowFile,
    points: PlyWindow,
    tree: Option<Tree>,
}

impl AnnotatedWindow {
    /// Reads a window file (see [`read_ply_window`]).
    ///
    /// # Errors
    /// As [`read_ply_window`] and [`AnnotatedWindow::new`].
    pub fn read(file: WindowFile) -> Result<AnnotatedWindow> {
        let points = read_ply_window(&file.path)?;
        AnnotatedWindow::new(file, points)
    }

    /// Prepares the points of `file` for look-ups.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the file when a dynamic window has no timestamps, or a
    /// window holds more points than a kd-tree may (2^32).
    pub fn new(file: WindowFile, mut points: PlyWindow) -> Result<AnnotatedWindow> {
        let context = || file.path.display().to_string();
        let tree = match file.kind {
            WindowKind::Static if points.xyz.is_empty() => None,
            WindowKind::Static => {
                Some(build_tree(&points.xyz).map_err(|reason| Error::invalid(context(), reason))?)
            }
            WindowKind::Dynamic => {
                let Some(stamps) = &points.timestamps else {
                    return Err(Error::invalid(
                        context(),
                        "a dynamic window without a `timestamp` property",
                    ));
                };
                let mut order: Vec<usize> = (0..stamps.len()).collect();
                order.sort_by_key(|&i| stamps[i]);
                points = PlyWindow {
                    xyz: order.iter().map(|&i| points.xyz[i]).collect(),
                    labels: order.iter().map(|&i| points.labels[i]).collect(),
                    timestamps: Some(order.iter().map(|&i| stamps[i]).collect()),
                };
                None
            }
        };
        Ok(AnnotatedWindow { file, points, tree })
    }

    /// The window's file and frames.
    pub fn file(&self) -> &WindowFile {
        &self.file
    }

    /// The number of annotated points.
    pub fn len(&self) -> usize {
        self.points.xyz.len()
    }

    /// Whether the window has no annotated points.
    pub fn is_empty(&self) -> bool {
        self.points.xyz.is_empty()
    }

    /// The points that label `frame`: all of a static window's, and those of a dynamic
    /// window whose timestamp is within `dynamic_frames` of it (a contiguous run, since they
    /// are in timestamp order). `None` when the window does not cover the frame or no point
    /// labels it.
    fn points_for(&self, frame: usize, dynamic_frames: usize) -> Result<Option<FramePoints<'_>>> {
        if !self.file.covers(frame) || self.is_empty() {
            return Ok(None);
        }
        if let Some(tree) = &self.tree {
            return Ok(Some(FramePoints {
                tree: TreeRef::Shared(tree),
                labels: &self.points.labels,
            }));
        }
        let stamps = self.points.timestamps.as_deref().unwrap_or_default();
        let at = |f: usize| i64::try_from(f).unwrap_or(i64::MAX);
        let lo = stamps.partition_point(|&t| t < at(frame.saturating_sub(dynamic_frames)));
        let hi = stamps.partition_point(|&t| t <= at(frame.saturating_add(dynamic_frames)));
        if lo == hi {
            return Ok(None);
        }
        let tree = build_tree(&self.points.xyz[lo..hi])
            .map_err(|reason| Error::invalid(self.file.path.display().to_string(), reason))?;
        Ok(Some(FramePoints {
            tree: TreeRef::Owned(tree),
            labels: &self.points.labels[lo..hi],
        }))
    }
}

/// A kd-tree built once for a window, or for one frame.
enum TreeRef<'a> {
    Shared(&'a Tree),
    Owned(Tree),
}

/// The annotated points that label one frame, from one window.
struct FramePoints<'a> {
    tree: TreeRef<'a>,
    labels: &'a [Label],
}

impl FramePoints<'_> {
    /// The squared distance to, and the label of, the nearest point.
    fn nearest(&self, q: &[f32; 3]) -> (f32, Label) {
        let tree = match &self.tree {
            TreeRef::Shared(tree) => tree,
            TreeRef::Owned(tree) => tree,
        };
        let found = tree
            .query(q)
            .nearest_one::<SquaredEuclidean<f32>>()
            .execute();
        (found.distance, self.labels[found.item as usize])
    }
}

/// A kd-tree over `xyz` (not empty).
fn build_tree(xyz: &[[f32; 3]]) -> Result<Tree, String> {
    Tree::new_from_slice(xyz).map_err(|e| format!("cannot index its points: {e}"))
}

/// Labels the points of `scan`, taken at `frame` from `pose` (see [`ScanPose`]), from
/// the annotated windows that cover the frame (others in `windows` are skipped): each point,
/// moved into the world, takes the label of the nearest annotated point within
/// `config.radius` (static points, and dynamic points seen within `config.dynamic_frames`
/// of the frame); a point with none that near gets label 0, unlabelled. Where windows
/// overlap, the nearest point of any of them decides.
///
/// # Errors
/// [`Error::Invalid`] naming a dynamic window whose points of the frame cannot be indexed.
pub fn recover_labels(
    scan: &Scan,
    pose: &ScanPose,
    frame: usize,
    windows: &[AnnotatedWindow],
    config: &RecoveryConfig,
) -> Result<Vec<Label>> {
    let mut sources = Vec::new();
    for window in windows {
        sources.extend(window.points_for(frame, config.dynamic_frames)?);
    }
    let max_squared = config.radius * config.radius;
    Ok(scan
        .xyz
        .par_iter()
        .map(|p| {
            let q = pose.to_world(p);
            let q = [q.x, q.y, q.z].map(|v| v as f32);
            sources
                .iter()
                .map(|source| source.nearest(&q))
                .filter(|&(d, _)| d <= max_squared)
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map_or(Label::default(), |(_, label)| label)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn window(kind: WindowKind, points: PlyWindow) -> AnnotatedWindow {
        let file = WindowFile {
            first: 10,
            last: 20,
            kind,
            path: PathBuf::from("w.ply"),
        };
        AnnotatedWindow::new(file, points).unwrap()
    }

    #[test]
    fn dynamic_points_label_only_their_frames_and_outside_frames_get_nothing() {
        // A car seen at x = 0 in frame 12 and at x = 10 in frame 13.
        let dynamic = window(
            WindowKind::Dynamic,
            PlyWindow {
                xyz: vec![[10.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
                labels: vec![Label::new(26, 2), Label::new(26, 1)],
                timestamps: Some(vec![13, 12]),
            },
        );
        let scan = Scan {
            xyz: vec![[0.1, 0.0, 0.0], [10.1, 0.0, 0.0]],
            remission: vec![0.0; 2],
        };
        let pose = ScanPose::Fixed(Iso3::identity());
        let labels = |frame, dynamic_frames| {
            let config = RecoveryConfig {
                dynamic_frames,
                ..RecoveryConfig::default()
            };
            recover_labels(&scan, &pose, frame, std::slice::from_ref(&dynamic), &config).unwrap()
        };
        assert_eq!(labels(12, 0), [Label::new(26, 1), Label(0)]);
        assert_eq!(labels(13, 0), [Label(0), Label::new(26, 2)]);
        assert_eq!(labels(12, 1), [Label::new(26, 1), Label::new(26, 2)]);
        assert_eq!(labels(21, 1), [Label(0), Label(0)]);
    }

    #[test]
    fn a_sweep_point_is_moved_from_the_pose_of_its_own_time() {
        // One metre a frame along x, yawing 0.2 rad a frame; frame 5 has no neighbours.
        let pose = |k: f64| {
            Iso3::new(
                nalgebra::Vector3::new(k, 0.0, 0.0),
                nalgebra::Vector3::z() * 0.2 * k,
            )
        };
        let poses = FramePoses::new(
            "poses.txt",
            [0, 1, 2, 5]
                .map(|k| (k, pose(k as f64)))
                .into_iter()
                .collect(),
        );
        let sweep = ScanPose::sweep(&poses, 1).unwrap();
        // Ahead is measured at the timestamp; left a quarter sweep before, right after.
        for (p, u) in [
            ([4.0, 0.0, 0.0], 0.0),
            ([0.0, 3.0, 0.0], -0.25),
            ([0.0, -3.0, 1.0], 0.25),
        ] {
            let at = pose(1.0 + u) * nalgebra::Point3::from(p.map(f64::from));
            assert!((sweep.to_world(&p) - at).norm() < 1e-6, "{p:?}");
        }
        assert_eq!(
            ScanPose::sweep(&poses, 5).unwrap(),
            ScanPose::Fixed(pose(5.0))
        );
        assert!(matches!(
            ScanPose::sweep(&poses, 3),
            Err(Error::NoPose { frame: 3, .. })
        ));
    }

    #[test]
    fn a_dynamic_window_needs_timestamps() {
        let file = WindowFile {
            first: 0,
            last: 1,
            kind: WindowKind::Dynamic,
            path: PathBuf::from("d.ply"),
        };
        let err = AnnotatedWindow::new(file, PlyWindow::default()).unwrap_err();
        assert!(err.to_string().starts_with("d.ply: "), "{err}");
    }
}
