//! Scan Context and ISC (`semeval`) on scans simulated along a generated loop (`semsim`):
//! a scan a couple of metres on is more alike than one 40 m on.

use semeval::{ScanContext, ScanContextConfig};
use semgraph::math::Iso3;
use semsim::{LidarConfig, Trajectory, World, WorldConfig, simulate_scan};

/// The first frame after `from` whose position is `at_least` metres from frame `from`'s.
fn frame_at(poses: &[Iso3], from: usize, at_least: f64) -> usize {
    let origin = poses[from].translation.vector;
    (from..poses.len())
        .find(|&k| (poses[k].translation.vector - origin).norm() >= at_least)
        .expect("the loop is long enough")
}

#[test]
fn nearby_simulated_scans_are_closer_than_far_ones() {
    let trajectory = Trajectory::generated("00");
    let poses = trajectory.lidar_poses();
    // A lighter HDL-64E (a quarter of the azimuth steps) keeps the test fast.
    let mut lidar = LidarConfig::hdl64();
    lidar.azimuth_steps /= 4;
    let world = World::new(&poses, lidar.mount_height, WorldConfig::default());
    let start = 0;
    let frames = [
        start,
        frame_at(&poses, start, 2.0),
        frame_at(&poses, start, 40.0),
    ];
    for config in [
        ScanContextConfig::scan_context(),
        ScanContextConfig::intensity(),
    ] {
        let describe = |frame: usize| {
            let scan = simulate_scan(&world, &lidar, &poses[frame], frame as f32 * 0.1, 7);
            ScanContext::new(&scan.scan.xyz, &scan.scan.remission, &config).unwrap()
        };
        let [here, near, far] = frames.map(describe);
        let near = here.align(&near).unwrap().distance;
        let far = here.align(&far).unwrap().distance;
        assert!(
            near < far,
            "{:?}: 2 m on {near}, 40 m on {far}",
            config.channel
        );
    }
}
