//! World primitives: yawed boxes, vertical cylinders and ellipsoids, each with a class.

use parry3d::bounding_volume::Aabb;
use parry3d::math::Vector;
use parry3d::query::{Ray, RayCast};
use parry3d::shape::{Ball, Cuboid};

/// SemanticKITTI raw class ids used by the simulator.
pub(crate) mod class {
    pub const CAR: u16 = 10;
    pub const TRUCK: u16 = 18;
    pub const OTHER_VEHICLE: u16 = 20;
    pub const PERSON: u16 = 30;
    pub const ROAD: u16 = 40;
    pub const PARKING: u16 = 44;
    pub const SIDEWALK: u16 = 48;
    pub const OTHER_GROUND: u16 = 49;
    pub const BUILDING: u16 = 50;
    pub const FENCE: u16 = 51;
    pub const LANE_MARKING: u16 = 60;
    pub const VEGETATION: u16 = 70;
    pub const TRUNK: u16 = 71;
    pub const TERRAIN: u16 = 72;
    pub const POLE: u16 = 80;
    pub const TRAFFIC_SIGN: u16 = 81;
    pub const MOVING_CAR: u16 = 252;
    pub const MOVING_PERSON: u16 = 254;
    pub const MOVING_TRUCK: u16 = 258;
    pub const MOVING_OTHER_VEHICLE: u16 = 259;

    /// Whether points of this class carry instance ids (SemanticKITTI "things").
    pub fn is_thing(c: u16) -> bool {
        matches!(
            c,
            CAR | TRUCK
                | OTHER_VEHICLE
                | PERSON
                | POLE
                | TRUNK
                | TRAFFIC_SIGN
                | MOVING_CAR
                | MOVING_PERSON
                | MOVING_TRUCK
                | MOVING_OTHER_VEHICLE
        )
    }

    /// Mean and spread of the remission of a class (KITTI-like values in `[0, 1]`).
    pub fn remission(c: u16) -> (f32, f32) {
        match c {
            ROAD | PARKING => (0.22, 0.05),
            LANE_MARKING => (0.65, 0.1),
            SIDEWALK | OTHER_GROUND => (0.28, 0.06),
            TERRAIN => (0.35, 0.08),
            VEGETATION => (0.42, 0.12),
            TRUNK => (0.32, 0.06),
            BUILDING => (0.30, 0.10),
            FENCE => (0.30, 0.10),
            POLE => (0.38, 0.08),
            TRAFFIC_SIGN => (0.85, 0.1),
            CAR | TRUCK | OTHER_VEHICLE | MOVING_CAR | MOVING_TRUCK | MOVING_OTHER_VEHICLE => {
                (0.25, 0.15)
            }
            _ => (0.3, 0.1),
        }
    }
}

/// The geometry of a primitive, in world coordinates (z up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A box rotated by `yaw` about the vertical axis.
    Box {
        /// Centre.
        center: Vector,
        /// Rotation about z (radians).
        yaw: f32,
        /// Half extents along the box's own axes.
        half: Vector,
    },
    /// A vertical cylinder standing on `base` (ray-cast analytically; parry casts cylinders
    /// through GJK, about 15 times slower).
    Cylinder {
        /// Centre of the bottom disc.
        base: Vector,
        /// Radius.
        radius: f32,
        /// Height.
        height: f32,
    },
    /// An axis-aligned ellipsoid (tree crowns, bushes).
    Ellipsoid {
        /// Centre.
        center: Vector,
        /// Semi-axes along x, y, z.
        radii: Vector,
    },
}

/// One primitive of the world with its raw SemanticKITTI class.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Primitive {
    /// Its geometry.
    pub shape: Shape,
    /// Raw SemanticKITTI class id.
    pub semantic: u16,
    /// The object it belongs to (primitives of one car share it); unique in the world.
    pub object: u64,
}

impl Shape {
    /// The bounding box.
    pub fn aabb(&self) -> Aabb {
        match *self {
            Shape::Box { center, yaw, half } => {
                let (s, c) = yaw.sin_cos();
                let ex = (c * half.x).abs() + (s * half.y).abs();
                let ey = (s * half.x).abs() + (c * half.y).abs();
                let e = Vector::new(ex, ey, half.z);
                Aabb::new(center - e, center + e)
            }
            Shape::Cylinder {
                base,
                radius,
                height,
            } => Aabb::new(
                base - Vector::new(radius, radius, 0.0),
                base + Vector::new(radius, radius, height),
            ),
            Shape::Ellipsoid { center, radii } => Aabb::new(center - radii, center + radii),
        }
    }

    /// The first hit of `ray` (unit direction) within `max_t`, as a ray parameter.
    /// A ray starting inside hits at 0.
    pub fn cast(&self, ray: &Ray, max_t: f32) -> Option<f32> {
        match *self {
            Shape::Box { center, yaw, half } => {
                let (s, c) = yaw.sin_cos();
                let rot = |v: Vector| Vector::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z);
                let local = Ray::new(rot(ray.origin - center), rot(ray.dir));
                Cuboid::new(half).cast_local_ray(&local, max_t, true)
            }
            Shape::Cylinder {
                base,
                radius,
                height,
            } => cast_vertical_cylinder(ray, base, radius, height, max_t),
            Shape::Ellipsoid { center, radii } => {
                let local = Ray::new((ray.origin - center) / radii, ray.dir / radii);
                Ball::new(1.0).cast_local_ray(&local, max_t, true)
            }
        }
    }
}

/// Analytic ray / vertical capped-cylinder intersection.
fn cast_vertical_cylinder(
    ray: &Ray,
    base: Vector,
    radius: f32,
    height: f32,
    max_t: f32,
) -> Option<f32> {
    let o = ray.origin - base;
    let d = ray.dir;
    let inside_z = |z: f32| (0.0..=height).contains(&z);
    let mut best: Option<f32> = None;
    let mut keep = |t: f32| {
        if (0.0..=max_t).contains(&t) && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    };
    // Side: |o_xy + t d_xy| = r.
    let a = d.x * d.x + d.y * d.y;
    let b = o.x * d.x + o.y * d.y;
    let c = o.x * o.x + o.y * o.y - radius * radius;
    if c <= 0.0 && inside_z(o.z) {
        return Some(0.0);
    }
    if a > 1e-12 {
        let disc = b * b - a * c;
        if disc >= 0.0 {
            let t = (-b - disc.sqrt()) / a;
            if inside_z(o.z + t * d.z) {
                keep(t);
            }
        }
    }
    // Caps.
    if d.z.abs() > 1e-9 {
        for z in [0.0, height] {
            let t = (z - o.z) / d.z;
            let (x, y) = (o.x + t * d.x, o.y + t * d.y);
            if x * x + y * y <= radius * radius {
                keep(t);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
        Ray::new(Vector::from(o), Vector::from(d).normalize())
    }

    #[test]
    fn yawed_box_is_hit_at_its_face() {
        let b = Shape::Box {
            center: Vector::new(10.0, 0.0, 1.0),
            yaw: std::f32::consts::FRAC_PI_2,
            half: Vector::new(2.0, 0.5, 1.0),
        };
        // Rotated by 90 degrees: 0.5 m deep along x.
        let t = b
            .cast(&ray([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]), 100.0)
            .unwrap();
        assert!((t - 9.5).abs() < 1e-4, "{t}");
        assert!(
            b.cast(&ray([0.0, 3.0, 1.0], [1.0, 0.0, 0.0]), 100.0)
                .is_none()
        );
        let aabb = b.aabb();
        assert!((aabb.maxs.x - 10.5).abs() < 1e-4 && (aabb.maxs.y - 2.0).abs() < 1e-4);
    }

    #[test]
    fn cylinder_side_and_caps() {
        let c = Shape::Cylinder {
            base: Vector::new(5.0, 0.0, 0.0),
            radius: 0.5,
            height: 3.0,
        };
        let t = c
            .cast(&ray([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]), 100.0)
            .unwrap();
        assert!((t - 4.5).abs() < 1e-4, "{t}");
        // Over the top: misses; from above: the cap.
        assert!(
            c.cast(&ray([0.0, 0.0, 3.5], [1.0, 0.0, 0.0]), 100.0)
                .is_none()
        );
        let t = c
            .cast(&ray([5.0, 0.0, 10.0], [0.0, 0.0, -1.0]), 100.0)
            .unwrap();
        assert!((t - 7.0).abs() < 1e-4, "{t}");
        // Grazing past the side.
        assert!(
            c.cast(&ray([0.0, 0.6, 1.0], [1.0, 0.0, 0.0]), 100.0)
                .is_none()
        );
    }

    #[test]
    fn ellipsoid_is_hit_at_its_semi_axis() {
        let e = Shape::Ellipsoid {
            center: Vector::new(0.0, 10.0, 5.0),
            radii: Vector::new(1.0, 2.0, 3.0),
        };
        let t = e
            .cast(&ray([0.0, 0.0, 5.0], [0.0, 1.0, 0.0]), 100.0)
            .unwrap();
        assert!((t - 8.0).abs() < 1e-4, "{t}");
        let t = e
            .cast(&ray([0.0, 10.0, 0.0], [0.0, 0.0, 1.0]), 100.0)
            .unwrap();
        assert!((t - 2.0).abs() < 1e-4, "{t}");
    }
}
