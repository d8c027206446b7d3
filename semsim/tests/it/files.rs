//! The written files round-trip through semgraph's readers, and runs resume.

use crate::coarse_lidar;
use semgraph::calib::read_calib;
use semgraph::dataset::SequenceDir;
use semgraph::math::Iso3;
use semsim::{Phenomenon, SequenceOptions, Trajectory, simulate_sequence};

/// Largest difference in position (metres) and rotation (degrees) between two pose lists.
fn pose_gap(a: &[Iso3], b: &[Iso3]) -> (f64, f64) {
    a.iter().zip(b).fold((0.0, 0.0), |(dp, dr), (p, q)| {
        let t = (p.translation.vector - q.translation.vector).norm();
        let r = (p.rotation.inverse() * q.rotation).angle().to_degrees();
        (dp.max(t), dr.max(r))
    })
}

fn options(out: &std::path::Path) -> SequenceOptions {
    SequenceOptions {
        stride: 40,
        frames: Some(0..200),
        lidar: coarse_lidar(),
        predicted_labels: true,
        jobs: 2,
        ..SequenceOptions::new(out, "03")
    }
}

#[test]
fn sequence_files_round_trip_through_semgraph() {
    let dir = tempfile::tempdir().unwrap();
    let trajectory = Trajectory::generated("03");
    let opts = options(dir.path());
    let report = simulate_sequence(&trajectory, &opts, &|_| {}).unwrap();
    assert_eq!((report.written, report.skipped), (5, 0));

    let seq = SequenceDir::new(dir.path(), "03");
    assert_eq!(seq.frames().unwrap(), vec![0, 40, 80, 120, 160]);
    // The poses are the sensor's: the trajectory's, moved by the body's pitch, roll and
    // vibration (a few tenths of a degree, millimetres).
    let poses = seq.camera_poses().unwrap();
    assert_eq!(poses.len(), trajectory.len());
    let (dp, dr) = pose_gap(&poses, &trajectory.camera_poses);
    eprintln!("poses.txt vs the trajectory: {dp:.4} m, {dr:.3} deg");
    assert!(dp < 0.05 && dr < 2.0 && dr > 0.01, "{dp} m, {dr} deg");
    // semsim.json says what was on.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(seq.root.join("semsim.json")).unwrap())
            .unwrap();
    for p in Phenomenon::ALL {
        assert_eq!(json["phenomena"][p.name()], true, "{p}");
    }
    assert_eq!(json["scan_timestamp"], "middle of the sweep");
    let tr = read_calib(&seq.calib()).unwrap();
    assert!(
        (tr.to_homogeneous() - trajectory.tr.to_homogeneous())
            .abs()
            .max()
            < 1e-9
    );

    let mut points = 0;
    for frame in seq.frames().unwrap() {
        let scan = seq.read_frame(frame).unwrap();
        assert_eq!(scan.dropped_non_finite, 0);
        assert!(scan.scan.len() > 10_000, "{}", scan.scan.len());
        points += scan.scan.len();
        // Points are in the LiDAR frame: within range, the ground about 1.73 m below.
        assert!(scan.scan.xyz.iter().all(|p| {
            let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            (2.0..121.0).contains(&r)
        }));
        let road_z: Vec<f32> = scan
            .labels
            .iter()
            .zip(&scan.scan.xyz)
            .filter(|(l, p)| l.semantic() == 40 && p[0].hypot(p[1]) < 8.0)
            .map(|(_, p)| p[2])
            .collect();
        let mean = road_z.iter().sum::<f32>() / road_z.len().max(1) as f32;
        assert!((mean + 1.73).abs() < 0.25, "road at z = {mean}");
        assert!(scan.scan.remission.iter().all(|r| (0.0..=1.0).contains(r)));
        // Things carry instance ids, stuff does not.
        for l in &scan.labels {
            let thing = matches!(l.semantic(), 10 | 18 | 20 | 30 | 71 | 80 | 81 | 252..=259);
            assert_eq!(l.instance() != 0, thing, "class {}", l.semantic());
        }
        let predicted = seq
            .clone()
            .with_labels_dir("predictions")
            .read_frame(frame)
            .unwrap();
        assert_eq!(predicted.labels.len(), scan.labels.len());
    }
    assert_eq!(report.points, points);
}

#[test]
fn runs_resume_and_refuse_other_settings() {
    let dir = tempfile::tempdir().unwrap();
    let trajectory = Trajectory::generated("03");
    let opts = options(dir.path());
    simulate_sequence(&trajectory, &opts, &|_| {}).unwrap();
    let seq = SequenceDir::new(dir.path(), "03");
    let before = std::fs::read(seq.velodyne(80)).unwrap();
    std::fs::remove_file(seq.velodyne(80)).unwrap();
    std::fs::remove_file(seq.clone().with_labels_dir("predictions").labels(120)).unwrap();
    let report = simulate_sequence(&trajectory, &opts, &|_| {}).unwrap();
    assert_eq!((report.written, report.skipped), (1, 4));
    // Deterministic: the regenerated scan is byte-identical.
    assert_eq!(std::fs::read(seq.velodyne(80)).unwrap(), before);
    assert!(
        seq.clone()
            .with_labels_dir("predictions")
            .labels(120)
            .exists()
    );
    // No temporary files left behind.
    let leftovers = std::fs::read_dir(seq.root.join("velodyne"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "tmp")
        })
        .count();
    assert_eq!(leftovers, 0);
    // A run that has deleted its scans checks the folder's record alone.
    semsim::check_sequence_settings(&trajectory, &opts).unwrap();
    let elsewhere = Trajectory::generated("05");
    let err = semsim::check_sequence_settings(&elsewhere, &opts).unwrap_err();
    assert!(err.to_string().contains("trajectory"), "{err}");

    let other = semsim::SequenceOptions {
        world: semsim::WorldConfig {
            seed: 5,
            ..Default::default()
        },
        ..opts
    };
    let err = simulate_sequence(&trajectory, &other, &|_| {}).unwrap_err();
    assert!(err.to_string().contains("semsim.json"), "{err}");
    let err = semsim::check_sequence_settings(&trajectory, &other).unwrap_err();
    assert!(err.to_string().contains("seed"), "{err}");
    let mut bad = options(dir.path());
    bad.world.parked_cars.occupancy = 1.5;
    let err = simulate_sequence(&trajectory, &bad, &|_| {}).unwrap_err();
    assert!(err.to_string().contains("occupancy"), "{err}");
}

#[test]
fn kitti_poses_are_written_unchanged_but_for_vibration_and_calib_unchanged() {
    let Some(kitti) = crate::shared_kitti() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let trajectory = Trajectory::kitti(&kitti, "08").unwrap();
    let source = semgraph::poses::read_poses(&kitti.join("poses/08.txt")).unwrap();
    let mut opts = SequenceOptions {
        frames: Some(0..1),
        lidar: coarse_lidar(),
        ..SequenceOptions::new(dir.path().join("still"), "08")
    };
    opts.set_phenomenon(Phenomenon::BodyMotion, false);
    simulate_sequence(&trajectory, &opts, &|_| {}).unwrap();
    let still = SequenceDir::new(&dir.path().join("still"), "08");
    let written = still.camera_poses().unwrap();
    assert_eq!(written.len(), 4071);
    let (dp, dr) = pose_gap(&written, &source);
    assert!(dp < 1e-4 && dr < 1e-3, "{dp} m, {dr} deg");
    // KITTI's poses carry the measured attitude: body motion only adds the vibration.
    opts.set_phenomenon(Phenomenon::BodyMotion, true);
    opts.out = dir.path().to_path_buf();
    simulate_sequence(&trajectory, &opts, &|_| {}).unwrap();
    let seq = SequenceDir::new(dir.path(), "08");
    let (dp, dr) = pose_gap(&seq.camera_poses().unwrap(), &source);
    eprintln!("KITTI 08 with vibration vs its poses: {dp:.4} m, {dr:.3} deg");
    assert!(dp < 0.02 && dr < 0.25, "{dp} m, {dr} deg");
    let tr = read_calib(&kitti.join("calib/08.txt")).unwrap();
    let back = read_calib(&seq.calib()).unwrap();
    let d = (tr.to_homogeneous() - back.to_homogeneous()).abs().max();
    eprintln!("calib round trip: {d:e}");
    assert!(d < 1e-6, "{d}");
    assert_eq!(seq.frames().unwrap(), vec![0]);
}
