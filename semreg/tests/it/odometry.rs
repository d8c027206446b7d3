//! Scan-to-map odometry along the synthetic street, and degenerate scans.

use crate::common::{Street, empty_scan, street_pose};
use semgraph::ClassMap;
use semreg::math::{Iso3, pose_difference};
use semreg::{ClassPolicy, Deskew, Odometry, OdometryConfig, SemanticConfig};

/// The street's scans are cast from one pose each, as from a sensor standing still: no
/// motion distortion to compensate.
fn standing_sensor() -> OdometryConfig {
    OdometryConfig {
        deskew: Deskew::Off,
        ..OdometryConfig::default()
    }
}

#[test]
fn odometry_follows_a_curving_drive_within_5_cm() {
    let street = Street::new(5, 200.0);
    let truth: Vec<Iso3> = (0..15)
        .map(|i| {
            let s = i as f64;
            street_pose(1.1 * s, 0.02 * s * s, 0.004 * s * s)
        })
        .collect();
    let policy =
        ClassPolicy::semantic(&ClassMap::semantic_kitti(), &SemanticConfig::default()).unwrap();
    let mut odometry = Odometry::new(standing_sensor(), policy);
    for (i, pose) in truth.iter().enumerate() {
        let step = odometry.step(&street.scan(pose, 900, 0.01, i as u64));
        assert!(
            i == 0 || step.low_confidence.is_none(),
            "{i}: {:?}",
            step.low_confidence
        );
    }
    let start = truth[0].inverse();
    for (i, (found, pose)) in odometry.poses().iter().zip(&truth).enumerate() {
        let (dt, dr) = pose_difference(found, &(start * pose));
        assert!(
            dt < 0.05 && dr.to_degrees() < 0.2,
            "frame {i}: {dt} m, {} deg",
            dr.to_degrees()
        );
    }
}

#[test]
fn an_empty_scan_keeps_the_prediction_and_says_so() {
    let street = Street::new(5, 100.0);
    let mut odometry = Odometry::new(standing_sensor(), ClassPolicy::geometric());
    for i in 0..3 {
        odometry.step(&street.scan(&street_pose(i as f64, 0.0, 0.0), 600, 0.0, i));
    }
    let step = odometry.step(&empty_scan());
    let reason = step.low_confidence.expect("an empty scan is flagged");
    assert!(reason.contains("correspondences"), "{reason}");
    assert!(step.pose.to_homogeneous().iter().all(|v| v.is_finite()));
    // Constant velocity: one more metre along x.
    assert!(
        (step.pose.translation.x - 3.0).abs() < 0.05,
        "{}",
        step.pose.translation.x
    );
}
