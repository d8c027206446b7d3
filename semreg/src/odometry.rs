//! Scan-to-map odometry: preprocess, extract features, predict with constant velocity,
//! register to the local map, update the map.

use crate::deskew::{Deskew, deskewed};
use crate::features::{FeatureConfig, Features, extract_features};
use crate::fitness::Fitness;
use crate::local_map::{LocalMap, LocalMapConfig};
use crate::math::{Iso3, renormalized};
use crate::registration::{RegistrationConfig, register};
use crate::rings::{BeamLayout, RangeLimits, split_rings};
use crate::semantics::ClassPolicy;
use semgraph::LabelledScan;

/// Settings of the odometry pipeline.
#[derive(Clone, Debug, PartialEq)]
pub struct OdometryConfig {
    /// The sensor's beams (rings from vertical angles).
    pub beams: BeamLayout,
    /// Range limits of preprocessing.
    pub range: RangeLimits,
    /// Feature extraction.
    pub features: FeatureConfig,
    /// Scan-to-map registration.
    pub registration: RegistrationConfig,
    /// The local map.
    pub map: LocalMapConfig,
    /// Motion compensation of each scan's features.
    pub deskew: Deskew,
}

impl Default for OdometryConfig {
    /// The HDL-64E and F-LOAM's settings, deskewed, [`RegistrationConfig::odometry`].
    fn default() -> Self {
        OdometryConfig {
            beams: BeamLayout::hdl64(),
            range: RangeLimits::default(),
            features: FeatureConfig::default(),
            registration: RegistrationConfig::odometry(),
            map: LocalMapConfig::default(),
            deskew: Deskew::default(),
        }
    }
}

/// The result of one odometry step.
#[derive(Clone, Debug)]
pub struct OdometryStep {
    /// The scan's pose in the frame of the first scan.
    pub pose: Iso3,
    /// The scan's features in its own frame at its timestamp (deskewed as configured; kept
    /// for loop closure).
    pub features: Features,
    /// The registration's fitness (`None` for the first scan and failed registrations).
    pub fitness: Option<Fitness>,
    /// Why the pose is only the constant-velocity prediction or poorly constrained
    /// (too few features, a degenerate scene); `None` when registration went well.
    pub low_confidence: Option<String>,
}

/// Extracts the registration features of a scan: classes dropped by `policy` removed,
/// rings split, F-LOAM features picked and downsampled.
pub fn scan_features(
    scan: &LabelledScan,
    config: &OdometryConfig,
    policy: &ClassPolicy,
) -> Features {
    let rings = split_rings(scan, &config.beams, config.range, policy);
    extract_features(&rings, &config.features)
}

/// The last frame's motion `T₀⁻¹ T₁` (the identity before the second scan).
fn last_motion(poses: &[Iso3]) -> Iso3 {
    match poses {
        [.., before, last] => renormalized(before.inverse() * last),
        _ => Iso3::identity(),
    }
}

/// The constant-velocity prediction of the next pose from the poses so far: the last
/// motion `T₀⁻¹ T₁` repeated (identity before the first scan, the last pose after it).
fn constant_velocity(poses: &[Iso3]) -> Iso3 {
    match poses.last() {
        None => Iso3::identity(),
        // Renormalised: the product squares the quaternion's norm error, which then grows by
        // 1 + √2 a frame through the chain of predictions (|q| = 0.82 by frame 40 of
        // simulated KITTI 00 before this was done, scaling every point by |q|²).
        Some(last) => renormalized(last * last_motion(poses)),
    }
}

/// The odometry state: the local map and the poses so far.
#[derive(Clone, Debug)]
pub struct Odometry {
    config: OdometryConfig,
    policy: ClassPolicy,
    map: LocalMap,
    poses: Vec<Iso3>,
    /// The first two frames' features as measured: they enter the map before any motion
    /// is known to deskew them, and are deskewed once it is (see [`Odometry::step`]).
    first_frames: Vec<Features>,
}

impl Odometry {
    /// Odometry with `policy` deciding classes, labels and weights (use
    /// [`ClassPolicy::geometric`] for the F-LOAM-like variant).
    pub fn new(config: OdometryConfig, policy: ClassPolicy) -> Odometry {
        Odometry {
            map: LocalMap::new(config.map),
            config,
            policy,
            poses: Vec::new(),
            first_frames: Vec::new(),
        }
    }

    /// The poses estimated so far, one per scan.
    pub fn poses(&self) -> &[Iso3] {
        &self.poses
    }

    /// The class policy.
    pub fn policy(&self) -> &ClassPolicy {
        &self.policy
    }

    /// Processes the next scan. A scan that cannot be registered (empty, too few features)
    /// keeps the predicted pose and says why in [`OdometryStep::low_confidence`]; poses are
    /// never NaN.
    pub fn step(&mut self, scan: &LabelledScan) -> OdometryStep {
        // Features of the scan (dynamic classes removed, rings, curvature, voxel grids),
        // moved to the scan's timestamp along the last frame's motion.
        let measured = scan_features(scan, &self.config, &self.policy);
        // With deskewing, the features as measured are kept for `deskew_first_frames`.
        let (features, measured) = match self.config.deskew {
            Deskew::Off => (measured, None),
            Deskew::ConstantVelocity => (
                deskewed(&measured, &last_motion(&self.poses)),
                Some(measured),
            ),
        };
        // Constant-velocity prediction.
        let predicted = constant_velocity(&self.poses);
        // Scan-to-map registration.
        let (pose, fitness, low_confidence) = if self.map.is_empty() {
            let reason = (!self.poses.is_empty()).then(|| "empty local map".to_string());
            (predicted, None, reason)
        } else {
            let target = self.map.target();
            match register(
                &features,
                &target,
                &self.policy,
                &predicted,
                &self.config.registration,
            ) {
                Ok(r) => {
                    let note = (!r.well_conditioned).then(|| "ill-conditioned scene".to_string());
                    (r.pose, Some(r.fitness), note)
                }
                Err(e) => (predicted, None, Some(e.to_string())),
            }
        };
        // Map update.
        let t = pose.translation.vector.cast::<f32>();
        self.map
            .update(&features.transformed(&pose), [t.x, t.y, t.z]);
        self.poses.push(pose);
        if let Some(measured) = measured {
            self.deskew_first_frames(measured);
        }
        OdometryStep {
            pose,
            features,
            fitness,
            low_confidence,
        }
    }

    /// Frames 0 and 1 are registered as measured (no motion is known yet) and frame 1's
    /// pose against frame 0 is unbiased, both being smeared alike; from frame 2 on the scans
    /// are deskewed, and a deskewed scan against a smeared map is biased by about half the
    /// smear (0.19 m at frame 2 of a simulated drive). So once frame 1 is in, the map is
    /// rebuilt from both frames deskewed along the motion between them.
    fn deskew_first_frames(&mut self, measured: Features) {
        if self.poses.len() > 2 {
            return;
        }
        self.first_frames.push(measured);
        if self.poses.len() < 2 {
            return;
        }
        let motion = last_motion(&self.poses);
        self.map = LocalMap::new(self.config.map);
        for (features, pose) in std::mem::take(&mut self.first_frames)
            .iter()
            .zip(&self.poses)
        {
            let t = pose.translation.vector.cast::<f32>();
            self.map.update(
                &deskewed(features, &motion).transformed(pose),
                [t.x, t.y, t.z],
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Vec6, exp, pose_difference};

    /// Regression test: the prediction chain must keep unit quaternions. Without the
    /// renormalisation the norm error grows by 1 + √2 a step and |q| is off by 1e-3 after
    /// 33 steps and infinite after 200.
    #[test]
    fn constant_velocity_keeps_unit_quaternions_over_a_long_drive() {
        let motion = exp(&Vec6::new(1.1, 0.02, -0.01, 0.001, -0.002, 0.013));
        let mut poses = vec![Iso3::identity(), motion];
        let mut truth = motion;
        for step in 2..200 {
            let predicted = constant_velocity(&poses);
            let norm = predicted.rotation.into_inner().norm();
            assert!((norm - 1.0).abs() < 1e-12, "|q| = {norm} at step {step}");
            truth = renormalized(truth * motion);
            let (dt, dr) = pose_difference(&predicted, &truth);
            assert!(dt < 1e-6 && dr < 1e-9, "step {step}: {dt} m, {dr} rad");
            poses.push(predicted);
        }
    }
}
