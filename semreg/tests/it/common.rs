//! A seeded synthetic street, ray-cast analytically with the HDL-64E's beams: the shared
//! generator of semreg's tests.
#![allow(dead_code)]

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use semgraph::math::Iso3;
use semgraph::{Label, LabelledScan, Scan};

/// Raw SemanticKITTI ids used by the street.
pub const ROAD: u16 = 40;
/// Building walls.
pub const BUILDING: u16 = 50;
/// Poles.
pub const POLE: u16 = 80;
/// Tree trunks.
pub const TRUNK: u16 = 71;
/// Parked cars (dropped by semantic registration).
pub const CAR: u16 = 10;

/// Sensor height above the road (m).
pub const SENSOR_HEIGHT: f64 = 1.73;

#[derive(Clone, Copy, Debug)]
enum Shape {
    /// Axis-aligned box: min, max corners.
    Cuboid([f64; 3], [f64; 3]),
    /// Vertical cylinder: centre x, y, radius, height.
    Cylinder([f64; 2], f64, f64),
}

/// A street along +x: buildings on both sides with gaps, poles, trees and parked cars, laid
/// out from a seed.
pub struct Street {
    shapes: Vec<(Shape, u16)>,
}

impl Street {
    /// The street of `seed`, `length` metres long from x = -50.
    pub fn new(seed: u64, length: f64) -> Street {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut shapes = Vec::new();
        for side in [-1.0, 1.0] {
            let mut x = -60.0;
            while x < length {
                let w = rng.random_range(8.0..25.0);
                let depth = rng.random_range(8.0..15.0);
                let near: f64 = side * rng.random_range(11.0..15.0);
                let far = near + side * depth;
                let h = rng.random_range(6.0..18.0);
                shapes.push((
                    Shape::Cuboid([x, near.min(far), 0.0], [x + w, near.max(far), h]),
                    BUILDING,
                ));
                x += w + rng.random_range(1.0..8.0);
            }
            let mut x = -55.0;
            while x < length {
                let y = side * rng.random_range(7.5..9.0);
                let label = if rng.random_bool(0.5) { POLE } else { TRUNK };
                let r = if label == POLE { 0.12 } else { 0.3 };
                shapes.push((
                    Shape::Cylinder([x, y], r, rng.random_range(4.0..8.0)),
                    label,
                ));
                x += rng.random_range(6.0..20.0);
            }
            let mut x = -50.0;
            while x < length {
                let y = side * 5.5;
                shapes.push((
                    Shape::Cuboid([x, y - 0.9, 0.0], [x + 4.3, y + 0.9, 1.5]),
                    CAR,
                ));
                x += rng.random_range(6.0..30.0);
            }
        }
        Street { shapes }
    }

    /// A corridor: two endless smooth walls 6 m either side of the road and nothing else,
    /// so that nothing tells where along x the sensor is.
    pub fn corridor() -> Street {
        let wall = |y0: f64, y1: f64| (Shape::Cuboid([-1e4, y0, 0.0], [1e4, y1, 20.0]), BUILDING);
        Street {
            shapes: vec![wall(6.0, 7.0), wall(-7.0, -6.0)],
        }
    }

    /// The distance along the ray and the label of the first hit within `max_range`.
    fn cast(&self, o: &Vector3<f64>, d: &Vector3<f64>, max_range: f64) -> Option<(f64, u16)> {
        let mut best = (d.z < -1e-9)
            .then(|| -o.z / d.z)
            .filter(|t| *t < max_range)
            .map(|t| (t, ROAD));
        for (shape, label) in &self.shapes {
            let hit = match shape {
                Shape::Cuboid(lo, hi) => ray_box(o, d, lo, hi),
                Shape::Cylinder(c, r, h) => ray_cylinder(o, d, c, *r, *h),
            };
            if let Some(t) = hit
                && t < best.map_or(max_range, |b| b.0)
            {
                best = Some((t, *label));
            }
        }
        best
    }

    /// The scan from LiDAR `pose` (world frame, z up, road at z = 0): `azimuths` columns of
    /// the HDL-64E's beams, range noise of `noise` m (seeded by `seed`), beam-major order.
    pub fn scan(&self, pose: &Iso3, azimuths: usize, noise: f64, seed: u64) -> LabelledScan {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut elevations: Vec<f64> = (0..32).map(|i| 2.0 - i as f64 / 3.0).collect();
        elevations.extend((0..32).map(|i| -8.83 - i as f64 * 0.5));
        let o = pose.translation.vector;
        let mut out = LabelledScan::default();
        for e in elevations {
            let e = e.to_radians();
            for a in 0..azimuths {
                let az = a as f64 / azimuths as f64 * std::f64::consts::TAU;
                let local = Vector3::new(e.cos() * az.cos(), e.cos() * az.sin(), e.sin());
                let d = pose.rotation * local;
                let Some((t, label)) = self.cast(&o, &d, 80.0) else {
                    continue;
                };
                let n: f64 = rng.random_range(-1.0..1.0) + rng.random_range(-1.0..1.0);
                let p = local * (t + noise * n);
                out.scan.xyz.push([p.x as f32, p.y as f32, p.z as f32]);
                out.scan.remission.push(0.5);
                out.labels.push(Label::new(label, 0));
            }
        }
        out
    }
}

fn ray_box(o: &Vector3<f64>, d: &Vector3<f64>, lo: &[f64; 3], hi: &[f64; 3]) -> Option<f64> {
    let (mut t0, mut t1) = (1e-6f64, f64::INFINITY);
    for k in 0..3 {
        if d[k].abs() < 1e-12 {
            if o[k] < lo[k] || o[k] > hi[k] {
                return None;
            }
            continue;
        }
        let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t0 <= t1).then_some(t0)
}

fn ray_cylinder(o: &Vector3<f64>, d: &Vector3<f64>, c: &[f64; 2], r: f64, h: f64) -> Option<f64> {
    let (ox, oy) = (o.x - c[0], o.y - c[1]);
    let a = d.x * d.x + d.y * d.y;
    if a < 1e-12 {
        return None;
    }
    let b = 2.0 * (ox * d.x + oy * d.y);
    let q = ox * ox + oy * oy - r * r;
    let disc = b * b - 4.0 * a * q;
    if disc < 0.0 {
        return None;
    }
    let t = (-b - disc.sqrt()) / (2.0 * a);
    let z = o.z + t * d.z;
    (t > 1e-6 && (0.0..=h).contains(&z)).then_some(t)
}

/// A LiDAR pose on the street: `x` metres along it, `y` across, heading `yaw` (rad).
pub fn street_pose(x: f64, y: f64, yaw: f64) -> Iso3 {
    Iso3::new(
        Vector3::new(x, y, SENSOR_HEIGHT),
        Vector3::new(0.0, 0.0, yaw),
    )
}

/// The points of a scan moved into the world by `pose` (for checks).
pub fn to_world(scan: &LabelledScan, pose: &Iso3) -> Vec<Point3<f64>> {
    scan.scan
        .xyz
        .iter()
        .map(|p| pose * Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])))
        .collect()
}

/// An empty scan.
pub fn empty_scan() -> LabelledScan {
    LabelledScan {
        scan: Scan::default(),
        labels: Vec::new(),
        dropped_non_finite: 0,
    }
}
