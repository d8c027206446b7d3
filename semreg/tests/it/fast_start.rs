//! Regression test: the second scan is registered from the identity (no motion is known
//! yet), and at driving speed its motion is well beyond the 1 m neighbourhoods, which a
//! round of association closes only part of. With 10 rounds the odometry stopped 0.42 m
//! short on real KITTI 02 (1.53 m a frame) and about 1 m short on these streets.

use crate::common::{Street, street_pose};
use semgraph::ClassMap;
use semreg::math::pose_difference;
use semreg::{ClassPolicy, Deskew, Odometry, OdometryConfig, SemanticConfig};

#[test]
fn a_fast_first_motion_is_registered_within_2_cm() {
    let policy =
        ClassPolicy::semantic(&ClassMap::semantic_kitti(), &SemanticConfig::default()).unwrap();
    // Scans cast from one pose each: nothing to deskew.
    let config = OdometryConfig {
        deskew: Deskew::Off,
        ..OdometryConfig::default()
    };
    for (seed, forward) in [(3, 1.6), (5, 2.0)] {
        let street = Street::new(seed, 150.0);
        let (a, b) = (street_pose(0.0, 0.0, 0.0), street_pose(forward, 0.2, 0.04));
        let mut odometry = Odometry::new(config.clone(), policy.clone());
        odometry.step(&street.scan(&a, 1200, 0.01, 1));
        let step = odometry.step(&street.scan(&b, 1200, 0.01, 2));
        let (dt, dr) = pose_difference(&step.pose, &(a.inverse() * b));
        assert!(
            dt < 0.02 && dr.to_degrees() < 0.1,
            "street {seed}, {forward} m: off by {dt:.3} m and {:.3} deg",
            dr.to_degrees()
        );
    }
}
