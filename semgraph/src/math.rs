//! Geometry aliases used across the crate, and the timing of a spinning LiDAR's sweep.

/// Scalar type of point coordinates.
pub type Real = f32;
/// A point in a scan's frame.
pub type Point3 = nalgebra::Point3<Real>;
/// A 3-vector in a scan's frame.
pub type Vector3 = nalgebra::Vector3<Real>;
/// A rigid transform of a sensor pose (double precision, as KITTI stores poses).
pub type Iso3 = nalgebra::Isometry3<f64>;
/// An axis-aligned bounding box.
pub type Aabb = parry3d::bounding_volume::Aabb;

/// Whether every coordinate of a point is finite.
pub(crate) fn is_finite_point(p: &[f32; 3]) -> bool {
    p.iter().all(|v| v.is_finite())
}

/// The fraction `u ∈ [-½, ½]` of a sweep period from the scan's timestamp at which a spinning
/// LiDAR measured the point `p` (in its frame): the sweep starts and ends behind the sensor,
/// spins clockwise seen from above and faces forward at the timestamp (KITTI's convention,
/// KITTI-360's, and the simulator's), so `u = -atan2(y, x) / 2π` (the timestamps of
/// KISS-ICP's `GetTimestamps`).
///
/// ```
/// use semgraph::math::sweep_fraction;
/// assert_eq!(sweep_fraction(&[10.0, 0.0, 0.0]), 0.0);
/// // Left of the sensor is measured a quarter sweep before the timestamp, right after.
/// assert!((sweep_fraction(&[0.0, 10.0, 0.0]) + 0.25).abs() < 1e-6);
/// assert!((sweep_fraction(&[0.0, -10.0, 0.0]) - 0.25).abs() < 1e-6);
/// // Just left of straight behind: the start of the sweep.
/// assert!((sweep_fraction(&[-10.0, 1e-3, 0.0]) + 0.5).abs() < 1e-4);
/// ```
pub fn sweep_fraction(p: &[f32; 3]) -> f32 {
    -p[1].atan2(p[0]) / std::f32::consts::TAU
}
