//! Motion compensation (deskewing) of a spinning LiDAR's sweep under constant velocity.
//!
//! A spinning LiDAR measures each azimuth at its own time: the sweep starts and ends behind
//! the sensor and faces forward at the scan's timestamp (KITTI's convention, and the
//! simulator's: `semsim::MotionDistortion` with `SweepTimestamp::Middle`). Spinning
//! clockwise seen from above, a point at azimuth `a = atan2(y, x)` is measured at the
//! fraction `u = -a / 2π ∈ [-½, ½]` of a sweep period from the timestamp, from the pose
//! `T(u) = T(0) exp(u ξ)` when the sensor moves by `ξ` per frame in its own frame. The
//! point in the frame of the timestamp is therefore `exp(u ξ) p` (the same timestamps as
//! KISS-ICP's `GetTimestamps`).

use crate::cloud::LabelledCloud;
use crate::features::Features;
use crate::math::{Iso3, Vec6, exp, log};
use nalgebra::Point3;
use semgraph::math::sweep_fraction;
use serde::{Deserialize, Serialize};

/// Whether and how the odometry deskews a scan.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Deskew {
    /// The points are used as measured (KITTI's scans are not deskewed).
    Off,
    /// Each point is moved to the scan's timestamp along the last frame's motion, the sweep
    /// centred on the timestamp (one sweep per frame). The default.
    #[default]
    ConstantVelocity,
}

/// `features` moved to the scan's timestamp when the sensor moved by `motion`
/// (`T₀⁻¹ T₁`, the sensor's motion over one frame in its own frame).
pub fn deskewed(features: &Features, motion: &Iso3) -> Features {
    let xi = log(motion);
    Features {
        edges: deskew_cloud(&features.edges, &xi),
        surfaces: deskew_cloud(&features.surfaces, &xi),
    }
}

fn deskew_cloud(cloud: &LabelledCloud, xi: &Vec6) -> LabelledCloud {
    LabelledCloud {
        points: cloud
            .points
            .iter()
            .map(|p| {
                let u = f64::from(sweep_fraction(p));
                let q = exp(&(xi * u)) * Point3::new(p[0], p[1], p[2]).cast::<f64>();
                [q.x as f32, q.y as f32, q.z as f32]
            })
            .collect(),
        labels: cloud.labels.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    /// A point measured from the pose at its own time, `T(u) = exp(u ξ)` (the timestamp's
    /// pose the identity), deskews to where the timestamp's pose sees it.
    #[test]
    fn a_point_seen_from_its_column_pose_returns_to_the_timestamp_frame() {
        let xi = Vec6::new(1.0, 0.05, 0.0, 0.0, 0.0, 0.04);
        let motion = exp(&xi);
        for world in [
            Vec3::new(0.3, 12.0, 1.0),
            Vec3::new(-5.0, -7.0, 0.0),
            Vec3::new(2.0, -15.0, 2.0),
        ] {
            // The sweep fraction of the measured point depends on the pose it is measured
            // from, which depends on the fraction: a fixed point of u ↦ pose(u).
            let mut u = 0.0;
            let mut measured = world;
            for _ in 0..50 {
                let pose = exp(&(xi * u));
                measured = (pose.inverse() * Point3::from(world)).coords;
                let m = measured.cast::<f32>();
                u = f64::from(sweep_fraction(&[m.x, m.y, m.z]));
            }
            let mut cloud = LabelledCloud::default();
            let m = measured.cast::<f32>();
            cloud.push([m.x, m.y, m.z], 1);
            let features = Features {
                edges: cloud,
                surfaces: LabelledCloud::default(),
            };
            let back = deskewed(&features, &motion).edges.points[0];
            let error = (Vec3::new(back[0].into(), back[1].into(), back[2].into()) - world).norm();
            assert!(error < 1e-4, "{world:?}: {error}");
            let skewed = (measured - world).norm();
            assert!(skewed > 0.05, "{world:?}: distortion only {skewed}");
        }
    }
}
