//! One simulated scan: every ray of the sensor cast from the LiDAR pose of its column.

use crate::body::SensorPath;
use crate::lidar::LidarConfig;
use crate::noise::{Dice, mix};
use crate::raycast::Scene;
use crate::returns::measure;
use crate::world::World;
use nalgebra::Matrix3;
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

/// Simulates the scan of `lidar` at `pose` (LiDAR frame to world) at `time` seconds, every
/// column from that one pose (a sensor standing still).
///
/// Rays are cast in beam-major order (the order of the points in the file); each return
/// may drop out and gets range noise and a remission (see [`LidarConfig`]). `seed` drives
/// that noise (use a different one per frame).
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
    let columns = vec![ColumnPose::of(pose); lidar.azimuth_steps];
    cast_sweep(world, lidar, &columns, time, seed)
}

/// Simulates frame `frame` of a sensor moving along `path`: each azimuth column is cast from
/// the pose at its own time within the sweep when the sensor's motion distortion is on (see
/// [`crate::MotionDistortion`]); the points are in the sensor frame of their own column, as
/// a Velodyne records them.
pub fn simulate_sweep(
    world: &World,
    lidar: &LidarConfig,
    path: &SensorPath,
    frame: usize,
    seed: u64,
) -> SimulatedScan {
    let time = SensorPath::frame_time(frame);
    let n = lidar.azimuth_steps;
    let columns: Vec<ColumnPose> = if lidar.motion_distortion.enabled {
        (0..n)
            .map(|a| {
                let dt = f64::from(lidar.motion_distortion.column_time(a, n));
                ColumnPose::of(&path.pose_at(time + dt))
            })
            .collect()
    } else {
        vec![ColumnPose::of(&path.pose_at(time)); n]
    };
    cast_sweep(world, lidar, &columns, time as f32, seed)
}

/// The LiDAR pose of one column, in `f32`.
#[derive(Clone, Copy, Debug)]
struct ColumnPose {
    origin: [f32; 3],
    rotation: Matrix3<f32>,
}

impl ColumnPose {
    fn of(pose: &Iso3) -> ColumnPose {
        let t = pose.translation.vector.cast::<f32>();
        ColumnPose {
            origin: [t.x, t.y, t.z],
            rotation: pose.rotation.to_rotation_matrix().matrix().cast::<f32>(),
        }
    }
}

/// Casts every ray, the rays of column `a` from `columns[a]`, against the world at `time`.
fn cast_sweep(
    world: &World,
    lidar: &LidarConfig,
    columns: &[ColumnPose],
    time: f32,
    seed: u64,
) -> SimulatedScan {
    let centre = columns[columns.len() / 2].origin;
    let scene = Scene::new(world, [centre[0], centre[1]], lidar.max_range, time);
    let rays = lidar.rays_per_scan();
    let mut out = SimulatedScan {
        scan: Scan {
            xyz: Vec::with_capacity(rays),
            remission: Vec::with_capacity(rays),
        },
        labels: Vec::with_capacity(rays),
    };
    let key = mix(seed);
    for (i, d) in lidar.direction_iter().enumerate() {
        let column = &columns[i % columns.len()];
        let v = column.rotation * nalgebra::Vector3::new(d[0], d[1], d[2]);
        let ray_key = key ^ i as u64;
        let Some(hit) = scene.cast(column.origin, [v.x, v.y, v.z], lidar.max_range, ray_key) else {
            continue;
        };
        let mut dice = Dice::new(ray_key);
        let Some((range, remission)) = measure(
            lidar,
            hit.semantic,
            hit.reflectance,
            hit.cos_incidence,
            hit.t,
            &mut dice,
        ) else {
            continue;
        };
        out.scan
            .xyz
            .push([d[0] * range, d[1] * range, d[2] * range]);
        out.scan.remission.push(remission);
        out.labels.push(Label::new(hit.semantic, hit.instance));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::BodyMotion;
    use crate::classes::class;
    use crate::shapes::{Primitive, Shape, Surface};
    use crate::trajectory::Trajectory;
    use crate::world::WorldConfig;
    use parry3d::math::Vector;

    /// A world with no street objects, flat ground and only `primitives`.
    fn bare(trajectory: &Trajectory, primitives: Vec<Primitive>) -> World {
        let mut config = WorldConfig::default();
        config.terrain.enabled = false;
        World::bare(&trajectory.lidar_poses(), 1.73, config, primitives)
    }

    /// A sensor moving rigidly along the trajectory.
    fn rigid(trajectory: &Trajectory) -> SensorPath {
        let body = BodyMotion {
            enabled: false,
            ..BodyMotion::default()
        };
        SensorPath::new(trajectory, &body, 0)
    }

    #[test]
    fn a_wall_behind_a_car_at_10_m_s_shows_the_skew_of_the_sweep() {
        let trajectory = Trajectory::straight(40, |_| 10.0);
        let frame = 20;
        let x0 = rigid(&trajectory).frame_pose(frame).translation.vector.x as f32;
        // A flat wall across the road 15 m behind the sensor at frame 20.
        let wall = Primitive {
            shape: Shape::Box {
                center: Vector::new(x0 - 15.2, 0.0, 1.0),
                yaw: 0.0,
                half: Vector::new(0.2, 20.0, 3.0),
            },
            semantic: class::BUILDING,
            object: 1,
            surface: Surface::Matte(0.5),
        };
        let world = bare(&trajectory, vec![wall]);
        let mut lidar = LidarConfig::hdl64();
        lidar.azimuth_steps = 1000;
        lidar.ray_drop.enabled = false;
        lidar.dropout = 0.0;
        lidar.far_dropout = 0.0;
        let n = lidar.azimuth_steps as f32;
        let sweep = lidar.motion_distortion.clone();
        let skew = |lidar: &LidarConfig| {
            let sim = simulate_sweep(&world, lidar, &rigid(&trajectory), frame, 7);
            // Each wall point against its column's time: x = -15 - v t in the sensor frame.
            let mut residual: f32 = 0.0;
            let (mut lo, mut hi) = (f32::MAX, f32::MIN);
            for (p, l) in sim.scan.xyz.iter().zip(&sim.labels) {
                if l.semantic() != class::BUILDING {
                    continue;
                }
                let azimuth = p[1].atan2(p[0]);
                let column = ((std::f32::consts::PI - azimuth) / std::f32::consts::TAU * n)
                    .round()
                    .rem_euclid(n) as usize;
                let t = sweep.column_time(column, lidar.azimuth_steps);
                residual = residual.max((p[0] - (-15.0 - 10.0 * t)).abs());
                lo = lo.min(p[0]);
                hi = hi.max(p[0]);
            }
            (residual, hi - lo)
        };
        let (residual, span) = skew(&lidar);
        // Behind the car the sweep starts and ends: 0.1 s apart, 1 m of travel.
        assert!(residual < 0.1, "{residual}");
        assert!((span - 1.0).abs() < 0.15, "{span}");
        // Without motion distortion the wall is flat in the scan.
        lidar.motion_distortion.enabled = false;
        let (residual, span) = skew(&lidar);
        assert!(span < 0.15, "{span}");
        assert!(residual > 0.4, "{residual}");
    }

    /// Ground rays of each beam: elevation below the horizon and the ground within range.
    fn ground_beams(lidar: &LidarConfig) -> Vec<(usize, f32)> {
        lidar
            .elevations_deg
            .iter()
            .enumerate()
            .filter_map(|(b, e)| {
                let down = (-e).to_radians().sin();
                let range = 1.73 / down;
                (down > 0.0 && range < lidar.max_range - 1.0).then_some((b, range))
            })
            .collect()
    }

    #[test]
    fn the_constant_dropout_is_the_configured_rate() {
        let trajectory = Trajectory::straight(40, |_| 10.0);
        let world = bare(&trajectory, Vec::new());
        let mut lidar = LidarConfig::hdl64();
        lidar.ray_drop.enabled = false;
        lidar.dropout = 0.2;
        lidar.far_dropout = 0.0;
        let path = rigid(&trajectory);
        let expected = ground_beams(&lidar).len() * lidar.azimuth_steps;
        let returns: usize = (10..13)
            .map(|f| {
                simulate_sweep(&world, &lidar, &path, f, f as u64)
                    .scan
                    .len()
            })
            .sum();
        let rate = 1.0 - returns as f64 / (3 * expected) as f64;
        assert!((rate / 0.2 - 1.0).abs() < 0.01, "{rate}");
    }

    #[test]
    fn signal_driven_drop_follows_the_lidar_equation() {
        let trajectory = Trajectory::straight(40, |_| 10.0);
        let world = bare(&trajectory, Vec::new());
        let mut lidar = LidarConfig::hdl64();
        lidar.dropout = 0.0;
        lidar.azimuth_steps = 1000;
        let frame = 20;
        let path = rigid(&trajectory);
        let pose = path.frame_pose(frame);
        let sim = simulate_sweep(&world, &lidar, &path, frame, 3);
        // The expected returns, ray by ray, from the geometry of flat ground 1.73 m down.
        let n = lidar.azimuth_steps;
        let mut expected = 0.0;
        let mut rays = 0;
        for (b, range) in ground_beams(&lidar) {
            let e = lidar.elevations_deg[b].to_radians();
            for a in 0..n {
                let az = std::f32::consts::PI - std::f32::consts::TAU * a as f32 / n as f32;
                let d = nalgebra::Vector3::new(e.cos() * az.cos(), e.cos() * az.sin(), e.sin());
                let p = pose * nalgebra::Point3::from((d * range).cast::<f64>());
                let rho = class::reflectance(world.ground_class(p.x as f32, p.y as f32));
                let cos = (-e).sin();
                expected += f64::from(lidar.ray_drop.detection_probability(rho, cos, range));
                rays += 1;
            }
        }
        let drop = 1.0 - sim.scan.len() as f64 / rays as f64;
        let predicted = 1.0 - expected / rays as f64;
        eprintln!("signal drop: {drop:.4} measured, {predicted:.4} predicted of {rays} rays");
        assert!(predicted > 0.05, "{predicted}");
        assert!((drop - predicted).abs() < 0.01, "{drop} vs {predicted}");
    }

    #[test]
    fn the_same_seed_gives_bit_identical_scans() {
        let trajectory = Trajectory::generated("02");
        let world = World::new(&trajectory.lidar_poses(), 1.73, WorldConfig::default());
        let path = SensorPath::new(&trajectory, &BodyMotion::default(), 1);
        let mut lidar = LidarConfig::hdl64();
        lidar.azimuth_steps = 400;
        let bits = |s: &SimulatedScan| -> Vec<u32> {
            s.scan
                .xyz
                .iter()
                .flatten()
                .chain(&s.scan.remission)
                .map(|v| v.to_bits())
                .collect()
        };
        let a = simulate_sweep(&world, &lidar, &path, 300, 9);
        let b = simulate_sweep(&world, &lidar, &path, 300, 9);
        assert!(a.scan.len() > 10_000);
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(a.labels, b.labels);
        let c = simulate_sweep(&world, &lidar, &path, 300, 10);
        assert_ne!(bits(&a), bits(&c));
    }
}
