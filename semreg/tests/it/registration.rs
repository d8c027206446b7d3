//! Registration recovers known transforms and its fitness tells right from wrong.

use crate::common::{Street, street_pose};
use semgraph::ClassMap;
use semreg::math::{Iso3, pose_difference};
use semreg::{
    ClassPolicy, FitnessThresholds, OdometryConfig, RegistrationConfig, SemanticConfig, Target,
    register, scan_features,
};

fn semantic() -> ClassPolicy {
    ClassPolicy::semantic(&ClassMap::semantic_kitti(), &SemanticConfig::default()).unwrap()
}

fn assert_close(found: &Iso3, truth: &Iso3, metres: f64, degrees: f64) {
    let (dt, dr) = pose_difference(found, truth);
    assert!(
        dt <= metres && dr.to_degrees() <= degrees,
        "off by {dt:.4} m and {:.4} deg",
        dr.to_degrees()
    );
}

#[test]
fn a_transformed_copy_is_registered_back_within_2_cm_and_0_1_degrees() {
    let street = Street::new(7, 150.0);
    let scan = street.scan(&street_pose(0.0, 0.0, 0.0), 900, 0.0, 1);
    for policy in [semantic(), ClassPolicy::geometric()] {
        let features = scan_features(&scan, &OdometryConfig::default(), &policy);
        let target = Target::new(&features);
        // The copy is the scan seen from a sensor moved by `truth`.
        let truth = Iso3::new(
            nalgebra::Vector3::new(0.8, -0.3, 0.05),
            nalgebra::Vector3::new(0.0, 0.01, 0.06),
        );
        let copy = features.transformed(&truth.inverse());
        let r = register(
            &copy,
            &target,
            &policy,
            &Iso3::identity(),
            &RegistrationConfig::default(),
        )
        .unwrap();
        assert_close(&r.pose, &truth, 0.02, 0.1);
        assert!(r.well_conditioned);
    }
}

#[test]
fn a_resimulated_pair_is_registered_within_2_cm_and_0_1_degrees() {
    let street = Street::new(3, 150.0);
    let (a, b) = (street_pose(0.0, 0.0, 0.0), street_pose(1.2, 0.2, 0.04));
    let policy = semantic();
    let config = OdometryConfig::default();
    let fa = scan_features(&street.scan(&a, 1200, 0.01, 1), &config, &policy);
    let fb = scan_features(&street.scan(&b, 1200, 0.01, 2), &config, &policy);
    let r = register(
        &fb,
        &Target::new(&fa),
        &policy,
        &Iso3::identity(),
        &RegistrationConfig::default(),
    )
    .unwrap();
    assert_close(&r.pose, &(a.inverse() * b), 0.02, 0.1);
}

#[test]
fn fitness_accepts_a_revisit_and_rejects_an_unrelated_place() {
    let street = Street::new(11, 400.0);
    let policy = semantic();
    let config = OdometryConfig::default();
    let reg = RegistrationConfig {
        max_neighbour_distance_sq: 2.0,
        associations: 8,
        ..RegistrationConfig::default()
    };
    let features = |x: f64, seed| {
        scan_features(
            &street.scan(&street_pose(x, 0.0, 0.0), 900, 0.01, seed),
            &config,
            &policy,
        )
    };
    let target = Target::new(&features(100.0, 1));
    let thresholds = FitnessThresholds::default();
    let revisit = register(
        &features(100.5, 2),
        &target,
        &policy,
        &Iso3::identity(),
        &reg,
    )
    .unwrap();
    assert!(
        thresholds.accepts(&revisit.fitness),
        "{:?}",
        revisit.fitness
    );
    // 150 m further down the street the buildings, poles and trees are laid out anew.
    let elsewhere = register(
        &features(250.0, 3),
        &target,
        &policy,
        &Iso3::identity(),
        &reg,
    );
    if let Ok(r) = elsewhere {
        assert!(!thresholds.accepts(&r.fitness), "{:?}", r.fitness);
        assert!(r.fitness.inlier_ratio < revisit.fitness.inlier_ratio);
    }
}

#[test]
fn a_corridor_is_flagged_ill_conditioned_and_stays_finite() {
    let corridor = Street::corridor();
    let config = OdometryConfig::default();
    for policy in [semantic(), ClassPolicy::geometric()] {
        // The surfaces of the walls and the road: the ends of the rings at the range limit
        // make edges that move with the sensor, which a real corridor has too but which
        // would hide the degeneracy this test is about.
        let features = |x: f64, seed| {
            let scan = corridor.scan(&street_pose(x, 0.0, 0.0), 900, 0.01, seed);
            let mut f = scan_features(&scan, &config, &policy);
            f.edges = Default::default();
            f
        };
        let target = Target::new(&features(0.0, 1));
        let r = register(
            &features(1.0, 2),
            &target,
            &policy,
            &Iso3::identity(),
            &RegistrationConfig::default(),
        )
        .unwrap();
        // Along the walls nothing is known: flagged, and the pose is still a number.
        assert!(!r.well_conditioned, "{:?}", r.uncertainty);
        let c = r.uncertainty.covariance;
        assert!(c[(0, 0)] > 100.0 * c[(1, 1)].max(c[(2, 2)]), "{c}");
        assert!(r.pose.to_homogeneous().iter().all(|v| v.is_finite()));
        // Across the walls and in height the fit is exact.
        let t = r.pose.translation.vector;
        assert!(t.y.abs() < 0.02 && t.z.abs() < 0.02, "{t:?}");
    }
}
