//! Deskewing against the simulator's motion distortion: a sweep cast column by column from a
//! moving sensor registers to an undistorted map of the same street far better once its
//! features are moved to the scan's timestamp.

use semgraph::{ClassMap, LabelledScan};
use semreg::math::pose_difference;
use semreg::{
    ClassPolicy, OdometryConfig, RegistrationConfig, SemanticConfig, Target, deskewed, register,
    scan_features,
};
use semsim::{FrameSimulator, SequenceOptions, Trajectory};

fn simulator(distorted: bool) -> FrameSimulator {
    let mut options = SequenceOptions::new("", "00");
    options.lidar.motion_distortion.enabled = distorted;
    FrameSimulator::new(&Trajectory::generated("00"), &options).unwrap()
}

fn labelled(sim: &FrameSimulator, frame: usize) -> LabelledScan {
    let s = sim.scan(frame);
    LabelledScan {
        scan: s.scan,
        labels: s.labels,
        dropped_non_finite: 0,
    }
}

/// Translation (m) and rotation (degrees) error of registering frame `frame + 1`'s sweep to
/// frame `frame`'s undistorted scan, from the true relative pose, with and without deskewing.
fn errors(frame: usize) -> [(f64, f64); 2] {
    let (still, moving) = (simulator(false), simulator(true));
    let config = OdometryConfig::default();
    let policy =
        ClassPolicy::semantic(&ClassMap::semantic_kitti(), &SemanticConfig::default()).unwrap();
    let target = Target::new(&scan_features(&labelled(&still, frame), &config, &policy));
    let truth = moving.sensor_pose(frame).inverse() * moving.sensor_pose(frame + 1);
    let sweep = scan_features(&labelled(&moving, frame + 1), &config, &policy);
    // The motion over the frame the sweep spans (constant velocity: the same as the last).
    let motion = moving.sensor_pose(frame).inverse() * moving.sensor_pose(frame + 1);
    [sweep.clone(), deskewed(&sweep, &motion)].map(|source| {
        let r = register(
            &source,
            &target,
            &policy,
            &truth,
            &RegistrationConfig::default(),
        )
        .unwrap();
        let (dt, dr) = pose_difference(&r.pose, &truth);
        (dt, dr.to_degrees())
    })
}

#[test]
fn a_deskewed_sweep_registers_to_the_still_scan() {
    // Frame 60: cruising at 8 m/s, 0.8 m of travel within the sweep.
    let [(raw_t, raw_r), (fixed_t, fixed_r)] = errors(60);
    // Measured: 0.126 m raw, 0.006 m deskewed.
    assert!(fixed_t < 0.03 && fixed_r < 0.1, "{fixed_t} m {fixed_r} deg");
    assert!(raw_t > 3.0 * fixed_t || raw_r > 3.0 * fixed_r);
}
