//! One simulated scan: every ray of the sensor cast from a LiDAR pose.

use crate::lidar::LidarConfig;
use crate::noise::{Dice, mix};
use crate::raycast::Scene;
use crate::shapes::class;
use crate::world::World;
use semgraph::math::Iso3;
use semgraph::{Label, Scan};

/// A simulated scan with its ground-truth labels, in the LiDAR frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimulatedScan {
    /// The points and remissions.
    pub scan: Scan,
    /// One label per point: raw SemanticKITTI class and instance id.
    pub labels: Vec<Label>,
}

/// Simulates the scan of `lidar` at `pose` (LiDAR frame to world) at `time` seconds.
///
/// Rays are cast in beam-major order (the order of the points in the file); each return
/// gets Gaussian range noise, may drop out (more often at long range), and gets a
/// remission drawn for its class. `seed` drives that noise (use a different one per frame).
///
/// ```
/// use semsim::{LidarConfig, Trajectory, World, WorldConfig, simulate_scan};
/// let trajectory = Trajectory::generated("00");
/// let poses = trajectory.lidar_poses();
/// let mut lidar = LidarConfig::vlp16();
/// lidar.azimuth_steps = 360;
/// let world = World::new(&poses, lidar.mount_height, WorldConfig::default());
/// let scan = simulate_scan(&world, &lidar, &poses[0], 0.0, 1);
/// assert!(scan.scan.len() > 1000);
/// assert_eq!(scan.labels.len(), scan.scan.len());
/// ```
pub fn simulate_scan(
    world: &World,
    lidar: &LidarConfig,
    pose: &Iso3,
    time: f32,
    seed: u64,
) -> SimulatedScan {
    let origin = pose.translation.vector.cast::<f32>();
    let rot = pose.rotation.to_rotation_matrix().matrix().cast::<f32>();
    let scene = Scene::new(world, [origin.x, origin.y], lidar.max_range, time);
    let dirs = lidar.directions();
    let mut out = SimulatedScan {
        scan: Scan {
            xyz: Vec::with_capacity(dirs.len()),
            remission: Vec::with_capacity(dirs.len()),
        },
        labels: Vec::with_capacity(dirs.len()),
    };
    let o = [origin.x, origin.y, origin.z];
    for (i, d) in dirs.iter().enumerate() {
        let v = rot * nalgebra::Vector3::new(d[0], d[1], d[2]);
        let Some(hit) = scene.cast(o, [v.x, v.y, v.z], lidar.max_range) else {
            continue;
        };
        let mut dice = Dice::new(mix(seed) ^ i as u64);
        let drop = lidar.dropout + lidar.far_dropout * hit.t / lidar.max_range;
        if dice.chance(drop) {
            continue;
        }
        let range = hit.t + lidar.range_noise * dice.normal();
        if range < lidar.min_range || range > lidar.max_range {
            continue;
        }
        let (mean, spread) = class::remission(hit.semantic);
        let remission = (mean + spread * dice.normal()).clamp(0.0, 1.0);
        out.scan
            .xyz
            .push([d[0] * range, d[1] * range, d[2] * range]);
        out.scan.remission.push(remission);
        out.labels.push(Label::new(hit.semantic, hit.instance));
    }
    out
}
