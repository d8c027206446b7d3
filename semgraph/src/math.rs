//! Geometry aliases used across the crate.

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
