//! Odometry and SLAM over scans streamed from the simulator.

use semeval::ate::{Alignment, ate};
use semgraph::ClassMap;
use semgraph::math::Iso3;
use semreg::math::pose_difference;
use semreg::{BeamLayout, ClassPolicy, OdometryConfig, SemanticConfig, run_odometry};
use semsim::{LidarConfig, SequenceOptions, Trajectory};
use xtask::pipeline::SimulatedScans;

/// Consecutive simulated scans of a generated drive (every phenomenon on: motion
/// distortion, body motion, ray drop, ...), registered scan to map: each frame-to-frame
/// motion within 5 cm and 0.2 degrees of the truth, the whole stretch within 10 cm ATE.
#[test]
fn consecutive_simulated_scans_are_tracked() {
    let trajectory = Trajectory::generated("00");
    let mut lidar = LidarConfig::hdl64();
    // A quarter of the columns keeps the test fast; the rings are the HDL-64E's.
    lidar.azimuth_steps = 1024;
    // Every phenomenon on (the default).
    let options = SequenceOptions {
        frames: Some(0..12),
        lidar: lidar.clone(),
        ..SequenceOptions::new("", "00")
    };
    let scans = SimulatedScans::new(&trajectory, &options).unwrap();
    let config = OdometryConfig {
        beams: BeamLayout::new(lidar.elevations_deg.clone()).unwrap(),
        ..OdometryConfig::default()
    };
    let policy =
        ClassPolicy::semantic(&ClassMap::semantic_kitti(), &SemanticConfig::default()).unwrap();
    let run = run_odometry(&scans, config, policy, &mut |_| {}).unwrap();
    assert_eq!(run.frames, (0..12).collect::<Vec<_>>());
    let truth = scans.ground_truth();
    let camera = truth.camera.as_ref().unwrap();
    let estimate = truth.to_camera_frame(&run.poses);
    for k in 1..camera.len() {
        let moved = |poses: &[Iso3]| poses[k - 1].inverse() * poses[k];
        let (dt, dr) = pose_difference(&moved(&estimate), &moved(camera));
        assert!(
            dt < 0.05 && dr.to_degrees() < 0.2,
            "frame {k}: {dt:.3} m, {:.3} deg",
            dr.to_degrees()
        );
    }
    let report = ate(&estimate, camera, Alignment::Se3).unwrap();
    assert!(report.rmse < 0.1, "ATE {}", report.rmse);
}
