//! A simulated drive in the KITTI-360 layout: it reads back through semgraph's KITTI-360
//! reader with the simulator's LiDAR poses, its labels are recovered from its windows, and
//! runs resume.

use crate::coarse_lidar;
use semgraph::dataset::SequenceDir;
use semgraph::kitti360::{Drive, RecoveryConfig, WindowKind, export_sequence};
use semgraph::labels::read_labels;
use semsim::{
    FrameSimulator, Kitti360Options, SequenceOptions, Trajectory, kitti360_class, simulate_kitti360,
};

const DRIVE: &str = "2013_05_28_drive_0003_sync";

fn options(root: &std::path::Path) -> Kitti360Options {
    let simulation = SequenceOptions {
        frames: Some(0..60),
        lidar: coarse_lidar(),
        jobs: 2,
        ..SequenceOptions::new("unused", "03")
    };
    Kitti360Options {
        window_frames: 20,
        ..Kitti360Options::new(root, DRIVE, simulation)
    }
}

#[test]
fn a_simulated_kitti360_drive_reads_back_with_its_poses_and_recovers_its_labels() {
    let dir = tempfile::tempdir().unwrap();
    let trajectory = Trajectory::generated("03");
    let opts = options(dir.path());
    let report = simulate_kitti360(&trajectory, &opts, &|_| {}).unwrap();
    assert_eq!((report.scans, report.windows), (60, 3), "{report:?}");
    assert!(report.window_points > 10_000, "{report:?}");

    let drive = Drive::new(dir.path(), DRIVE).unwrap();
    assert_eq!(drive.frames().unwrap(), (0..60).collect::<Vec<_>>());
    let windows = drive.windows().unwrap();
    assert_eq!(windows.len(), 6);
    assert!(
        windows
            .iter()
            .any(|w| w.kind == WindowKind::Dynamic && w.covers(45))
    );

    // The pose chain of the reader (IMU pose * cam0_to_pose * cam0_to_velo^-1) gives back
    // the simulator's LiDAR poses, and cam0_to_world is the LiDAR pose * cam0_to_velo.
    let simulator = FrameSimulator::new(&trajectory, &opts.simulation).unwrap();
    let lidar = drive.lidar_poses().unwrap();
    let camera = drive.camera_poses().unwrap();
    let cam0_to_velo = drive.calibration().unwrap().cam0_to_velo;
    assert_eq!(lidar.len(), trajectory.len());
    for frame in [0, 31, 59, trajectory.len() - 1] {
        let truth = simulator.sensor_pose(frame);
        let gap = |a: &semgraph::math::Iso3, b: &semgraph::math::Iso3| {
            (a.to_homogeneous() - b.to_homogeneous()).abs().max()
        };
        assert!(
            gap(lidar.get(frame).unwrap(), &truth) < 1e-6,
            "frame {frame}"
        );
        assert!(gap(camera.get(frame).unwrap(), &(truth * cam0_to_velo)) < 1e-6);
    }

    // Labels recovered from the windows against the simulator's true labels, next to the
    // share of the most common class (what labelling every point alike would score).
    let sequence = SequenceDir::new(&dir.path().join("semantickitti"), "03");
    let summary = export_sequence(&drive, &sequence, &RecoveryConfig::default(), &|_| {}).unwrap();
    assert_eq!(summary.frames, (0..60).collect::<Vec<_>>());
    let (mut right, mut total) = (0usize, 0usize);
    let mut counts = std::collections::BTreeMap::<u16, usize>::new();
    for frame in [2, 17, 33, 48] {
        let truth = simulator.scan(frame).labels;
        let recovered = read_labels(&sequence.labels(frame)).unwrap();
        assert_eq!(recovered.len(), truth.len());
        for (r, t) in recovered.iter().zip(&truth) {
            let class = kitti360_class(t.semantic());
            right += usize::from(r.semantic() == class);
            *counts.entry(class).or_default() += 1;
            total += 1;
        }
    }
    let recovered = right as f64 / total as f64;
    let majority = *counts.values().max().unwrap() as f64 / total as f64;
    eprintln!(
        "labels recovered: {:.2}% of {total} points (most common class: {:.1}%)",
        100.0 * recovered,
        100.0 * majority
    );
    assert!(recovered >= 0.98, "{recovered} (majority {majority})");

    // A rerun writes nothing; other settings are refused.
    let again = simulate_kitti360(&trajectory, &opts, &|_| {}).unwrap();
    assert_eq!((again.scans, again.windows), (0, 0));
    let mut other = options(dir.path());
    other.window_voxel = 0.2;
    let err = simulate_kitti360(&trajectory, &other, &|_| {}).unwrap_err();
    assert!(err.to_string().contains("window_voxel"), "{err}");
}

#[test]
fn invalid_window_options_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut opts = options(dir.path());
    opts.window_frames = 0;
    let err = simulate_kitti360(&Trajectory::generated("03"), &opts, &|_| {}).unwrap_err();
    assert!(matches!(err, semsim::Error::Config { .. }), "{err}");
    opts.window_frames = 20;
    opts.window_voxel = f32::NAN;
    let err = simulate_kitti360(&Trajectory::generated("03"), &opts, &|_| {}).unwrap_err();
    assert!(err.to_string().contains("window_voxel"), "{err}");
}
